// The lyapac executable end to end: files written, keys present, errors leave no run directory.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Result {
  int status;
  std::string out;
};

// Runs a shell command line, its stderr with its stdout.
Result RunShell(const std::string& line) {
  const std::string cmd = line + " 2>&1";
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

Result RunCli(const std::string& args) {
  return RunShell(std::string(LYAPAC_CLI_PATH) + " " + args);
}

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("lyapac_cli_test_" + name);
  fs::remove_all(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kSim = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml";

TEST(Cli, SimulateWritesTheRunDirectory) {
  const fs::path out = TempDir("sim");
  const Result r = RunCli("simulate " + kSim + " --out " + out.string() + " --duration-s 0.5");
  ASSERT_EQ(r.status, 0) << r.out;
  ASSERT_TRUE(fs::exists(out / "steps.csv"));
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  ASSERT_TRUE(fs::exists(out / "scenario.yaml"));
  const auto j = nlohmann::json::parse(Slurp(out / "summary.json"));
  for (const char* key :
       {"controller", "seed", "duration_s", "steps", "rms_error_m", "final_error_m",
        "time_to_1cm_s", "max_abs_joint_speed_rad_s", "speed_limit_violations", "clamped_steps",
        "accumulated_cost", "git_revision"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["steps"], 250);
  EXPECT_EQ(j["max_abs_joint_speed_rad_s"].size(), 6u);
  // steps.csv: header + one row per step; the resolved scenario records the override.
  std::ifstream csv(out / "steps.csv");
  int lines = 0;
  std::string line;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 251);
  EXPECT_NE(Slurp(out / "scenario.yaml").find("duration_s: 0.5"), std::string::npos);
  // No staging directories left behind.
  for (const auto& e : fs::directory_iterator(out.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find(".lyapac_cli_test_sim.partial"), std::string::npos);
  }
}

TEST(Cli, SimulateSetOverrideAndController) {
  const fs::path out = TempDir("sim_set");
  const Result r = RunCli("simulate " + kSim + " --out " + out.string() +
                          " --duration-s 0.2 --controller clik --seed 7 --set clik.gain_1_s=3");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(Slurp(out / "summary.json"));
  EXPECT_EQ(j["controller"], "clik");
  EXPECT_EQ(j["seed"], 7);
  EXPECT_NE(Slurp(out / "scenario.yaml").find("gain_1_s: 3"), std::string::npos);
}

TEST(Cli, BadInputExitsNonZeroAndWritesNothing) {
  const fs::path out = TempDir("bad");
  Result r = RunCli("simulate " + kSim + " --out " + out.string() +
                    " --set cost.Q=[[1,2,0],[0,1,0],[0,0,1]]");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("cost.Q"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = RunCli("simulate /nonexistent.yaml --out " + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("cannot read"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = RunCli("simulate " + kSim + " --out " + out.string() + " --controller pid");
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists(out));
}

// The CLI run in `dir` with `env` ("NAME=value", or "-u NAME" to unset) before it.
Result RunCliIn(const std::filesystem::path& dir, const std::string& env, const std::string& args) {
  return RunShell("cd " + dir.string() + " && env " + env + " " + LYAPAC_CLI_PATH + " " + args);
}

// A relative scenario path that does not exist is looked for in the installed scenario
// directory (and LYAPAC_SCENARIO_DIR); when it is nowhere, the error names every place looked.
TEST(Cli, ScenarioPathsFromAnotherDirectorySayWhereTheyLooked) {
  const fs::path elsewhere = TempDir("elsewhere");
  fs::create_directories(elsewhere);
  Result r = RunCliIn(elsewhere, "-u LYAPAC_SCENARIO_DIR",
                      "simulate scenarios/no-such.yaml --duration-s 0.1 --out run");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("cannot read 'scenarios/no-such.yaml' (looked in: " +
                       (elsewhere / "scenarios/no-such.yaml").string() + ", "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("/lyapac/scenarios/no-such.yaml"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("LYAPAC_SCENARIO_DIR"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(elsewhere / "run"));
  // A directory of scenarios (as the installed one) is where README's relative paths are found.
  r = RunCliIn(elsewhere, "LYAPAC_SCENARIO_DIR=" + std::string(LYAPAC_SOURCE_DIR) + "/scenarios",
               "simulate scenarios/paper-sim.yaml --duration-s 0.1 --out run");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(fs::exists(elsewhere / "run" / "summary.json")) << r.out;
  // Without it, README's relative path is found in the source tree the binary was built from.
  r = RunCliIn(elsewhere, "-u LYAPAC_SCENARIO_DIR",
               "simulate scenarios/paper-sim.yaml --duration-s 0.1 --out run2");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(fs::exists(elsewhere / "run2" / "summary.json")) << r.out;
  fs::remove_all(elsewhere);
}

TEST(Cli, FkPrintsJsonInBothFrames) {
  Result r = RunCli("fk --model ur10 0 0 0 0 0 0");
  ASSERT_EQ(r.status, 0) << r.out;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["position"][0].get<double>(), -1.1843, 1e-12);
  EXPECT_NEAR(j["position"][1].get<double>(), -0.256141, 1e-12);
  EXPECT_EQ(j["frame"], "base");
  EXPECT_EQ(j["rotation"].size(), 3u);
  r = RunCli(
      "fk --model ur10 --frame base_link -- 0 -1.5707963267948966 0 -1.5707963267948966 0 0");
  ASSERT_EQ(r.status, 0) << r.out;
  j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["position"][1].get<double>(), 0.256141, 1e-9);
  EXPECT_NEAR(j["position"][2].get<double>(), 1.4273, 1e-9);
  EXPECT_EQ(j["frame"], "base_link");
}

TEST(Cli, JacobianPrintsBothMatrices) {
  const Result r = RunCli("jacobian --model ur10e -- 0.1 -1.2 1.3 -1.6 -1.57 0.3");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["position_jacobian"].size(), 3u);
  ASSERT_EQ(j["position_jacobian"][0].size(), 6u);
  ASSERT_EQ(j["geometric_jacobian"].size(), 6u);
  // The first three rows of the geometric Jacobian are the position Jacobian.
  for (int r2 = 0; r2 < 3; ++r2)
    for (int c = 0; c < 6; ++c)
      EXPECT_EQ(j["position_jacobian"][r2][c], j["geometric_jacobian"][r2][c]);
}

TEST(Cli, KinematicsRejectsWrongArgumentCounts) {
  EXPECT_NE(RunCli("fk 0 0 0").status, 0);
  EXPECT_NE(RunCli("fk --model ur7 0 0 0 0 0 0").status, 0);
}

// Every argument error exits 2 with CLI11's message naming it (before: its own codes, 106 for
// no subcommand, 114 for too few joints, 109 for an unexpected argument); --help and --version
// exit 0.
TEST(Cli, ArgumentErrorsExit2AndHelpAndVersionExit0) {
  Result r = RunCli("");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("A subcommand is required"), std::string::npos) << r.out;
  r = RunCli("fk --model ur10 -- 0 0 0");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("At least 6 required but received 3"), std::string::npos) << r.out;
  r = RunCli("simulate " + kSim + " --out " + TempDir("flag").string() + " --no-such-flag 1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--no-such-flag"), std::string::npos) << r.out;
  r = RunCli("gap " + kSim);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--horizon-s is required"), std::string::npos) << r.out;
  EXPECT_EQ(RunCli("--help").status, 0);
  EXPECT_EQ(RunCli("certify --help").status, 0);
  for (const char* flag : {"--version", "-V"}) {
    r = RunCli(flag);
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_EQ(r.out.rfind("lyapac ", 0), 0u) << r.out;
    EXPECT_NE(r.out.find("git revision "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("build "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" eigen 3."), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" ipopt "), std::string::npos) << r.out;
  }
}

}  // namespace
