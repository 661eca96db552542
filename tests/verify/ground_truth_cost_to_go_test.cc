// Bound-checking suite, part 3: the ground-truth cost-to-go (CostToGo::kGroundTruth). J(k) and
// J(k+1) are finite-horizon optimal costs found by the Riccati interior point (spot-checked by
// Ipopt); the tests pin down what the math
// guarantees about them: the problems are the ones the documentation states (rebuilt here
// independently and solved by another backend, NLopt), V_N(k) ≤ ψ̃(k) + V_N(k+1) for the applied
// command (dynamic programming), ΔL_c assembles from them as (eq. 18) says, unreachable states are
// reported and not evaluated, and the sweep stays deterministic with threads.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>

#include "controller/actor_critic.h"
#include "controller/registry.h"
#include "scenarios/scenario.h"
#include "solvers/ground_truth.h"
#include "solvers/nlopt_solver.h"
#include "solvers/task_map.h"
#include "ur/kinematics.h"
#include "verify/constants.h"
#include "verify/lyapunov.h"
#include "verify/sampling.h"
#include "verify/sweep.h"
#include "verify/trajectory_check.h"
#include "verify_test_util.h"

namespace lyapac::verify {
namespace {

using testing::Paper;
using testing::QuickConstants;

// A state whose x_d(k) is reachable by construction: x_d(k) = f(q + δ) with |δ_j| ≤ 0.3 rad,
// the weights those of a sampled state.
VerifyState ReachableState(const scenarios::Scenario& sc, int i) {
  VerifyState st;
  DrawState(StateSpaceOf(sc, "ac"), SamplingOptions{}, SamplerKind::kUniform, i, &st);
  std::mt19937_64 rng(1000 + i);
  std::uniform_real_distribution<double> d(-0.3, 0.3);
  // Stay clear of the ±2π box edge so q + δ is a configuration of the same box.
  for (int j = 0; j < 6; ++j) st.q[j] = std::clamp(st.q[j], -5.5, 5.5);
  Vector6d delta;
  for (int j = 0; j < 6; ++j) delta[j] = d(rng);
  ur::Ur10Data data(sc.model);
  ur::ComputeForwardKinematics(sc.model, st.q + delta, &data);
  const Vector3d target = data.p_BE;
  ur::ComputeForwardKinematics(sc.model, st.q, &data);
  st.e = target - data.p_BE;
  return st;
}

LyapunovOptions GroundTruthOptions(int horizon_steps) {
  LyapunovOptions lo;
  lo.cost_to_go = lyapunov::CostToGo::kGroundTruth;
  lo.horizon_steps = horizon_steps;
  return lo;
}

// The reference of a state as documented in lyapunov.h, written independently of the library's.
class TestShiftedReference final : public controller::Trajectory {
 public:
  TestShiftedReference(const controller::Trajectory& r, double t0, Vector3d xd0)
      : r_(r), t0_(t0), xd0_(std::move(xd0)) {}
  Vector3d Position(double t) const override {
    return xd0_ + (r_.Position(t0_ + t) - r_.Position(t0_));
  }

 private:
  const controller::Trajectory& r_;
  double t0_;
  Vector3d xd0_;
};

// The documented problems, rebuilt from the public ground-truth builder and solved by NLopt
// (an independent backend); J(k), J(k+1) and the command u(k) of the evaluator's own step must
// match. NLopt agrees with Ipopt to 1e-6 relative on speed-limited problems
// (tests/solvers/backend_contract_test.cc); the tolerance is that.
TEST(GroundTruthCostToGo, SolvesTheDocumentedProblemsAsAnotherBackendDoes) {
  const scenarios::Scenario sc = Paper("paper-sim");
  const lyapunov::DesignConstants c = QuickConstants(sc);
  const LyapunovOptions lo = GroundTruthOptions(20);
  LyapunovEvaluator ev(sc, c, lo);
  const auto ref = controller::MakeTrajectory(sc.reference);
  const auto map = std::make_shared<const solvers::Ur10TaskMap>(sc.model);
  const double T = sc.common.sample_time_s;
  for (int i = 0; i < 4; ++i) {
    const VerifyState st = ReachableState(sc, i);
    LyapunovResult r;
    ev.Evaluate(st, &r);
    ASSERT_TRUE(r.ok) << ToString(r.failure);
    EXPECT_EQ(r.dL_cost, 2.0 * c.gamma * (r.J_k1 - r.J_k));

    const Vector3d xd0 = ev.Position(st.q) + st.e;
    const TestShiftedReference shifted(*ref, st.t_ref_s, xd0);
    solvers::GroundTruthSetup g;
    g.model = sc.model;
    g.common = sc.common;
    g.feedforward = sc.feedforward;
    g.q0 = st.q;
    g.horizon_steps = lo.horizon_steps + 1;
    g.enforce_speed_limits = true;  // paper-sim clamps
    g.enforce_position_limits = false;
    const solvers::TrackingProblemSpec full = solvers::MakeGroundTruthSpec(g, shifted);
    solvers::TrackingProblemSpec a = full, b = full;
    a.x_d.pop_back();
    a.u_d.pop_back();
    b.x_d.erase(b.x_d.begin());
    b.u_d.erase(b.u_d.begin());
    b.q0 = st.q + T * r.u;  // q(k+1) of the evaluator's step
    const solvers::TrackingProblem pa(map, a), pb(map, b);
    const solvers::Summary na = solvers::NloptSolver({}).Solve(pa);
    const solvers::Summary nb = solvers::NloptSolver({}).Solve(pb);
    ASSERT_TRUE(na.converged()) << na.FullReport();
    ASSERT_TRUE(nb.converged()) << nb.FullReport();
    EXPECT_NEAR(r.J_k, na.cost, 1e-6 * na.cost) << "state " << i;
    EXPECT_NEAR(r.J_k1, nb.cost, 1e-6 * nb.cost) << "state " << i;
    // ψ̃(k): the problem's first stage cost at the applied command.
    EXPECT_NEAR(r.psi_ground_truth, pa.InitialStateCost() + pa.ControlCost(0, r.u, nullptr),
                1e-14 * std::max(1.0, r.psi_ground_truth));
  }
}

// Dynamic programming: u(k), then the first N−1 optimal controls from q(k+1), is a candidate for
// J(k)'s problem (the two problems share x_d and u_d on the overlap), so
// V_N(k) ≤ ψ̃(k) + V_{N−1}(k+1) ≤ ψ̃(k) + V_N(k+1): the Bellman slack ΔJ + ψ̃(k) is ≥ 0 up to
// the solves' accuracy (tol 1e-10 on a problem with O(1) curvature: 1e-8 relative is two
// orders above it). A negative slack beyond that means the problems do not overlap as documented.
TEST(GroundTruthCostToGo, BellmanSlackIsNonNegative) {
  for (const char* name : {"paper-sim", "paper-experiment"}) {
    const scenarios::Scenario sc = Paper(name);
    const lyapunov::DesignConstants c = QuickConstants(sc);
    const LyapunovOptions lo = GroundTruthOptions(25);
    LyapunovEvaluator ev(sc, c, lo);
    for (int i = 0; i < 12; ++i) {
      LyapunovResult r;
      ev.Evaluate(ReachableState(sc, i), &r);
      ASSERT_TRUE(r.ok) << name << " state " << i << ": " << ToString(r.failure);
      EXPECT_GE(r.bellman_slack, -1e-8 * std::max(1.0, r.J_k)) << name << " state " << i;
      EXPECT_GT(r.solver_iterations, 0);
    }
  }
}

// The start policy (LyapunovOptions::ground_truth_starts): more starts never raise J(k) or
// J(k+1) (each keeps the lowest converged cost), one start is the policy of before (J(k) from
// zero, J(k+1) warm from it), and what the further starts lowered is counted (measured: none of
// the 48 costs here, nor of 44 at N = 1000; the starts are insurance, not a correction seen).
TEST(GroundTruthCostToGo, MoreStartsNeverRaiseTheCostToGo) {
  const scenarios::Scenario sc = Paper("paper-experiment");
  const double T = sc.common.sample_time_s;
  const auto ref = controller::MakeTrajectory(sc.reference);
  const GroundTruthCostToGo one(sc, 100, 1e-10, 0.0, 1), two(sc, 100, 1e-10, 0.0, 2),
      three(sc, 100, 1e-10, 0.0, 3);
  int lowered2 = 0, lowered3 = 0, solved = 0;
  for (int i = 0; i < 24; ++i) {
    const VerifyState st = ReachableState(sc, i);
    ur::Ur10Data data(sc.model);
    ur::ComputeForwardKinematics(sc.model, st.q, &data);
    const Vector3d x_d = data.p_BE + st.e;
    const Vector6d u = Vector6d::Constant(0.05 * ((i % 5) - 2));
    const Vector6d q1 = st.q + T * u;
    GroundTruthCostToGo::Result r1, r2, r3;
    if (!one.Compute(st.q, x_d, st.t_ref_s, q1, u, &r1)) continue;
    ASSERT_TRUE(two.Compute(st.q, x_d, st.t_ref_s, q1, u, &r2)) << ToString(r2.failure);
    ASSERT_TRUE(three.Compute(st.q, x_d, st.t_ref_s, q1, u, &r3)) << ToString(r3.failure);
    ++solved;
    EXPECT_EQ(r1.lowered_by_starts, 0);
    for (const auto* r : {&r2, &r3}) {
      EXPECT_LE(r->J_k, r1.J_k) << "state " << i;
      EXPECT_LE(r->J_k1, r1.J_k1) << "state " << i;
      EXPECT_EQ(r->psi, r1.psi);
      EXPECT_GE(r->iterations, r1.iterations);
    }
    EXPECT_LE(r3.J_k, r2.J_k);
    EXPECT_LE(r3.J_k1, r2.J_k1);
    lowered2 += r2.lowered_by_starts;
    lowered3 += r3.lowered_by_starts;
  }
  EXPECT_GE(solved, 12);
  std::cerr << "note: " << solved << " states, starts 2 lowered " << lowered2
            << " of the costs, starts 3 " << lowered3 << "\n";
  EXPECT_THROW(GroundTruthCostToGo(sc, 10, 1e-10, 0.0, 0), std::invalid_argument);
  EXPECT_THROW(GroundTruthCostToGo(sc, 10, 1e-10, 0.0, 4), std::invalid_argument);
  LyapunovOptions bad = GroundTruthOptions(10);
  bad.ground_truth_starts = 0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("ground_truth_starts: expected 1, 2 or 3, got 0"), std::string::npos) << why;
}

// A reference out of reach has no IK path for the feed-forward: counted, not a crash.
TEST(GroundTruthCostToGo, UnreachableReferenceIsReportedNotEvaluated) {
  const scenarios::Scenario sc = Paper("paper-sim");
  const lyapunov::DesignConstants c = QuickConstants(sc);
  const LyapunovOptions lo = GroundTruthOptions(10);
  LyapunovEvaluator ev(sc, c, lo);
  VerifyState st = ReachableState(sc, 0);
  // 3 m from the base: beyond the UR10's 1.3 m reach.
  st.e = Vector3d(3.0, 0.0, 0.0) - ev.Position(st.q);
  LyapunovResult r;
  ev.Evaluate(st, &r);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, EvalFailure::kUnreachable);
  EXPECT_EQ(ToString(r.failure), "unreachable_ik");
}

TEST(GroundTruthCostToGo, RejectsInvalidOptions) {
  const scenarios::Scenario sc = Paper("paper-sim");
  LyapunovOptions lo = GroundTruthOptions(0);
  std::string why;
  EXPECT_FALSE(lo.IsValid(&why));
  EXPECT_NE(why.find("horizon_steps"), std::string::npos);
  lo.horizon_steps = 10;
  lo.ground_truth_tol = 0.0;
  EXPECT_FALSE(lo.IsValid(&why));
  EXPECT_NE(why.find("ground_truth_tol"), std::string::npos);
  EXPECT_THROW(GroundTruthCostToGo(sc, 0, 1e-10), std::invalid_argument);
  EXPECT_THROW(GroundTruthCostToGo(sc, 10, -1.0), std::invalid_argument);
  EXPECT_EQ(lyapunov::CostToGoFromString("ground_truth"), lyapunov::CostToGo::kGroundTruth);
  EXPECT_EQ(ToString(lyapunov::CostToGo::kGroundTruth), "ground_truth");
}

// Ipopt spot checks: which states are checked is a function of the state alone (about the
// stated fraction of them), a checked state's two Riccati costs agree with Ipopt's to the solver
// tests' 1e-8 relative, and the sweep carries the checks through samples.csv into the summary
// (verify.json block ground_truth_spot_checks).
TEST(GroundTruthCostToGo, IpoptSpotChecksAStatedFractionAndAgrees) {
  const scenarios::Scenario sc = Paper("paper-sim");
  const GroundTruthCostToGo half(sc, 10, 1e-10, 0.5);
  int chosen = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const VerifyState st = ReachableState(sc, i);
    const bool c = half.SpotChecked(st.q, st.e, st.t_ref_s);
    EXPECT_EQ(c, half.SpotChecked(st.q, st.e, st.t_ref_s));
    chosen += c;
  }
  // Binomial(400, 0.5): standard deviation 10; ±60 is 6σ.
  EXPECT_NEAR(chosen, n / 2, 60);
  EXPECT_THROW(GroundTruthCostToGo(sc, 10, 1e-10, 1.5), std::invalid_argument);
  EXPECT_THROW(GroundTruthCostToGo(sc, 10, 1e-10, -0.1), std::invalid_argument);
  LyapunovOptions bad = GroundTruthOptions(10);
  bad.ground_truth_spot_check_fraction = 2.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("ground_truth_spot_check_fraction"), std::string::npos) << why;

  const lyapunov::DesignConstants c = QuickConstants(sc);
  SweepOptions o;
  o.samples_per_sampler = 6;
  o.lyapunov = GroundTruthOptions(25);
  o.lyapunov.ground_truth_spot_check_fraction = 1.0;
  const auto records = RunSweep(sc, c, o);
  int ok = 0;
  for (const auto& r : records) {
    if (!r.ok) continue;
    ++ok;
    EXPECT_TRUE(r.spot_checked) << r.global_index;
    EXPECT_LE(r.spot_rel_diff, 1e-8) << r.global_index;  // false for NaN (Ipopt failed)
  }
  ASSERT_GT(ok, 0);
  const auto sums = Summarize(records, o.samplers);
  EXPECT_EQ(sums.front().spot_checks, ok);
  EXPECT_EQ(sums.front().spot_check_ipopt_failures, 0);
  EXPECT_LE(sums.front().spot_max_rel_diff, 1e-8);
  const nlohmann::json j = ToJson(sums.front());
  ASSERT_TRUE(j.contains("ground_truth_spot_checks")) << j.dump();
  EXPECT_EQ(j["ground_truth_spot_checks"]["checked"].get<int>(), ok);
  std::string csv = SamplesCsvHeader();
  for (const auto& r : records) csv += SamplesCsvRow(r);
  const auto parsed = ParseSamplesCsv(csv);
  ASSERT_EQ(parsed.size(), records.size());
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(parsed[i].spot_checked, records[i].spot_checked) << i;
    if (records[i].spot_checked) {
      EXPECT_EQ(parsed[i].spot_rel_diff, records[i].spot_rel_diff);
    }
  }
  // Fraction 0: no state checked, no block.
  o.lyapunov.ground_truth_spot_check_fraction = 0.0;
  o.samples_per_sampler = 2;
  const auto none = RunSweep(sc, c, o);
  for (const auto& r : none) EXPECT_FALSE(r.spot_checked);
  EXPECT_FALSE(ToJson(Summarize(none, o.samplers).front()).contains("ground_truth_spot_checks"));
}

// Ipopt runs one solve at a time (solvers::IpoptSolver); the sweep's records must still not
// depend on the thread count, and failures are counted by reason.
TEST(GroundTruthCostToGo, SweepIsDeterministicAcrossThreadsAndCountsFailures) {
  const scenarios::Scenario sc = Paper("paper-sim");
  const lyapunov::DesignConstants c = QuickConstants(sc);
  SweepOptions o;
  o.samples_per_sampler = 4;
  o.lyapunov.cost_to_go = lyapunov::CostToGo::kGroundTruth;
  o.lyapunov.horizon_steps = 10;
  o.threads = 1;
  const auto a = RunSweep(sc, c, o);
  o.threads = 2;
  const auto b = RunSweep(sc, c, o);
  ASSERT_EQ(a.size(), 8u);
  ASSERT_EQ(b.size(), 8u);
  int failed = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].ok, b[i].ok);
    EXPECT_EQ(a[i].failure, b[i].failure);
    if (a[i].ok) {
      EXPECT_EQ(a[i].dL, b[i].dL) << i;
      EXPECT_EQ(a[i].dL_cost, b[i].dL_cost) << i;
    } else {
      ++failed;
      EXPECT_NE(a[i].failure, EvalFailure::kNone);
    }
  }
  const auto sums = Summarize(a, o.samplers);
  EXPECT_EQ(sums.front().failed_evaluations, failed);
  std::int64_t by_reason = 0;
  for (auto n : sums.front().failures) by_reason += n;
  EXPECT_EQ(by_reason, failed);
  // The failure column round-trips through samples.csv.
  std::string csv = SamplesCsvHeader();
  for (const auto& r : a) csv += SamplesCsvRow(r);
  const auto parsed = ParseSamplesCsv(csv);
  ASSERT_EQ(parsed.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(parsed[i].failure, a[i].failure);
}

// Along a run, ΔL_c is evaluated at every stride-th step only, and those steps agree with the
// evaluator's ground truth computed directly at the run's states.
TEST(GroundTruthCostToGo, TrajectoryCheckEvaluatesEveryStrideThStep) {
  const scenarios::Scenario sc = Paper("paper-sim");
  const lyapunov::DesignConstants c = QuickConstants(sc);
  TrajectoryCheckOptions o;
  o.duration_s = 0.1;  // 50 steps
  o.lyapunov.cost_to_go = lyapunov::CostToGo::kGroundTruth;
  o.lyapunov.horizon_steps = 10;
  o.ground_truth_stride = 20;
  const TrajectoryCheckSummary s = RunTrajectoryCheck(sc, c, o);
  ASSERT_EQ(s.steps, 50);
  EXPECT_EQ(s.failed_steps, 0);
  EXPECT_EQ(s.evaluated_steps, 3);  // k = 0, 20, 40
  EXPECT_EQ(s.ground_truth_stride, 20);
  for (int k = 0; k < s.steps; ++k) EXPECT_EQ(std::isnan(s.rows[k].dL), k % 20 != 0) << k;
  // Step 0 independently: the run's first step is the scenario's controller from q0 on the
  // reference itself.
  auto ctl = controller::MakeController(sc, "ac");
  controller::StepOutput o0, o1;
  const auto ref = controller::MakeTrajectory(sc.reference);
  const double T = sc.common.sample_time_s;
  ASSERT_EQ(ctl->Step(0, sc.q0, ref->Position(0), ref->Position(T), &o0),
            controller::StepStatus::kOk);
  const Vector6d q1 = sc.q0 + T * o0.u;
  ASSERT_EQ(ctl->Step(1, q1, ref->Position(T), ref->Position(2 * T), &o1),
            controller::StepStatus::kOk);
  GroundTruthCostToGo gt(sc, 10, 1e-10);
  GroundTruthCostToGo::Result g;
  ASSERT_TRUE(gt.Compute(sc.q0, ref->Position(0), 0.0, q1, o0.u, &g)) << ToString(g.failure);
  const double dL = (o1.e - o0.e).dot(o1.e + o0.e) +
                    0.5 * c.xi * (o1.e_c - o0.e_c).dot(o1.e_c + o0.e_c) +
                    2.0 * c.gamma * (g.J_k1 - g.J_k);
  EXPECT_NEAR(s.rows[0].dL, dL, 1e-12 * std::max(1.0, std::abs(dL)));
  o.ground_truth_stride = 0;
  EXPECT_THROW(RunTrajectoryCheck(sc, c, o), std::invalid_argument);
}

}  // namespace
}  // namespace lyapac::verify
