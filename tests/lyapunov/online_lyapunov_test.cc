// The online evaluator of ΔL_c (eq. 16, eq. 17, eq. 18), bound (eq. 21) and the UUB test
// (eq. 22) of lyapunov/online_lyapunov against the verification layer's exact evaluation: two
// code paths, one fed by a closed-loop stream of StepOutputs, the other re-running the controller
// from each state.
#include "lyapunov/online_lyapunov.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "controller/actor_critic.h"
#include "controller/registry.h"
#include "scenarios/scenario.h"
#include "ur/kinematics.h"
#include "verify/constants.h"
#include "verify/lyapunov.h"

namespace lyapac::verify {
namespace {

scenarios::Scenario Paper(const std::string& name, const std::vector<std::string>& ov = {}) {
  return scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/" + name + ".yaml",
                                 ov);
}

lyapunov::DesignConstants QuickConstants(const scenarios::Scenario& s) {
  ConstantsOptions o;
  o.jacobian_samples = 500;
  o.refine_starts = 2;
  o.fit_duration_s = 1.0;
  return ComputeDesignConstants(s, o);
}

// |a − b| relative to max(|a|, |b|); 0 when both are 0.
double RelDiff(double a, double b) {
  const double s = std::max(std::abs(a), std::abs(b));
  return s == 0.0 ? 0.0 : std::abs(a - b) / s;
}

// |a − b| relative to `scale`, the size of the terms whose difference a and b are.
double RelTo(double a, double b, double scale) { return a == b ? 0.0 : std::abs(a - b) / scale; }

struct Worst {
  // (A) the run's stream: ΔL_c and (eq. 21) relative to max(1, |L_c(k)| + |L_c(k+1)| + |(eq. 21)|).
  double dL = 0.0, bound = 0.0;
  double dL_self = 0.0;  // ΔL_c of (A) relative to itself: reported, ill-posed where ΔL_c ≈ 0
  // (B) Evaluate's own inputs: every field relative to itself.
  double replica = 0.0;
  int dL_step = -1, bound_step = -1;
  int compared = 0, flag_mismatches = 0, replica_flag_mismatches = 0;
  int not_decreasing_outside = 0, violated = 0;
};

// Closed loop of the scenario's AC on the model plant q(k+1) = q(k) + T u(k) (eq. 1). At each
// step the state (q(k), e(k), t_k, weights before the step) goes to LyapunovEvaluator, and
//  (A) the run's stream of StepOutputs goes to one OnlineLyapunov: its difference for k,
//      completed at k+1, must equal Evaluate's at state k. Evaluate rebuilds x_d(k) = f(q) + e
//      and x_d(k+1) from the curve at t_k + T, so its inputs differ from the run's by an ulp
//      (f(q) + (x_d − f(q)) ≠ x_d, k T + T ≠ (k + 1) T); where the error circles at constant
//      norm, ‖e(k+1)‖² − ‖e(k)‖² cancels to 1e-6 of its terms, so that ulp is 1e-10 of ΔL_c,
//      and J⁺ near a singularity amplifies it in u_d and ‖u_e‖. Hence (A) compares relative to
//      max(1, |L_c(k)| + |L_c(k+1)| + |(eq. 21)|), the scale at which Evaluate compares ΔL_c with
//      (eq. 21) (ComparisonTolerance; its noise threshold there is 1e3 eps, 2.2e-13).
//  (B) a second OnlineLyapunov is fed two controller steps from the same state with Evaluate's
//      construction of x_d: the same inputs, so every field must agree relative to itself.
Worst CompareAlongTheRun(const scenarios::Scenario& sc, lyapunov::CostToGo ctg, int steps) {
  const lyapunov::DesignConstants c = QuickConstants(sc);
  LyapunovOptions lo;
  lo.cost_to_go = ctg;
  LyapunovEvaluator ev(sc, c, lo);
  lyapunov::OnlineLyapunovOptions oo;
  oo.cost_to_go = ctg;
  lyapunov::OnlineLyapunov online(c, sc.common.Q, sc.common.R, oo);
  lyapunov::OnlineLyapunov replica(c, sc.common.Q, sc.common.R, oo);

  auto ctl = controller::MakeController(sc, "ac");
  controller::KinematicController* ac = ctl.get();
  auto replica_ctl = controller::MakeController(sc, "ac");
  controller::KinematicController* rac = replica_ctl.get();
  EXPECT_TRUE(ac->learns() && rac->learns());
  const auto ref = controller::MakeTrajectory(sc.reference);
  const double T = sc.common.sample_time_s;
  ur::Ur10Data data(sc.model);
  Vector6d q = sc.q0;
  controller::StepOutput out, prev_out, r0, r1;
  VerifyState prev;
  Worst w;
  for (int k = 0; k < steps; ++k) {
    VerifyState st;
    st.q = q;
    st.t_ref_s = k * T;
    st.actor = *ac->actor_network();
    st.critic = *ac->critic_network();
    EXPECT_EQ(ac->Step(k, q, ref->Position(k * T), ref->Position((k + 1) * T), &out),
              controller::StepStatus::kOk);
    st.e = out.e;
    const lyapunov::OnlineLyapunovSample& s = online.Update(k, q, out);
    if (k == 0) {
      EXPECT_EQ(s.flags, 0u);
    } else {
      EXPECT_TRUE(s.flags & lyapunov::kLcEvaluated) << k;
      EXPECT_EQ(s.step, k - 1);
      LyapunovResult r;
      ev.Evaluate(prev, &r);
      EXPECT_TRUE(r.ok) << k;
      // (A)
      // ΔL_c and (eq. 21) relative to the scale at which Evaluate compares them
      // (ComparisonTolerance).
      const double S = std::max(1.0, std::abs(r.L_k) + std::abs(r.L_k1) + std::abs(r.bound21));
      const double d_dL = RelTo(s.dL, r.dL, S);
      const double d_b = RelTo(s.bound21, r.bound21, S);
      if (d_dL > w.dL) w.dL = d_dL, w.dL_step = k - 1;
      if (d_b > w.bound) w.bound = d_b, w.bound_step = k - 1;
      w.dL_self = std::max(w.dL_self, RelDiff(s.dL, r.dL));
      auto flags_agree = [&r](const lyapunov::OnlineLyapunovSample& x) {
        return ((x.flags & lyapunov::kLcNotDecreasing) != 0) == !r.decreasing &&
               ((x.flags & lyapunov::kLcBound21Violated) != 0) == !r.bound_holds &&
               ((x.flags & lyapunov::kLcOutsideUub) != 0) == r.outside_uub;
      };
      w.flag_mismatches += !flags_agree(s);
      w.not_decreasing_outside += !r.decreasing && r.outside_uub;
      w.violated += !r.bound_holds;
      ++w.compared;

      // (B) Evaluate's inputs: x_d(i) = f(q) + e + (x_ref(t + iT) − x_ref(t)), q(1) = q + T u.
      ur::ComputeForwardKinematics(sc.model, prev.q, &data);
      const Vector3d xd0 = data.p_BE + prev.e;
      const Vector3d ref0 = ref->Position(prev.t_ref_s);
      auto xd = [&](int i) -> Vector3d {
        return xd0 + (ref->Position(prev.t_ref_s + i * T) - ref0);
      };
      rac->Reset();
      rac->SetWeights(prev.actor, prev.critic);
      EXPECT_EQ(rac->Step(0, prev.q, xd(0), xd(1), &r0), controller::StepStatus::kOk);
      const Vector6d q1 = prev.q + T * r0.u;
      EXPECT_EQ(rac->Step(1, q1, xd(1), xd(2), &r1), controller::StepStatus::kOk);
      // Only q(k+1) − q(k) enters ΔL_c: feeding q − q(k) makes it T u(k) bit for bit, as
      // Evaluate forms it (the stream of (A) feeds the measured q).
      replica.Reset();
      replica.Update(0, Vector6d::Zero(), r0);
      const lyapunov::OnlineLyapunovSample& b = replica.Update(1, T * r0.u, r1);
      EXPECT_TRUE(b.flags & lyapunov::kLcEvaluated);
      for (auto [x, y] :
           {std::pair{b.dL, r.dL}, std::pair{b.dL_error, r.dL_error},
            std::pair{b.dL_critic, r.dL_critic}, std::pair{b.dL_cost, r.dL_cost},
            std::pair{b.bound21, r.bound21}, std::pair{b.e_norm, r.e_norm},
            std::pair{b.ue_norm, r.ue_norm}, std::pair{b.J_norm, r.J_norm},
            std::pair{b.D_norm, r.D_norm}, std::pair{b.L_k, r.L_k}, std::pair{b.L_k1, r.L_k1},
            std::pair{b.margin, r.margin}, std::pair{b.tolerance, r.tolerance}}) {
        w.replica = std::max(w.replica, RelDiff(x, y));
      }
      w.replica_flag_mismatches += !flags_agree(b);
    }
    prev = st;
    prev_out = out;
    q += T * out.u;
  }
  std::printf(
      "[online vs Evaluate %s %s] %d states: (A) run's stream: worst rel diff dL %.3g of the "
      "scale (k=%d; %.3g of itself), bound21 %.3g (k=%d); (B) Evaluate's inputs: "
      "worst rel diff %.3g; dL>=0 outside UUB %d, (21) violated %d\n",
      sc.name.c_str(), std::string(ToString(ctg)).c_str(), w.compared, w.dL, w.dL_step, w.dL_self,
      w.bound, w.bound_step, w.replica, w.not_decreasing_outside, w.violated);
  EXPECT_EQ(online.counts().evaluated, w.compared);
  EXPECT_EQ(online.counts().not_decreasing_outside_uub, w.not_decreasing_outside);
  EXPECT_EQ(online.counts().bound21_violated, w.violated);
  return w;
}

// The online and exact evaluations agree to rounding, 1e-12 (see CompareAlongTheRun for what it
// is relative to), on the run's stream and on Evaluate's replica of it.
void ExpectAgreement(const Worst& w) {
  EXPECT_LE(w.dL, 1e-12) << "at k = " << w.dL_step;
  EXPECT_LE(w.bound, 1e-12) << "at k = " << w.bound_step;
  EXPECT_EQ(w.flag_mismatches, 0);
  EXPECT_LE(w.replica, 1e-12);
  EXPECT_EQ(w.replica_flag_mismatches, 0);
}

// The whole of paper-sim (10000 steps of 2 ms): the transient from ‖e(0)‖ ≈ 1.2 m and tracking.
// 1e-12 is rounding (see CompareAlongTheRun for what it is relative to).
TEST(OnlineLyapunov, MatchesTheExactEvaluationAlongPaperSimBellman) {
  const Worst w = CompareAlongTheRun(Paper("paper-sim"), lyapunov::CostToGo::kBellman, 10000);
  EXPECT_EQ(w.compared, 9999);
  ExpectAgreement(w);
}

TEST(OnlineLyapunov, MatchesTheExactEvaluationAlongPaperSimCritic) {
  const Worst w = CompareAlongTheRun(Paper("paper-sim"), lyapunov::CostToGo::kCritic, 10000);
  EXPECT_EQ(w.compared, 9999);
  ExpectAgreement(w);
}

// The robot's case: paper-experiment at the CB3 period, where (eq. 22)'s set is tiny and the AC
// does not reduce the error: with the critic's ΔJ the difference is ≥ 0 outside the set.
TEST(OnlineLyapunov, MatchesTheExactEvaluationAlongPaperExperimentAt125Hz) {
  const Worst w = CompareAlongTheRun(Paper("paper-experiment", {"sample_time_s=0.008"}),
                                     lyapunov::CostToGo::kCritic, 400);
  ExpectAgreement(w);
  EXPECT_GT(w.not_decreasing_outside, 300);
}

controller::StepOutput Output(double e0, double ec0) {
  controller::StepOutput o;
  o.e = Vector3d(e0, 0, 0);
  o.e_c = Vector6d::Constant(ec0);
  o.J.setZero();
  o.J(0, 0) = 1.0;
  return o;
}

TEST(OnlineLyapunov, ANonConsecutiveCycleIsAGapNotADifference) {
  const scenarios::Scenario sc = Paper("paper-experiment", {"sample_time_s=0.008"});
  lyapunov::DesignConstants c = QuickConstants(sc);
  lyapunov::OnlineLyapunov online(c, sc.common.Q, sc.common.R, lyapunov::OnlineLyapunovOptions());
  const Vector6d q = Vector6d::Zero();
  EXPECT_EQ(online.Update(0, q, Output(0.1, 0.0)).flags, 0u);
  EXPECT_EQ(online.Update(2, q, Output(0.2, 0.0)).flags, lyapunov::kLcGap);  // a coalesced package
  const lyapunov::OnlineLyapunovSample& s = online.Update(3, q, Output(0.3, 0.0));
  ASSERT_TRUE(s.flags & lyapunov::kLcEvaluated);
  EXPECT_EQ(s.step, 2);
  EXPECT_DOUBLE_EQ(s.dL, 0.3 * 0.3 - 0.2 * 0.2);  // e_c = 0, λ̂ = 0, q constant: ΔJ = 0
  controller::StepOutput bad = Output(0.4, 0.0);
  bad.status = controller::StepStatus::kNonFiniteOutput;
  EXPECT_EQ(online.Update(4, q, bad).flags, 0u);  // forgets the history
  EXPECT_EQ(online.Update(5, q, Output(0.5, 0.0)).flags, 0u);
  online.Reset();
  EXPECT_EQ(online.Update(6, q, Output(0.5, 0.0)).flags, 0u);
  EXPECT_EQ(online.counts().evaluated, 1);
  EXPECT_EQ(online.counts().gaps, 1);
  EXPECT_EQ(online.counts().cycles, 6);
}

TEST(OnlineLyapunov, RejectsConstantsOfAnotherControllerNamingTheField) {
  const scenarios::Scenario sc = Paper("paper-experiment", {"sample_time_s=0.008"});
  const lyapunov::DesignConstants c = QuickConstants(sc);
  auto ctl = controller::MakeController(sc, "ac");
  const controller::KinematicController& ac = *ctl;
  std::string why;
  EXPECT_TRUE(lyapunov::ConstantsMatchController(c, ac, &why)) << why;
  auto expect_field = [&](const lyapunov::DesignConstants& bad, const std::string& field) {
    std::string w;
    EXPECT_FALSE(lyapunov::ConstantsMatchController(bad, ac, &w)) << field;
    EXPECT_NE(w.find(field), std::string::npos) << w;
  };
  lyapunov::DesignConstants bad = c;
  bad.sample_time_s = 0.002;
  expect_field(bad, "constants.sample_time_s");
  bad = c;
  bad.xi = 5;
  expect_field(bad, "constants.xi");
  bad = c;
  bad.hidden_units = 6;
  expect_field(bad, "constants.hidden_units");
  bad = c;
  bad.norm_R = 0.1;  // the constants of paper-sim's R = 0.1 I
  expect_field(bad, "constants.norm_R");
  bad = c;
  bad.gamma = std::nan("");
  expect_field(bad, "constants.gamma");
  // A controller without a critic has no constants of its own.
  const auto clik = controller::MakeController(sc, "clik");
  EXPECT_FALSE(lyapunov::ConstantsMatchController(c, *clik, &why));
  EXPECT_NE(why.find("'clik'"), std::string::npos) << why;
  lyapunov::OnlineLyapunovOptions rollout;
  rollout.cost_to_go = lyapunov::CostToGo::kRollout;
  EXPECT_FALSE(rollout.IsValid(&why));
  EXPECT_NE(why.find("cost_to_go"), std::string::npos);
  EXPECT_THROW(lyapunov::OnlineLyapunov(c, sc.common.Q, sc.common.R, rollout),
               std::invalid_argument);
  EXPECT_THROW(lyapunov::OnlineLyapunov(c, sc.common.Q, 2.0 * sc.common.R,
                                        lyapunov::OnlineLyapunovOptions()),
               std::invalid_argument);
}

}  // namespace
}  // namespace lyapac::verify
