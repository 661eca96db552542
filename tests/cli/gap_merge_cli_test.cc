// End to end: `lyapac gap --shard i/M` and `lyapac gap-merge` give the unsharded gap.json (all
// but the timings and the shard bookkeeping), and a merge of shards that do not belong together
// fails naming why, writing nothing.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path TempDir(const std::string& tag) {
  std::random_device rd;
  return fs::temp_directory_path() / ("lyapac_gap_merge_" + tag + "_" + std::to_string(rd()));
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Runs the CLI; its stderr into *err when given.
int RunCli(const std::string& args, std::string* err = nullptr) {
  const fs::path err_file = TempDir("stderr");
  const std::string cmd = std::string("'") + LYAPAC_CLI_PATH + "' " + args + " > /dev/null 2> '" +
                          err_file.string() + "'";
  const int rc = std::system(cmd.c_str());
  if (err) *err = Read(err_file);
  fs::remove(err_file);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

const std::string kScenario = std::string("'") + LYAPAC_SOURCE_DIR + "/scenarios/paper-sim.yaml'";
// Few starts (two perturbed ones, 21 in all) over 2 s (N = 1000), where paper-sim has two local
// optima (1403.56 and 1692.99) whose members are spread over the shards: about a second a run.
const std::string kGap =
    "gap " + kScenario + " --horizon-s 2 --controllers clik,dls --starts 2 --seed 3";

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

// The fields gap.json may have different between an unsharded run and a merge: wall-clock times
// (measured by each process), the thread count, and the merge's "shards" block.
json WithoutTimings(json j) {
  j["solver"].erase("solve_time_s");
  for (json& s : j["ground_truth"]["start_outcomes"]) s.erase("solve_time_s");
  j["ground_truth"].erase("threads");
  for (const char* check : {"ipopt_check", "cross_check"}) {
    if (j.contains(check)) {
      j[check].erase("solve_time_s");
      j[check].erase("speedup");
    }
  }
  j.erase("shards");
  return j;
}

// gap.md with its solve times ("0.12 s") blanked.
std::string WithoutTimes(const std::string& md) {
  return std::regex_replace(md, std::regex("[0-9]+\\.[0-9]{2} s\\b"), "<t> s");
}

// The unsharded run and three shards, made once for the suite.
class GapMergeCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(TempDir("suite"));
    fs::create_directories(*root_);
    ASSERT_EQ(RunCli(kGap + " --out " + Quote(*root_ / "whole")), 0);
    for (int i = 0; i < 3; ++i) {
      // A different thread count per shard: it does not change the result.
      ASSERT_EQ(RunCli(kGap + " --shard " + std::to_string(i) + "/3 --threads " +
                       std::to_string(1 + i % 2) + " --out " + Quote(Shard(i))),
                0);
    }
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }
  static fs::path Shard(int i) { return *root_ / ("shard" + std::to_string(i)); }
  static fs::path* root_;
};
fs::path* GapMergeCli::root_ = nullptr;

TEST_F(GapMergeCli, ThreeShardsMergeToTheUnshardedGapJson) {
  const fs::path merged = *root_ / "merged";
  // Shards in any order.
  ASSERT_EQ(RunCli("gap-merge " + Quote(Shard(2)) + " " + Quote(Shard(0)) + " " + Quote(Shard(1)) +
                   " --out " + Quote(merged)),
            0);
  const json whole = json::parse(Read(*root_ / "whole" / "gap.json"));
  const json m = json::parse(Read(merged / "gap.json"));
  // A shard writes its solves only.
  EXPECT_TRUE(fs::exists(Shard(0) / "gap-shard.json"));
  EXPECT_FALSE(fs::exists(Shard(0) / "gap.json"));
  // The optimum bit for bit, then every field but the timings.
  ASSERT_TRUE(whole["optimal"].get<bool>());
  EXPECT_EQ(std::bit_cast<std::uint64_t>(m["optimal_cost"].get<double>()),
            std::bit_cast<std::uint64_t>(whole["optimal_cost"].get<double>()));
  EXPECT_EQ(m["ground_truth"]["best_start"], whole["ground_truth"]["best_start"]);
  EXPECT_EQ(m["ground_truth"]["local_optima"], whole["ground_truth"]["local_optima"]);
  EXPECT_EQ(whole["ground_truth"]["local_optima"].size(), 2u);
  EXPECT_EQ(m["ipopt_check"]["cost"], whole["ipopt_check"]["cost"]);
  const json a = WithoutTimings(whole), b = WithoutTimings(m);
  for (const auto& [key, value] : a.items()) EXPECT_EQ(b[key], value) << key;
  EXPECT_EQ(a, b);
  // The bookkeeping names the shards in shard order.
  ASSERT_TRUE(m.contains("shards"));
  EXPECT_EQ(m["shards"]["count"].get<int>(), 3);
  EXPECT_EQ(m["shards"]["merged_from"][0].get<std::string>(), Shard(0).string());
  // The other files: the same bytes (gap.md: but for the solve times).
  for (const char* f : {"gap.csv", "joint_speeds.csv", "scenario.yaml"}) {
    EXPECT_EQ(Read(merged / f), Read(*root_ / "whole" / f)) << f;
  }
  EXPECT_EQ(WithoutTimes(Read(merged / "gap.md")), WithoutTimes(Read(*root_ / "whole" / "gap.md")));
}

TEST_F(GapMergeCli, RefusesMissingDuplicatedAndMismatchedShardsWritingNothing) {
  const fs::path out = *root_ / "refused";
  std::string err;
  EXPECT_EQ(
      RunCli("gap-merge " + Quote(Shard(0)) + " " + Quote(Shard(1)) + " --out " + Quote(out), &err),
      2);
  EXPECT_NE(err.find("shard 2/3 missing"), std::string::npos) << err;
  EXPECT_EQ(RunCli("gap-merge " + Quote(Shard(0)) + " " + Quote(Shard(1)) + " " + Quote(Shard(1)) +
                       " " + Quote(Shard(2)) + " --out " + Quote(out),
                   &err),
            2);
  EXPECT_NE(err.find("shard 1/3 given twice"), std::string::npos) << err;
  // A shard made with another seed or another start count.
  const fs::path seed4 = *root_ / "seed4", starts3 = *root_ / "starts3";
  ASSERT_EQ(RunCli("gap " + kScenario +
                   " --horizon-s 2 --controllers clik,dls --starts 2 --seed 4 --shard 2/3 --out " +
                   Quote(seed4)),
            0);
  EXPECT_EQ(RunCli("gap-merge " + Quote(Shard(0)) + " " + Quote(Shard(1)) + " " + Quote(seed4) +
                       " --out " + Quote(out),
                   &err),
            2);
  EXPECT_NE(err.find("different configuration"), std::string::npos) << err;
  EXPECT_NE(err.find("options.seed (3 vs 4)"), std::string::npos) << err;
  ASSERT_EQ(RunCli("gap " + kScenario +
                   " --horizon-s 2 --controllers clik,dls --starts 3 --seed 3 --shard 2/3 --out " +
                   Quote(starts3)),
            0);
  EXPECT_EQ(RunCli("gap-merge " + Quote(Shard(0)) + " " + Quote(Shard(1)) + " " + Quote(starts3) +
                       " --out " + Quote(out),
                   &err),
            2);
  EXPECT_NE(err.find("options.multi_start.perturbed_starts (2 vs 3)"), std::string::npos) << err;
  // A directory without a shard file.
  EXPECT_EQ(RunCli("gap-merge " + Quote(*root_ / "whole") + " --out " + Quote(out), &err), 2);
  EXPECT_NE(err.find("gap-shard.json"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

// The scenario file is read again by the merge; one that changed since is refused.
TEST(GapShardCli, MergeRefusesAScenarioThatChangedSinceTheShards) {
  const fs::path root = TempDir("changed");
  fs::create_directories(root);
  const fs::path yaml = root / "changed.yaml", shard = root / "shard";
  fs::copy_file(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml", yaml);
  ASSERT_EQ(RunCli("gap " + Quote(yaml) +
                   " --horizon-s 0.04 --controllers clik --starts 0 --no-ipopt-check --shard 0/1 "
                   "--out " +
                   Quote(shard)),
            0);
  std::string text = Read(yaml);
  text = std::regex_replace(text, std::regex("\nseed: 1 "), "\nseed: 2 ");
  std::ofstream(yaml, std::ios::trunc) << text;
  std::string err;
  EXPECT_EQ(RunCli("gap-merge " + Quote(shard) + " --out " + Quote(root / "out"), &err), 2);
  EXPECT_NE(err.find("changed since the shards were made"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(root / "out"));
  fs::remove_all(root);
}

TEST(GapShardCli, ExpectationsOrOneStartWithAShardAreUsageErrors) {
  const fs::path out = TempDir("usage");
  std::string err;
  EXPECT_EQ(RunCli(kGap + " --shard 0/3 --expect-gap-below 0.5 --out " + Quote(out), &err), 2);
  EXPECT_NE(err.find("has no verdicts; give them to gap-merge"), std::string::npos) << err;
  EXPECT_EQ(RunCli(kGap + " --shard 0/3 --junit x.xml --out " + Quote(out), &err), 2);
  EXPECT_EQ(RunCli(kGap + " --shard 3/3 --out " + Quote(out), &err), 2);
  EXPECT_NE(err.find("--shard: expected 0 <= i < M"), std::string::npos) << err;
  EXPECT_EQ(RunCli(kGap + " --shard 0/2 --initial-guess zero --out " + Quote(out), &err), 2);
  EXPECT_NE(err.find("one start cannot be sharded"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
