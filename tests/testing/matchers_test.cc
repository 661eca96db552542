// lyapac::bounds (testing/matchers.h, library lyapac::testing): each matcher passes on a case that
// holds, and fails on purpose on one that does not, with the numbers and a counterexample file in
// its message; the files read back (ReplayLyapunovDecrease reproduces the recorded ΔV exactly).
#include "testing/matchers.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include "controller/baselines.h"
#include "controller/linalg.h"
#include "controller/registry.h"
#include "scenarios/scenario.h"
#include "solvers/ipopt_solver.h"
#include "solvers/task_map.h"
#include "tests/solvers/test_problems.h"

namespace lyapac::bounds {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A user-style controller: u = J⁺(G/T + K e) with any gain K [1/s] (K < 0 pushes e away).
class GainController final : public controller::KinematicController {
 public:
  GainController(const ur::UrModel& model, const controller::CommonOptions& common,
                 controller::FeedForward ff, double gain_1_s)
      : KinematicController(model, common, std::move(ff)), gain_(gain_1_s) {}
  std::string_view name() const override { return "gain"; }

 protected:
  void ComputeCommand(int, controller::StepOutput* out) override {
    Matrix63d J_pinv;
    controller::JacobianPseudoInverse(out->J, common_.pinv_rel_tol, &J_pinv);
    out->u_raw.noalias() = J_pinv * (out->G / common_.sample_time_s + gain_ * out->e);
  }

 private:
  double gain_;
};

const std::string kSim = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml";

struct Fixture : ::testing::Test {
  Fixture() : scenario(scenarios::LoadScenario(kSim)) {
    scenario.q0 << 0.0, -1.2, 1.3, -1.6, -1.57, 0.3;  // away from singularities
    reference = controller::MakeTrajectory(scenario.reference);
  }
  ControllerFactory Gain(double gain) const {
    return [this, gain] {
      const controller::FeedForward ff(controller::FeedForwardRule::kZero, scenario.model,
                                       *reference, scenario.common.sample_time_s, 0, scenario.q0,
                                       scenario.common.pinv_rel_tol);
      return std::make_unique<GainController>(scenario.model, scenario.common, ff, gain);
    };
  }
  LyapunovRegion Region() const {
    LyapunovRegion r = LyapunovRegion::AroundJoints(scenario.q0, 0.2);
    r.reference = scenario.reference;
    return r;
  }
  template <typename M, typename T>
  static std::string Explain(const M& matcher, const T& value, bool* matched) {
    ::testing::StringMatchResultListener listener;
    *matched = ::testing::ExplainMatchResult(matcher, value, &listener);
    return listener.str();
  }
  scenarios::Scenario scenario;
  std::unique_ptr<controller::Trajectory> reference;
};

using DecreasesLyapunovOnTest = Fixture;

TEST_F(DecreasesLyapunovOnTest, HoldsForAStabilisingGain) {
  LyapunovDecreaseOptions o;
  o.samples = 500;
  EXPECT_THAT(Gain(5.0), DecreasesLyapunovOn(Region(), o));
}

TEST_F(DecreasesLyapunovOnTest, FailsOnPurposeWithTheNumbersAndAReplayableFile) {
  LyapunovDecreaseOptions o;
  o.samples = 300;
  bool matched = true;
  const std::string msg = Explain(DecreasesLyapunovOn(Region(), o), Gain(-5.0), &matched);
  EXPECT_FALSE(matched);
  EXPECT_THAT(msg, HasSubstr("gain: ΔV ≥ 0 at 300 of 300 states"));
  EXPECT_THAT(msg, HasSubstr("max ΔV/V = "));
  EXPECT_THAT(msg, HasSubstr("worst state #"));
  EXPECT_THAT(msg, HasSubstr("q = ["));
  EXPECT_THAT(msg, HasSubstr("constants: T = 0.002 s, ‖Q‖ = λ_max(Q) = 10, λ_min(Q) = 10"));
  EXPECT_THAT(msg, HasSubstr("counterexample: "));
  // The file replays to the recorded numbers exactly.
  const LyapunovDecreaseResult r = CheckLyapunovDecrease(Gain(-5.0), Region(), o);
  ASSERT_FALSE(r.holds());
  ASSERT_TRUE(fs::exists(r.counterexample_file)) << r.counterexample_file;
  EXPECT_THAT(msg, HasSubstr(r.counterexample_file));
  auto c = Gain(-5.0)();
  const DecreaseState replay = ReplayLyapunovDecrease(r.counterexample_file, c.get());
  EXPECT_EQ(replay.dV, r.worst.dV);
  EXPECT_EQ(replay.index, r.worst.index);
  EXPECT_GT(replay.dV, 0.0);
}

TEST_F(DecreasesLyapunovOnTest, DeterministicForASeedAndBudgetsOverridable) {
  LyapunovDecreaseOptions o;
  o.samples = 200;
  const LyapunovDecreaseResult a = CheckLyapunovDecrease(Gain(5.0), Region(), o);
  const LyapunovDecreaseResult b = CheckLyapunovDecrease(Gain(5.0), Region(), o);
  EXPECT_EQ(a.evaluated, 200);
  EXPECT_EQ(a.max_ratio, b.max_ratio);
  EXPECT_EQ(a.worst.index, b.worst.index);
  o.seed = 2;
  const LyapunovDecreaseResult c = CheckLyapunovDecrease(Gain(5.0), Region(), o);
  EXPECT_NE(a.max_ratio, c.max_ratio);
  // One step of K e over T shrinks V by about (1 − KT)²: ΔV/V ≈ −2KT = −0.02 at most.
  EXPECT_LT(a.max_ratio, 0.0);
  EXPECT_GT(a.max_ratio, -0.03);
}

TEST_F(DecreasesLyapunovOnTest, InvalidRegionNamesTheField) {
  LyapunovRegion r = Region();
  r.error_max_m = 0.001;  // below error_min_m
  try {
    CheckLyapunovDecrease(Gain(5.0), r, {});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("region.error_max_m"));
  }
}

// A synthetic run: ‖e‖ per step.
std::vector<controller::StepRecord> SyntheticRun(const std::vector<double>& e_norms) {
  std::vector<controller::StepRecord> steps;
  for (std::size_t k = 0; k < e_norms.size(); ++k) {
    controller::StepRecord s;
    s.t = 0.002 * static_cast<double>(k);
    s.e = Vector3d(e_norms[k], 0.0, 0.0);
    s.e_norm = e_norms[k];
    s.x_d = Vector3d(0.1 * static_cast<double>(k), 0.0, 0.0);
    steps.push_back(s);
  }
  return steps;
}

using StaysInsideUubBallTest = Fixture;

TEST_F(StaysInsideUubBallTest, HoldsForAClikRun) {
  controller::SimulationOptions sim;
  sim.duration_s = 3.0;
  sim.q0 = scenario.q0;
  auto c = controller::MakeController(scenario, "clik");
  const controller::SimulationResult run = controller::Simulate(*reference, c.get(), sim);
  EXPECT_THAT(run, StaysInsideUubBall(1e-3));
}

TEST_F(StaysInsideUubBallTest, FailsOnPurposeWhenTheRunLeaves) {
  bool matched = true;
  const auto steps = SyntheticRun({0.1, 0.05, 0.005, 0.004, 0.02, 0.003});
  const std::string msg = Explain(StaysInsideUubBall(0.01), steps, &matched);
  EXPECT_FALSE(matched);
  EXPECT_THAT(msg, HasSubstr("enters ‖e‖ ≤ 0.01 m at step 2, then 1 of the 3 later steps lie "
                             "outside; largest ‖e‖ after entry 0.02 m at step 4"));
  EXPECT_THAT(msg, HasSubstr("counterexample: "));
  const UubBallResult r = CheckUubBall(steps, 0.01);
  ASSERT_TRUE(fs::exists(r.counterexample_file));
  EXPECT_EQ(r.worst_step, 4);
}

TEST_F(StaysInsideUubBallTest, FailsOnPurposeWhenTheRunNeverEnters) {
  bool matched = true;
  const std::string msg =
      Explain(StaysInsideUubBall(0.01), SyntheticRun({0.3, 0.2, 0.25}), &matched);
  EXPECT_FALSE(matched);
  EXPECT_THAT(msg,
              HasSubstr("never enters ‖e‖ ≤ 0.01 m in 3 steps; closest ‖e‖ = 0.2 m at step 1"));
  EXPECT_TRUE(::testing::Value(SyntheticRun({0.3, 0.005, 0.001}), StaysInsideUubBall(0.01)));
}

// A small UR10 tracking problem (N = 20) around the fixture's q0.
solvers::TrackingProblem SmallProblem(const scenarios::Scenario& s) {
  const auto map = std::make_shared<solvers::Ur10TaskMap>(s.model);
  solvers::TrackingProblemSpec spec;
  spec.sample_time_s = 0.01;
  spec.Q = 10.0 * Matrix3d::Identity();
  spec.R = 0.1 * Matrix6d::Identity();
  spec.q0 = s.q0;
  Vector3d x0;
  Matrix36d J;
  map->Evaluate(s.q0, &x0, &J);
  for (int k = 0; k <= 20; ++k) spec.x_d.push_back(x0 + Vector3d(0.002 * k, 0.0, -0.001 * k));
  for (int k = 0; k < 20; ++k) spec.u_d.push_back(Vector6d::Zero());
  spec.enforce_speed_limits = true;
  spec.qd_max_rad_s = s.model.qd_max_rad_s;
  return solvers::TrackingProblem(map, spec);
}

using IsKktPointTest = Fixture;

TEST_F(IsKktPointTest, HoldsAtTheIpoptOptimum) {
  const solvers::TrackingProblem p = SmallProblem(scenario);
  const solvers::Summary s = solvers::IpoptSolver({}).Solve(p, nullptr);
  ASSERT_TRUE(s.converged()) << s.FullReport();
  // Ipopt's tol is 1e-10 on the scaled problem; 1e-6 leaves room for its scaling.
  EXPECT_THAT(s, IsKktPoint(p, 1e-6));
  EXPECT_THAT(s.solution, IsKktPoint(p, 1e-6));
}

TEST_F(IsKktPointTest, FailsOnPurposeAtTheZeroControlGuess) {
  const solvers::TrackingProblem p = SmallProblem(scenario);
  const solvers::Trajectory guess = p.ZeroControlGuess();
  bool matched = true;
  const std::string msg = Explain(IsKktPoint(p, 1e-6), guess, &matched);
  EXPECT_FALSE(matched);
  EXPECT_THAT(msg, HasSubstr("stationarity "));
  EXPECT_THAT(msg, HasSubstr("projected reduced gradient"));
  EXPECT_THAT(msg, HasSubstr("worst at step k = "));
  EXPECT_THAT(msg, HasSubstr("counterexample: "));
  const KktResult r = CheckKkt(p, guess, 1e-6, std::nan(""), "");
  EXPECT_EQ(r.stationarity, p.ProjectedReducedGradient(guess.u));
  const solvers::Trajectory back = ReadTrajectoryFile(r.counterexample_file);
  ASSERT_EQ(back.u.size(), guess.u.size());
  EXPECT_EQ(back.u[3], guess.u[3]);
  EXPECT_EQ(back.q[7], guess.q[7]);
  // Broken dynamics: q(1) moved off the rollout.
  solvers::Trajectory broken = solvers::IpoptSolver({}).Solve(p, nullptr).solution;
  broken.q[1](0) += 1e-3;
  const std::string msg2 = Explain(IsKktPoint(p, 1e-6), broken, &matched);
  EXPECT_FALSE(matched);
  EXPECT_THAT(msg2, HasSubstr("dynamics residual 1.000e-03 rad"));
}

using HasOptimalityGapBelowTest = Fixture;

TEST_F(HasOptimalityGapBelowTest, HoldsWithRoomAndFailsOnPurposeBelowTheMeasuredGap) {
  const GapHorizon horizon{scenario, 0.1};
  const GapCheckResult r = CheckOptimalityGap(Gain(5.0), 0.25, horizon, {});
  ASSERT_TRUE(solvers::IsConverged(r.optimum_status));
  EXPECT_EQ(r.horizon_steps, 50);
  // The optimum is no worse than the controller it was started from.
  EXPECT_GE(r.relative_gap, -1e-9);
  EXPECT_THAT(Gain(5.0), HasOptimalityGapBelow(r.relative_gap * 2.0 + 1e-6, horizon));
  bool matched = true;
  const std::string msg =
      Explain(HasOptimalityGapBelow(r.relative_gap / 2.0, horizon), Gain(5.0), &matched);
  EXPECT_FALSE(matched);
  EXPECT_THAT(msg, HasSubstr("gain: relative gap "));
  EXPECT_THAT(msg, HasSubstr("against the optimum"));
  EXPECT_THAT(msg, HasSubstr("over N = 50 steps of T = 0.002 s"));
  EXPECT_THAT(msg, HasSubstr("largest stage-cost excess"));
  EXPECT_THAT(msg, HasSubstr("counterexample: "));
}

// What GoogleTest prints for a factory and a run ("16-byte object <B0-C6 …>" before).
TEST_F(DecreasesLyapunovOnTest, FactoriesAndRunsPrintWhatTheyAre) {
  EXPECT_EQ(::testing::PrintToString(Gain(5.0)),
            "a controller factory making 'gain' (T = 0.002 s)");
  EXPECT_EQ(::testing::PrintToString(ControllerFactory()), "an empty controller factory");
  auto c = Gain(5.0)();
  controller::SimulationOptions o = scenario.simulation();
  o.duration_s = 0.1;
  const controller::SimulationResult run = controller::Simulate(*reference, c.get(), o);
  const std::string printed = ::testing::PrintToString(run);
  EXPECT_THAT(printed, HasSubstr("a run of 50 steps (0.1 s), final ‖e‖ = "));
  EXPECT_THAT(printed, HasSubstr(" m, rms ‖e‖ (last 20 %) = "));
}

// ScenarioSetUp: a scenario's factories, feed-forward, region and named runs without the
// 7-argument FeedForward constructor or `region.reference = scenario.reference` by hand.
TEST_F(DecreasesLyapunovOnTest, ScenarioSetUpBuildsControllersRegionsAndNamedRuns) {
  scenarios::Scenario s = scenario;
  s.duration_s = 2.0;
  const ScenarioSetUp setup(s);
  const LyapunovRegion region = setup.Region(0.2);
  EXPECT_EQ(region.q_min_rad, (s.q0.array() - 0.2).matrix());
  EXPECT_EQ(region.reference.type, s.reference.type);
  EXPECT_EQ(region.reference.center_m, s.reference.center_m);
  EXPECT_EQ(region.duration_s, 2.0);
  LyapunovDecreaseOptions o;
  o.samples = 200;
  EXPECT_THAT(setup.Factory("clik"), DecreasesLyapunovOn(region, o));
  EXPECT_EQ(::testing::PrintToString(setup.Factory("clik")),
            "a controller factory making 'clik' (T = 0.002 s)");
  // A user's controller gets the scenario's feed-forward in one call.
  const ControllerFactory gain = [&setup] {
    const scenarios::Scenario& sc = setup.scenario();
    return std::make_unique<GainController>(sc.model, sc.common, setup.MakeFeedForward(), 5.0);
  };
  EXPECT_THAT(gain, DecreasesLyapunovOn(region, o));
  const NamedRun run = setup.Simulate(setup.Factory("clik"));
  EXPECT_EQ(run.controller, "clik");
  EXPECT_EQ(run.result.summary.steps, 1000);
  EXPECT_THAT(::testing::PrintToString(run), HasSubstr("a run of clik: 1000 steps (2 s), final "));
  bool matched = true;
  const std::string msg = Explain(StaysInsideUubBall(1e-9), run, &matched);
  EXPECT_FALSE(matched) << msg;
}

}  // namespace
}  // namespace lyapac::bounds
