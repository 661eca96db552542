// issue 28's acceptance at H = 1 s: for both paper scenarios the best known optimum is the same,
// bit for bit, whichever controllers are listed (clik alone, ac-certified alone, the scenario's
// own list), and no worse than the best of a 200-start run of the same problem. Not in the TSan
// leg (verify_multi_start_test covers the threads); 200 starts of N = 500 take ~2 s in Release.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "scenarios/scenario.h"
#include "verify/optimality_gap.h"

namespace lyapac::verify {
namespace {

class MultiStartCoverage : public ::testing::TestWithParam<std::string> {};

TEST_P(MultiStartCoverage, TheDefaultStartsFindTheBestOfTwoHundredWhateverIsListed) {
  const scenarios::Scenario s = scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) +
                                                        "/scenarios/" + GetParam() + ".yaml");
  GapOptions o;
  o.horizon_s = 1.0;
  o.cross_check_ipopt = false;
  std::vector<double> costs;
  for (const std::vector<std::string>& list :
       {std::vector<std::string>{"clik"}, std::vector<std::string>{"ac-certified"},
        s.controllers}) {
    o.controllers = list;
    const GapResult r = ComputeOptimalityGap(s, o);
    ASSERT_TRUE(r.optimum_converged()) << r.optimum.FullReport();
    costs.push_back(r.optimum.cost);
  }
  EXPECT_EQ(costs[0], costs[1]);
  EXPECT_EQ(costs[0], costs[2]);
  o.controllers = {"clik"};
  o.multi_start.perturbed_starts = 200;
  const GapResult wide = ComputeOptimalityGap(s, o);
  ASSERT_TRUE(wide.optimum_converged());
  ASSERT_TRUE(wide.multi_start.has_value());
  EXPECT_GE(wide.multi_start->starts.size(), 200u);
  // No worse than the best of 200 starts, to the solver's tolerance (stationarity 1e-9 gives
  // costs that agree to ~1e-10 relative within a cluster).
  EXPECT_LE(costs[0], wide.optimum.cost * (1.0 + 1e-9))
      << "200 starts found " << wide.optimum.cost << " from " << wide.initial_guess;
  std::cerr << "note: " << GetParam() << " H = 1 s: default " << costs[0] << ", 200 starts "
            << wide.optimum.cost << " (" << wide.multi_start->optima.size()
            << " distinct local optima)\n";
}

INSTANTIATE_TEST_SUITE_P(PaperScenarios, MultiStartCoverage,
                         ::testing::Values("paper-sim", "paper-experiment"), [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

}  // namespace
}  // namespace lyapac::verify
