// End to end: `lyapac simulate` with ac-certified's singularity barrier (--set
// ac_certified.barrier=true ..., controller/lyapunov_filter.h BarrierOptions) keeps h =
// 1/tr((J Jᵀ)⁻¹) of every state of paper-sim's run at or above barrier_h_min, where the same run
// without it falls below; h recomputed here from steps.csv's q (ur/barrier_measure.h).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ur/barrier_measure.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace {

namespace fs = std::filesystem;

int RunCli(const std::string& args) {
  const std::string cmd = std::string("'") + LYAPAC_CLI_PATH + "' " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

fs::path TempDir(const std::string& tag) {
  std::random_device rd;
  return fs::temp_directory_path() / ("lyapac_barrier_" + tag + "_" + std::to_string(rd()));
}

struct RunStats {
  double h_min = std::numeric_limits<double>::infinity();
  int steps = 0, barrier_active = 0, barrier_failed = 0;
};

// min h over steps.csv's q (columns q1..q6 after t) and the barrier flags (filter_flags).
RunStats Stats(const fs::path& steps_csv) {
  const lyapac::ur::UrModel model = lyapac::ur::MakeUr10(lyapac::ur::BaseFrame::kBaseLink);
  lyapac::ur::Ur10Data data(model);
  std::ifstream in(steps_csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) header.push_back(c);
  }
  const auto flags_col = std::find(header.begin(), header.end(), "filter_flags") - header.begin();
  RunStats s;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> cells;
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    lyapac::Vector6d q;
    for (int i = 0; i < 6; ++i) q[i] = std::stod(cells.at(1 + i));
    lyapac::ur::ComputeKinematics(model, q, &data);
    s.h_min = std::min(s.h_min, lyapac::ur::BarrierMeasure(data));
    const unsigned flags = static_cast<unsigned>(std::stoul(cells.at(flags_col)));
    if (flags & (1u << 5)) ++s.barrier_active;  // kFilterBarrierActive
    if (flags & (3u << 6)) ++s.barrier_failed;  // kFilterBarrierConflict | Infeasible
    ++s.steps;
  }
  return s;
}

// paper-sim's ac-certified run reaches h = 0.0095 (σ_min 0.118) at 1.16 s; with
// barrier_h_min = 0.011 (σ_min ≥ 0.105 guaranteed) and K = 20 it stays at or above 0.011.
// (K = 20 is far above ‖D²h‖ along this run: at most 0.83 on every 50th state, by central second
// differences of h, measured with Python when the test was written.)
TEST(BarrierCli, TheBarrierKeepsPaperSimsRunAboveItsThreshold) {
  const std::string scenario =
      std::string("'") + LYAPAC_SOURCE_DIR + "/scenarios/paper-sim.yaml' --controller ac-certified";
  const fs::path plain = TempDir("plain"), barred = TempDir("barred");
  ASSERT_EQ(RunCli("simulate " + scenario + " --out '" + plain.string() + "'"), 0);
  ASSERT_EQ(RunCli("simulate " + scenario +
                   " --set ac_certified.barrier=true --set ac_certified.barrier_h_min=0.011"
                   " --set ac_certified.barrier_gamma=0.2"
                   " --set ac_certified.barrier_hessian_bound=20 --out '" +
                   barred.string() + "'"),
            0);
  const RunStats p = Stats(plain / "steps.csv"), b = Stats(barred / "steps.csv");
  EXPECT_EQ(p.steps, 10000);
  EXPECT_EQ(b.steps, 10000);
  EXPECT_LT(p.h_min, 0.0100) << "without the barrier the run was meant to go below h_min";
  EXPECT_EQ(p.barrier_active, 0);
  EXPECT_GE(b.h_min, 0.011);
  EXPECT_GT(b.barrier_active, 0);
  EXPECT_EQ(b.barrier_failed, 0);
  // A barrier without its threshold is refused, naming the key.
  EXPECT_EQ(RunCli("simulate " + scenario + " --set ac_certified.barrier=true --out '" +
                   TempDir("bad").string() + "'"),
            2);
  fs::remove_all(plain);
  fs::remove_all(barred);
}

}  // namespace
