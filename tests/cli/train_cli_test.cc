// End to end: `lyapac train` writes weights.json with its provenance, and `--weights FILE` loads
// them into `simulate` and `gap` (and refuses a malformed file without writing a run).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

namespace {

namespace fs = std::filesystem;

int RunCli(const std::string& args, const fs::path& log) {
  const std::string cmd =
      std::string("'") + LYAPAC_CLI_PATH + "' " + args + " > '" + log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

const std::string kScenario = std::string("'") + LYAPAC_SOURCE_DIR + "/scenarios/paper-sim.yaml'";

TEST(TrainCli, TrainsAndTheWeightsLoadIntoSimulateAndGap) {
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() / ("lyapac_train_" + std::to_string(rd()));
  fs::create_directories(dir);
  const fs::path w = dir / "weights.json", log = dir / "log.txt";
  ASSERT_EQ(RunCli("train " + kScenario + " --horizon-s 1 --data-end-s 1 --label-horizon-s 0.3 " +
                       "--perturbation-every 100 --perturbed-starts 1 --seed 5 --out '" +
                       w.string() + "'",
                   log),
            0)
      << Read(log);
  EXPECT_NE(Read(log).find("train paper-sim:"), std::string::npos) << Read(log);
  const nlohmann::json j = nlohmann::json::parse(Read(w));
  EXPECT_EQ(j["format"], "lyapac-weights");
  EXPECT_EQ(j["A"].size(), 6u);
  EXPECT_EQ(j["A"][0].size(), 55u);
  EXPECT_EQ(j["provenance"]["seed"], 5);
  EXPECT_EQ(j["provenance"]["scenario_name"], "paper-sim");
  EXPECT_EQ(j["provenance"]["scenario_hash"].get<std::string>().size(), 16u);
  EXPECT_FALSE(j["provenance"]["git_revision"].get<std::string>().empty());
  EXPECT_EQ(j["provenance"]["settings"]["horizon_s"], 1.0);
  EXPECT_GT(j["training"]["samples_optimum"].get<int>(), 55);

  // simulate: the resolved scenario names the weights; gap: the trained run scores below the
  // untrained one against the same optimum.
  const fs::path sim = dir / "sim";
  ASSERT_EQ(RunCli("simulate " + kScenario + " --controller ac-certified --duration-s 0.2 " +
                       "--weights '" + w.string() + "' --out '" + sim.string() + "'",
                   log),
            0)
      << Read(log);
  EXPECT_NE(Read(sim / "scenario.yaml").find(w.string()), std::string::npos);
  const fs::path g0 = dir / "g0", g1 = dir / "g1";
  const std::string gap = "gap " + kScenario + " --horizon-s 1 --controllers ac-certified ";
  ASSERT_EQ(RunCli(gap + "--out '" + g0.string() + "'", log), 0) << Read(log);
  ASSERT_EQ(RunCli(gap + "--weights '" + w.string() + "' --out '" + g1.string() + "'", log), 0)
      << Read(log);
  const nlohmann::json a = nlohmann::json::parse(Read(g0 / "gap.json"));
  const nlohmann::json b = nlohmann::json::parse(Read(g1 / "gap.json"));
  EXPECT_EQ(a["optimal_cost"], b["optimal_cost"]);
  EXPECT_LT(b["controllers"]["ac-certified"]["cost"].get<double>(),
            a["controllers"]["ac-certified"]["cost"].get<double>());

  // run-ur runs at the robot's period: weights trained at 2 ms are refused at 125 Hz (8 ms)
  // before anything connects (no robot at this address).
  EXPECT_EQ(RunCli("run-ur " + kScenario + " --robot 127.0.0.1 --rtde-port 1 --rate 125 " +
                       "--set controller=ac-certified --weights '" + w.string() + "' --out '" +
                       (dir / "ur").string() + "'",
                   log),
            2);
  EXPECT_NE(Read(log).find("trained for model ur10, T = 0.002"), std::string::npos) << Read(log);
  EXPECT_FALSE(fs::exists(dir / "ur"));

  // A malformed file: bad input (2), the field named, no run directory.
  std::ofstream(dir / "bad.json") << R"({"format": "lyapac-weights", "version": 1})";
  const fs::path none = dir / "none";
  EXPECT_EQ(RunCli("simulate " + kScenario + " --weights '" + (dir / "bad.json").string() +
                       "' --out '" + none.string() + "'",
                   log),
            2);
  EXPECT_NE(Read(log).find("controller: expected a value"), std::string::npos) << Read(log);
  EXPECT_FALSE(fs::exists(none));
  fs::remove_all(dir);
}

}  // namespace
