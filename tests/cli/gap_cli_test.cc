// End to end: `lyapac gap` on the paper scenario over a short horizon writes a complete report,
// and marks a ground truth that did not converge.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

int RunCli(const std::string& args) {
  const std::string cmd = std::string("'") + LYAPAC_CLI_PATH + "' " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

fs::path TempDir(const std::string& tag) {
  std::random_device rd;
  return fs::temp_directory_path() / ("lyapac_gap_" + tag + "_" + std::to_string(rd()));
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

const std::string kScenario = std::string("'") + LYAPAC_SOURCE_DIR + "/scenarios/paper-sim.yaml'";

TEST(GapCli, WritesTheReportForAShortHorizon) {
  const fs::path out = TempDir("ok");
  ASSERT_EQ(RunCli("gap " + kScenario + " --horizon-s 0.04 --out '" + out.string() +
                   "' --controllers ac-lyapunov,clik,dls --cross-check"),
            0);
  for (const char* f : {"gap.json", "gap.csv", "gap.md", "joint_speeds.csv", "scenario.yaml",
                        "error_norm.png", "joint_speeds.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const nlohmann::json j = nlohmann::json::parse(Read(out / "gap.json"));
  EXPECT_TRUE(j["optimal"].get<bool>());
  EXPECT_EQ(j["status"], "optimal");
  const double opt = j["optimal_cost"].get<double>();
  EXPECT_GT(opt, 0.0);
  for (const char* c : {"ac-lyapunov", "clik", "dls"}) {
    ASSERT_TRUE(j["controllers"].contains(c)) << c;
    const auto& g = j["controllers"][c];
    EXPECT_TRUE(g["gap_valid"].get<bool>());
    EXPECT_NEAR(g["absolute_gap"].get<double>(), g["cost"].get<double>() - opt, 1e-12 * opt);
    EXPECT_GE(g["absolute_gap"].get<double>(), -1e-9 * opt);
  }
  EXPECT_TRUE(j["solver"].contains("kkt_residual"));
  // The independent NLopt solve reaches the same optimum (1e-6 relative, as for the backends).
  ASSERT_TRUE(j.contains("cross_check"));
  EXPECT_TRUE(j["cross_check"]["applicable"].get<bool>());
  EXPECT_TRUE(j["cross_check"]["converged"].get<bool>());
  EXPECT_LE(std::abs(j["cross_check"]["relative_difference"].get<double>()), 1e-6);
  EXPECT_TRUE(j["solver"].contains("constraint_violation"));
  // PNG signature: the plots are real images.
  for (const char* png : {"error_norm.png", "joint_speeds.png"}) {
    EXPECT_EQ(Read(out / png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << png;
  }
  // gap.csv: header plus N + 1 = 21 rows, one error column per controller and the optimum.
  const std::string csv = Read(out / "gap.csv");
  EXPECT_EQ(
      csv.rfind("k,t_s,optimum_e_norm_m,ac-lyapunov_e_norm_m,clik_e_norm_m,dls_e_norm_m\n", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 22);
  fs::remove_all(out);
}

// The multi-start's flags reach gap.json: --starts adds that many perturbed starts to the fixed
// set, --seed is recorded, the best known optimum is the solver's cost, and a bad count exits 2.
TEST(GapCli, MultiStartFlagsAreRecordedInGapJson) {
  const fs::path out = TempDir("starts");
  auto starts_of = [&](const std::string& flags) {
    EXPECT_EQ(RunCli("gap " + kScenario +
                     " --horizon-s 0.04 --controllers clik --no-cross-check "
                     "--out '" +
                     out.string() + "' " + flags),
              0);
    return nlohmann::json::parse(Read(out / "gap.json"))["ground_truth"];
  };
  const nlohmann::json a = starts_of("--starts 2 --seed 7");
  const nlohmann::json b = starts_of("--starts 5 --seed 7 --threads 1");
  EXPECT_EQ(a["policy"], "multi-start");
  EXPECT_EQ(a["seed"].get<int>(), 7);
  EXPECT_EQ(a["perturbed_starts"].get<int>(), 2);
  EXPECT_EQ(b["starts"].get<int>() - a["starts"].get<int>(), 3);
  EXPECT_EQ(b["threads"].get<int>(), 1);
  EXPECT_EQ(a["start_outcomes"].size(), a["starts"].get<size_t>());
  EXPECT_EQ(a["local_optima"][0]["cost"].get<double>(), a["best_known_optimum"].get<double>());
  const nlohmann::json single = starts_of("--initial-guess zero");
  EXPECT_EQ(single["policy"], "zero");
  EXPECT_FALSE(single.contains("start_outcomes"));
  EXPECT_EQ(
      RunCli("gap " + kScenario + " --horizon-s 0.04 --out '" + out.string() + "' --starts -1"), 2);
  fs::remove_all(out);
}

TEST(GapCli, MarksAGroundTruthThatDidNotConverge) {
  const fs::path out = TempDir("maxiter");
  EXPECT_EQ(RunCli("gap " + kScenario + " --horizon-s 0.02 --out '" + out.string() +
                   "' --controllers clik --initial-guess zero --backend ipopt --ipopt-max-iter 1"),
            1);
  const nlohmann::json j = nlohmann::json::parse(Read(out / "gap.json"));
  EXPECT_FALSE(j["optimal"].get<bool>());
  EXPECT_EQ(j["status"], "max_iterations");
  EXPECT_FALSE(j["controllers"]["clik"]["gap_valid"].get<bool>());
  EXPECT_NE(Read(out / "gap.md").find("did NOT converge"), std::string::npos);
  fs::remove_all(out);
}

// The default backend (riccati) with the Ipopt solve of the same problem beside it: the same
// optimum to 1e-8 relative; an iteration limit on the Riccati backend is reported as such.
TEST(GapCli, RiccatiGroundTruthWithTheIpoptCheckBesideIt) {
  const fs::path out = TempDir("riccati");
  ASSERT_EQ(RunCli("gap " + kScenario + " --horizon-s 0.04 --out '" + out.string() +
                   "' --controllers clik,dls"),
            0);
  const nlohmann::json j = nlohmann::json::parse(Read(out / "gap.json"));
  EXPECT_EQ(j["solver"]["backend"], "riccati");
  EXPECT_EQ(j["status"], "optimal");
  ASSERT_TRUE(j.contains("ipopt_check"));
  EXPECT_EQ(j["ipopt_check"]["backend"], "ipopt");
  EXPECT_TRUE(j["ipopt_check"]["converged"].get<bool>());
  EXPECT_LE(std::abs(j["ipopt_check"]["relative_difference"].get<double>()), 1e-8);
  fs::remove_all(out);

  const fs::path out2 = TempDir("riccati_maxiter");
  EXPECT_EQ(RunCli("gap " + kScenario + " --horizon-s 0.02 --out '" + out2.string() +
                   "' --controllers clik --initial-guess zero --riccati-max-iter 1 "
                   "--no-cross-check"),
            1);
  const nlohmann::json k = nlohmann::json::parse(Read(out2 / "gap.json"));
  EXPECT_EQ(k["status"], "max_iterations");
  EXPECT_FALSE(k.contains("ipopt_check"));
  fs::remove_all(out2);
}

TEST(GapCli, RejectsBadInputBeforeWriting) {
  const fs::path out = TempDir("bad");
  EXPECT_EQ(RunCli("gap " + kScenario + " --horizon-s 0 --out '" + out.string() + "'"), 2);
  EXPECT_EQ(RunCli("gap " + kScenario + " --horizon-s 0.02 --out '" + out.string() +
                   "' --controllers nope"),
            2);
  EXPECT_EQ(
      RunCli("gap " + kScenario + " --horizon-s 0.02 --out '" + out.string() + "' --backend nlopt"),
      2);
  // Ceres cannot hold speed and position limits together.
  EXPECT_EQ(
      RunCli("gap " + kScenario + " --horizon-s 0.02 --out '" + out.string() + "' --backend ceres"),
      2);
  EXPECT_FALSE(fs::exists(out));
}

// An integer Ipopt option beyond an int (or nan, inf) is refused naming the option; it had
// been converted to int, which is undefined there.
TEST(GapCli, RejectsAnIntegerIpoptOptionBeyondAnInt) {
  const fs::path out = TempDir("ipopt_int");
  const fs::path err = TempDir("ipopt_int_err");
  for (const std::string v : {"2147483648", "-2147483649", "nan", "inf"}) {
    const std::string cmd =
        std::string("'") + LYAPAC_CLI_PATH + "' gap " + kScenario + " --horizon-s 0.02 --out '" +
        out.string() + "' --ipopt-option max_iter=" + v + " > /dev/null 2> '" + err.string() + "'";
    const int rc = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(rc)) << v;
    EXPECT_EQ(WEXITSTATUS(rc), 2) << v;
    const std::string msg = Read(err);
    EXPECT_NE(msg.find("--ipopt-option max_iter: integer value '" + v + "'"), std::string::npos)
        << msg;
    EXPECT_FALSE(fs::exists(out)) << v;
  }
  fs::remove(err);
}

// --deadline-s T --deadline-radius-m R: the ground truth holds ||e(k)|| <= R from T on (a hard
// constraint, Ipopt only). Over 40 ms of paper-sim the free optimum is at 1.466 m at 30 ms
// and CLIK at 1.455 m, so R = 1.46 m from 30 ms binds the optimum and CLIK meets it.
TEST(GapCli, AnErrorDeadlineIsHeldRecordedAndNeedsIpopt) {
  const fs::path out = TempDir("deadline"), free = TempDir("deadline_free");
  const std::string base = "gap " + kScenario + " --horizon-s 0.04 --controllers clik";
  ASSERT_EQ(RunCli(base + " --backend ipopt --out '" + free.string() + "'"), 0);
  ASSERT_EQ(RunCli(base + " --backend ipopt --deadline-s 0.03 --deadline-radius-m 1.46 --out '" +
                   out.string() + "'"),
            0);
  const nlohmann::json j = nlohmann::json::parse(Read(out / "gap.json"));
  const nlohmann::json f = nlohmann::json::parse(Read(free / "gap.json"));
  EXPECT_TRUE(j["optimal"].get<bool>());
  EXPECT_EQ(j["deadline"]["step"], 15);
  EXPECT_EQ(j["deadline"]["time_s"].get<double>(), 0.03);
  EXPECT_EQ(j["deadline"]["radius_m"].get<double>(), 1.46);
  EXPECT_TRUE(f["deadline"].is_null());
  // ½‖e‖² within Ipopt's constr_viol_tol (1e-10) of ½R²: ‖e‖ ≤ R + 1e-10/R.
  std::istringstream csv(Read(out / "gap.csv"));
  std::string line;
  std::getline(csv, line);  // k,t_s,optimum_e_norm_m,clik_e_norm_m
  int checked = 0;
  while (std::getline(csv, line)) {
    int k = 0;
    double t = 0.0, e = 0.0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf", &k, &t, &e), 3) << line;
    if (k >= 15) {
      EXPECT_LE(e, 1.46 + 1e-10 / 1.46) << "k = " << k;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 6);
  EXPECT_GT(j["optimal_cost"].get<double>(), f["optimal_cost"].get<double>() * (1.0 + 1e-9))
      << "the deadline was meant to bind";
  EXPECT_LE(j["controllers"]["clik"]["bound_violation"].get<double>(), 0.0);
  EXPECT_GE(j["controllers"]["clik"]["absolute_gap"].get<double>(), 0.0);
  // The Riccati default, a deadline past the horizon and the NLopt check are refused.
  const fs::path bad = TempDir("deadline_bad");
  EXPECT_EQ(RunCli(base + " --deadline-s 0.03 --out '" + bad.string() + "'"), 2);
  EXPECT_EQ(RunCli(base + " --backend ipopt --deadline-s 0.05 --out '" + bad.string() + "'"), 2);
  EXPECT_EQ(RunCli(base + " --backend ipopt --deadline-s 0.03 --nlopt-check --out '" +
                   bad.string() + "'"),
            2);
  EXPECT_FALSE(fs::exists(bad));
  fs::remove_all(out);
  fs::remove_all(free);
}

}  // namespace
