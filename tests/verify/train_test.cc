// lyapac train (verify/train.h) on a short paper-sim horizon: the correction it fits lowers
// ac-certified's gap, it is deterministic by seed on any number of threads, and the ground truth
// does not depend on it.
#include "verify/train.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "controller/certified.h"
#include "scenarios/scenario.h"
#include "solvers/ground_truth.h"
#include "verify/optimality_gap.h"

namespace lyapac::verify {
namespace {

scenarios::Scenario PaperSim() {
  return scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml");
}

// A small training: the optimum over 2 s, labels to 1.6 s, re-solves over 0.5 s.
TrainOptions Small(int threads) {
  TrainOptions o;
  o.horizon_s = 2.0;
  o.data_end_s = 1.6;
  o.label_horizon_s = 0.5;
  o.perturbation_every_steps = 40;
  o.threads = threads;
  o.multi_start.perturbed_starts = 2;
  return o;
}

GapResult Gap(const controller::RunSpec& run, double H) {
  GapOptions g;
  g.horizon_s = H;
  g.controllers = {"ac-certified", "ac-certified-prior"};
  g.cross_check_ipopt = false;
  g.multi_start.perturbed_starts = 2;
  return ComputeOptimalityGap(run, g);
}

TEST(Train, TheCorrectionLowersTheGapAndTheGroundTruthDoesNotDependOnIt) {
  const scenarios::Scenario s = PaperSim();
  const TrainResult r = TrainCorrection(s.run(), Small(2));
  EXPECT_EQ(r.solves, 2 * (800 / 40 + 1));
  EXPECT_EQ(r.solves_failed, 0);
  EXPECT_GT(r.samples_optimum, 100);
  EXPECT_GT(r.samples_perturbed, 100);
  // The fit explains most of what the prior leaves out.
  EXPECT_LT(r.rms_residual_rad_s, 0.1 * r.rms_target_rad_s);
  EXPECT_EQ(r.correction.provenance.model, "ur10");
  EXPECT_EQ(r.correction.provenance.seed, s.seed);

  controller::RunSpec trained = s.run();
  trained.options.Mutable<controller::CertifiedOptions>().correction =
      std::make_shared<controller::TrainedCorrection>(r.correction);
  const GapResult before = Gap(s.run(), 2.0);
  const GapResult after = Gap(trained, 2.0);
  ASSERT_TRUE(before.optimum_converged());
  ASSERT_TRUE(after.optimum_converged());
  // The same optimum with and without weights (the starts run without them), bit for bit.
  EXPECT_EQ(after.optimum.cost, before.optimum.cost);
  EXPECT_EQ(after.initial_guess, before.initial_guess);
  EXPECT_EQ(r.correction.provenance.optimum_cost, before.optimum.cost);
  const double untrained = before.controllers[0].relative_gap;
  const double with = after.controllers[0].relative_gap;
  // Measured 0.10 % at H = 5 s with README's training; here a much smaller one at H = 2 s.
  EXPECT_LT(with, 0.25 * untrained) << "untrained " << untrained << ", trained " << with;
  EXPECT_LT(with, 0.1);
  // The prior is the same controller either way.
  EXPECT_EQ(after.controllers[1].cost, before.controllers[1].cost);
}

// The target's co-state index: where no bound binds, u_d(k) − T R⁻¹ costate[k] is the optimum's
// own u(k) (stationarity of (eq. 5) in u(k), the co-state of (eq. 7)); costate[k − 1] is not.
TEST(Train, TheTargetIsTheOptimumsCommandWhereNoBoundBinds) {
  const scenarios::Scenario s = PaperSim();
  const GapResult g = Gap(s.run(), 2.0);
  ASSERT_TRUE(g.optimum_converged());
  controller::RunSpec run = s.run();
  run.duration_s = g.horizon_steps * run.common.sample_time_s;
  const auto reference = controller::MakeTrajectory(run.reference);
  const solvers::TrackingProblemSpec spec =
      solvers::MakeGroundTruthSpec(solvers::MakeGroundTruthSetup(run, g.horizon_steps), *reference);
  const solvers::Trajectory& x = g.optimum.solution;
  double worst = 0.0, shifted = 0.0;
  int free_steps = 0;
  for (int k = 1; k < g.horizon_steps; ++k) {
    const bool bound = (x.u[k].cwiseAbs() - 0.999 * s.model.qd_max_rad_s).maxCoeff() > 0.0;
    if (bound) continue;
    ++free_steps;
    worst = std::max(worst, (CostateTarget(spec, g.optimum.costate, 0, k) - x.u[k]).norm());
    const Vector6d off =
        spec.u_d[k] - spec.sample_time_s * spec.R.inverse() * g.optimum.costate[k - 1];
    shifted = std::max(shifted, (off - x.u[k]).norm());
  }
  ASSERT_GT(free_steps, 500);
  EXPECT_LT(worst, 1e-7);  // the interior point's KKT tolerance, in rad/s
  EXPECT_GT(shifted, 1e-4);
}

TEST(Train, DeterministicBySeedOnAnyNumberOfThreads) {
  const scenarios::Scenario s = PaperSim();
  TrainOptions o = Small(1);
  o.horizon_s = o.data_end_s = 1.0;
  o.perturbation_every_steps = 100;
  const TrainResult one = TrainCorrection(s.run(), o);
  o.threads = 2;
  const TrainResult two = TrainCorrection(s.run(), o);
  EXPECT_EQ(one.correction.A, two.correction.A);
  o.seed = 99;
  const TrainResult other = TrainCorrection(s.run(), o);
  EXPECT_EQ(other.seed, 99u);
  EXPECT_NE(other.correction.A, one.correction.A);
}

TEST(Train, BadOptionsAndUnsupportedRunsAreRefused) {
  const scenarios::Scenario s = PaperSim();
  TrainOptions o = Small(1);
  o.data_end_s = 3.0;
  try {
    TrainCorrection(s.run(), o);
    ADD_FAILURE() << "data_end_s > horizon_s accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("data_end_s"), std::string::npos) << e.what();
  }
  controller::RunSpec prev = s.run();
  prev.feedforward = controller::FeedForwardRule::kPreviousJacobian;
  EXPECT_THROW(TrainCorrection(prev, Small(1)), std::invalid_argument);
  o = Small(1);
  o.ridge = 0.0;
  EXPECT_THROW(TrainCorrection(s.run(), o), std::invalid_argument);
  // The gap's single start from the cheapest listed run could be the trained controller's.
  controller::RunSpec trained = s.run();
  trained.options.Mutable<controller::CertifiedOptions>().correction =
      std::make_shared<controller::TrainedCorrection>();
  GapOptions best;
  best.horizon_s = 1.0;
  best.controllers = {"ac-certified"};
  best.initial_guess = GapInitialGuess::kBestController;
  try {
    ComputeOptimalityGap(trained, best);
    ADD_FAILURE() << "initial_guess best accepted with weights";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("initial_guess"), std::string::npos) << e.what();
  }
  // An optimum that never leaves the gate's closed band carries no label.
  o = Small(1);
  o.gate_low_m = 10.0;
  o.gate_high_m = 20.0;
  EXPECT_THROW(TrainCorrection(s.run(), o), std::runtime_error);
}

}  // namespace
}  // namespace lyapac::verify
