#include "verify/multi_start.h"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "scenarios/scenario.h"
#include "solvers/riccati_solver.h"
#include "solvers/task_map.h"
#include "verify/optimality_gap.h"

namespace lyapac::verify {
namespace {

scenarios::Scenario PaperSim() {
  return scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml");
}

GapOptions TwoSecondGap(std::vector<std::string> controllers) {
  GapOptions o;
  o.horizon_s = 2.0;  // N = 1000: the horizon at which paper-sim has two local optima
  o.controllers = std::move(controllers);
  o.cross_check_ipopt = false;
  return o;
}

// The measurement: started from the cheapest listed run, the ground truth of paper-sim
// depends on the list (clik,dls: 1692.99 at H = 2 s). The multi-start's best known optimum is
// the same bit for bit whatever is listed, lower than that single start's, and no listed
// controller is below it.
TEST(MultiStartGap, TheBestKnownOptimumDoesNotDependOnTheListedControllers) {
  const scenarios::Scenario s = PaperSim();
  GapOptions single = TwoSecondGap({"clik", "dls"});
  single.initial_guess = GapInitialGuess::kBestController;
  const GapResult one = ComputeOptimalityGap(s, single);
  ASSERT_TRUE(one.optimum_converged()) << one.optimum.FullReport();
  EXPECT_FALSE(one.multi_start.has_value());
  EXPECT_EQ(one.policy, "best");

  const GapResult a = ComputeOptimalityGap(s, TwoSecondGap({"clik", "dls"}));
  const GapResult b = ComputeOptimalityGap(s, TwoSecondGap({"ac-certified", "jt", "clik"}));
  ASSERT_TRUE(a.optimum_converged() && b.optimum_converged());
  ASSERT_TRUE(a.multi_start && b.multi_start);
  EXPECT_EQ(a.policy, "multi-start");
  EXPECT_EQ(a.optimum.cost, b.optimum.cost);
  EXPECT_EQ(a.initial_guess, b.initial_guess);
  EXPECT_EQ(a.multi_start->starts.size(), b.multi_start->starts.size());
  EXPECT_EQ(a.multi_start->optima.size(), b.multi_start->optima.size());
  ASSERT_EQ(a.optimum.solution.u.size(), b.optimum.solution.u.size());
  for (size_t k = 0; k < a.optimum.solution.u.size(); ++k) {
    ASSERT_EQ(a.optimum.solution.u[k], b.optimum.solution.u[k]) << "k = " << k;
  }
  // Lower than the single start by more than any solver tolerance (1692.99 vs 1403.56).
  EXPECT_LT(a.optimum.cost, one.optimum.cost * (1.0 - 1e-3));
  EXPECT_GE(a.multi_start->optima.size(), 2u);
  // The single start's optimum is one of the multi-start's local optima.
  bool seen = false;
  for (const LocalOptimum& lo : a.multi_start->optima) {
    seen = seen || std::abs(lo.cost - one.optimum.cost) <= 1e-7 * one.optimum.cost;
  }
  EXPECT_TRUE(seen) << "the single start's optimum " << one.optimum.cost;
  for (const GapResult* r : {&a, &b}) {
    for (const ControllerGap& g : r->controllers) {
      EXPECT_FALSE(g.below_best_known) << g.name;
      EXPECT_GT(g.absolute_gap, 0.0) << g.name;
    }
  }
  // Every registered controller that is not an alias is a start, listed or not.
  int controller_starts = 0;
  for (const StartOutcome& o : a.multi_start->starts) {
    controller_starts += o.name.rfind("controller:", 0) == 0 ? 1 : 0;
  }
  EXPECT_GE(controller_starts, 9);
  // Optima ascend, their counts add up to the converged starts, the best start reached the
  // first one.
  int total = 0;
  for (size_t i = 0; i < a.multi_start->optima.size(); ++i) {
    total += a.multi_start->optima[i].count;
    if (i > 0) EXPECT_GT(a.multi_start->optima[i].cost, a.multi_start->optima[i - 1].cost);
  }
  EXPECT_EQ(total, a.multi_start->converged);
  ASSERT_GE(a.multi_start->best, 0);
  EXPECT_EQ(a.multi_start->starts[a.multi_start->best].optimum, 0);
}

// The thread count changes nothing: the same starts, solves and clusters on 1 and 2 threads.
TEST(MultiStartGap, TheResultDoesNotDependOnTheThreadCount) {
  const scenarios::Scenario s = PaperSim();
  GapOptions o = TwoSecondGap({"clik"});
  o.horizon_s = 0.5;
  o.multi_start.threads = 1;
  const GapResult one = ComputeOptimalityGap(s, o);
  o.multi_start.threads = 2;
  const GapResult two = ComputeOptimalityGap(s, o);
  ASSERT_TRUE(one.multi_start && two.multi_start);
  EXPECT_EQ(one.multi_start->threads, 1);
  EXPECT_EQ(two.multi_start->threads, 2);
  ASSERT_EQ(one.multi_start->starts.size(), two.multi_start->starts.size());
  for (size_t i = 0; i < one.multi_start->starts.size(); ++i) {
    const StartOutcome &x = one.multi_start->starts[i], &y = two.multi_start->starts[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.cost, y.cost) << x.name;
    EXPECT_EQ(x.start_cost, y.start_cost) << x.name;
    EXPECT_EQ(x.iterations, y.iterations) << x.name;
    EXPECT_EQ(x.optimum, y.optimum) << x.name;
  }
  EXPECT_EQ(one.optimum.cost, two.optimum.cost);
}

// A fixed-Jacobian plant makes the problem a convex QP: every start reaches one optimum, and
// the perturbations stay within their stated bound of their base.
TEST(MultiStart, AConvexProblemHasOneOptimumFromEveryStart) {
  Matrix36d A;
  A << 0.3, -0.2, 0.1, 0.05, 0.0, 0.02,  //
      0.1, 0.4, -0.1, 0.0, 0.05, 0.0,    //
      -0.05, 0.1, 0.35, 0.02, 0.0, 0.05;
  solvers::TrackingProblemSpec spec;
  spec.sample_time_s = 0.01;
  const int N = 40;
  for (int k = 0; k <= N; ++k) spec.x_d.push_back(Vector3d(0.1 + 0.001 * k, -0.05, 0.02));
  spec.u_d.assign(N, Vector6d::Zero());
  spec.enforce_speed_limits = true;
  spec.qd_max_rad_s = Vector6d::Constant(2.0);
  const solvers::TrackingProblem p(
      std::make_shared<solvers::AffineTaskMap>(A, Vector3d::Zero(), Vector6d::Zero()), spec);
  std::vector<Vector6d> path(N + 1, Vector6d::Zero());
  for (int k = 0; k <= N; ++k) path[k] = Vector6d::Constant(0.01 * k);

  MultiStartOptions o;
  o.perturbed_starts = 6;
  o.seed = 42;
  const std::vector<NamedStart> starts = BuildStarts(p, path, {}, {}, o);
  ASSERT_EQ(starts.size(), 2u + 6u);  // zero, ik-path, six perturbations
  for (size_t i = 2; i < starts.size(); ++i) {
    const NamedStart& base = starts[(i - 2) % 2];
    double d = 0.0;
    for (int k = 0; k < N; ++k) {
      d = std::max(d, (starts[i].guess.u[k] - base.guess.u[k]).cwiseAbs().maxCoeff());
      EXPECT_LE(starts[i].guess.u[k].cwiseAbs().maxCoeff(), 2.0);
    }
    EXPECT_GT(d, 0.0) << starts[i].name;
    EXPECT_LE(d, o.perturbation_fraction * 2.0 * (1.0 + 1e-15)) << starts[i].name;
  }
  // The same seed gives the same guesses; another seed other ones.
  const std::vector<NamedStart> again = BuildStarts(p, path, {}, {}, o);
  EXPECT_EQ(again[5].guess.u[7], starts[5].guess.u[7]);
  o.seed = 43;
  EXPECT_NE(BuildStarts(p, path, {}, {}, o)[5].guess.u[7], starts[5].guess.u[7]);
  o.seed = 42;

  const solvers::RiccatiSolver riccati({});
  const MultiStartResult r = SolveMultiStart(
      p, path, starts,
      [&](const solvers::TrackingProblem& q, const solvers::Trajectory& g) {
        return riccati.Solve(q, &g);
      },
      /*parallel=*/true, o);
  ASSERT_EQ(r.starts.size(), starts.size() + 1);  // + continuation
  EXPECT_EQ(r.starts.back().name, "continuation");
  EXPECT_EQ(r.converged, static_cast<int>(r.starts.size()));
  ASSERT_EQ(r.optima.size(), 1u);
  EXPECT_EQ(r.optima[0].count, r.converged);
  EXPECT_EQ(r.optima[0].first_start, "zero");
  EXPECT_EQ(r.best, 0);
  for (const StartOutcome& s : r.starts) {
    EXPECT_NEAR(s.cost, r.optima[0].cost, 1e-9 * r.optima[0].cost) << s.name;
    EXPECT_LE(s.cost, s.start_cost * (1.0 + 1e-12)) << s.name;
  }
}

TEST(MultiStart, BadOptionsAndPathsAreNamed) {
  solvers::TrackingProblemSpec spec;
  spec.sample_time_s = 0.01;
  spec.x_d.assign(11, Vector3d::Zero());
  spec.u_d.assign(10, Vector6d::Zero());
  const solvers::TrackingProblem p(std::make_shared<solvers::AffineTaskMap>(
                                       Matrix36d::Identity(), Vector3d::Zero(), Vector6d::Zero()),
                                   spec);
  auto message = [&](MultiStartOptions o, const std::vector<Vector6d>& path) {
    try {
      BuildStarts(p, path, {}, {}, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::vector<Vector6d> path(11, Vector6d::Zero());
  MultiStartOptions o;
  o.perturbed_starts = -1;
  EXPECT_NE(message(o, path).find("starts: expected a count >= 0"), std::string::npos);
  o = {};
  o.perturbation_fraction = 0.0;
  EXPECT_NE(message(o, path).find("perturbation_fraction"), std::string::npos);
  o = {};
  o.threads = -2;
  EXPECT_NE(message(o, path).find("threads"), std::string::npos);
  EXPECT_NE(message({}, std::vector<Vector6d>(5)).find("path: expected 11 samples, got 5"),
            std::string::npos);
  // A start that could not be built is reported with its reason and never solved.
  NamedStart broken{"broken", {}, "the controller's run failed: planted"};
  const std::vector<NamedStart> starts = BuildStarts(p, path, {}, {broken}, {});
  ASSERT_EQ(starts[2].name, "controller:broken");
  const MultiStartResult r =
      SolveMultiStart(p, path, starts,
                      [](const solvers::TrackingProblem& q, const solvers::Trajectory& g) {
                        return solvers::RiccatiSolver({}).Solve(q, &g);
                      },
                      false, {});
  EXPECT_FALSE(r.starts[2].converged);
  EXPECT_EQ(r.starts[2].failure, "the controller's run failed: planted");
  EXPECT_EQ(r.starts[2].optimum, -1);
}

}  // namespace
}  // namespace lyapac::verify
