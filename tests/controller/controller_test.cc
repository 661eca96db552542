// Control step contract, feed-forward rules, baselines in closed loop, speed limiting.
#include "controller/controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "controller/actor_critic.h"
#include "controller/baselines.h"
#include "controller/certified.h"
#include "controller/linalg.h"
#include "controller/simulation.h"
#include "tests/util/eigen_compare.h"
#include "ur/actuator.h"
#include "ur/fk_hessian.h"

namespace lyapac::controller {
namespace {

constexpr double kPi = std::numbers::pi;

TrajectoryOptions PaperEllipse() { return TrajectoryOptions{}; }

FeedForward MakeFf(FeedForwardRule rule, const ur::UrModel& m, const Trajectory& ref,
                   int steps = 10, const Vector6d& q0 = Vector6d::Zero()) {
  return FeedForward(rule, m, ref, 0.002, steps, q0, 1e-12);
}

TEST(Trajectory, PaperEllipseStartsAtThePrintedPoint) {
  const auto ref = MakeTrajectory(PaperEllipse());
  EXPECT_TRUE(lyapac::testing::MatricesNear(ref->Position(0.0), Vector3d(0, -0.3, 0.75), 1e-15));
  // Top view is the 0.3 m circle about the centre.
  for (double t : {1.0, 3.7, 12.0}) {
    const Vector3d p = ref->Position(t);
    EXPECT_NEAR(std::hypot(p.x(), p.y()), 0.3, 1e-12);
  }
  // Period 2π/ω.
  EXPECT_TRUE(lyapac::testing::MatricesNear(ref->Position(2 * kPi / 0.2), ref->Position(0), 1e-12));
}

TEST(Trajectory, CircleLineAndSamples) {
  TrajectoryOptions c;
  c.type = TrajectoryType::kCircle;
  c.center_m = Vector3d(0.5, 0.1, 0.4);
  c.normal = Vector3d(1, 1, 0);
  c.radius_m = 0.2;
  const auto circ = MakeTrajectory(c);
  for (double t : {0.0, 2.0, 5.0}) {
    const Vector3d d = circ->Position(t) - c.center_m;
    EXPECT_NEAR(d.norm(), 0.2, 1e-12);
    EXPECT_NEAR(d.dot(c.normal.normalized()), 0.0, 1e-12);
  }
  TrajectoryOptions l;
  l.type = TrajectoryType::kLine;
  const auto line = MakeTrajectory(l);
  EXPECT_TRUE(
      lyapac::testing::MatricesNear(line->Position(2.5), 0.5 * (l.start_m + l.end_m), 1e-15));
  EXPECT_TRUE(lyapac::testing::MatricesNear(line->Position(99.0), l.end_m, 1e-15));
  const auto s = MakeSampledTrajectory({0.0, 1.0, 3.0},
                                       {Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(1, 2, 0)});
  EXPECT_TRUE(lyapac::testing::MatricesNear(s->Position(2.0), Vector3d(1, 1, 0), 1e-15));
  EXPECT_TRUE(lyapac::testing::MatricesNear(s->Position(-1.0), Vector3d(0, 0, 0), 1e-15));
  EXPECT_THROW(MakeSampledTrajectory({0.0, 0.0}, {Vector3d::Zero(), Vector3d::Zero()}),
               std::invalid_argument);
}

TEST(FeedForward, JacobianPinvMakesGMinusGdVanish) {
  // With u_d = J⁺G/T and J of full row rank, G_d = T J u_d = G: the Lyapunov law's driving
  // term G − G_d is zero (to round-off).
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  const auto ref = MakeTrajectory(PaperEllipse());
  FeedForward ff = MakeFf(FeedForwardRule::kJacobianPinv, m, *ref);
  ur::Ur10Data d(m);
  Vector6d q;
  q << 0.3, -1.0, 1.2, -0.4, 0.9, 0.1;
  ur::ComputeKinematics(m, q, &d);
  const Vector3d G = ref->Position(0.002) - ref->Position(0.0);
  Vector6d u_d;
  ff.Compute(0, d.J_position, G, &u_d);
  EXPECT_LT((G - 0.002 * d.J_position * u_d).norm(), 1e-15);
  EXPECT_GT(G.norm(), 1e-5);
}

TEST(FeedForward, ReferenceJointPathTracksTheReference) {
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  const auto ref = MakeTrajectory(PaperEllipse());
  Vector6d q0;
  q0 << 0.0, -1.2, 1.5, -0.3, 1.57, 0.0;
  FeedForward ff = MakeFf(FeedForwardRule::kReferenceJoint, m, *ref, 100, q0);
  ASSERT_EQ(ff.reference_joint_path().size(), 101u);
  ur::Ur10Data d(m);
  for (int k = 0; k <= 100; k += 25) {
    ur::ComputeForwardKinematics(m, ff.reference_joint_path()[k], &d);
    EXPECT_LT((d.p_BE - ref->Position(k * 0.002)).norm(), 1e-9);
  }
}

TEST(FeedForward, UnreachableReferenceIsRejected) {
  const ur::UrModel m = ur::MakeUr10();
  TrajectoryOptions far;
  far.type = TrajectoryType::kLine;
  far.start_m = Vector3d(3.0, 0, 0);  // 3 m away: beyond the 1.3 m reach
  far.end_m = Vector3d(3.0, 0, 0.1);
  const auto ref = MakeTrajectory(far);
  try {
    MakeFf(FeedForwardRule::kReferenceJoint, m, *ref, 5);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unreachable"), std::string::npos) << e.what();
  }
}

TEST(SpeedLimits, ClampScaleAndNone) {
  Vector6d lim = Vector6d::Constant(1.0);
  Vector6d u;
  u << 2.0, -0.5, 0.1, -3.0, 0.0, 1.0;
  Vector6d c = u;
  EXPECT_EQ(ApplySpeedLimits(SpeedLimitMode::kClamp, lim, &c), 2);
  Vector6d expected;
  expected << 1.0, -0.5, 0.1, -1.0, 0.0, 1.0;
  EXPECT_EQ(c, expected);
  Vector6d s = u;
  EXPECT_EQ(ApplySpeedLimits(SpeedLimitMode::kScale, lim, &s), 2);
  EXPECT_TRUE(lyapac::testing::MatricesNear(s, u / 3.0, 1e-15));
  Vector6d n = u;
  EXPECT_EQ(ApplySpeedLimits(SpeedLimitMode::kNone, lim, &n), 2);
  EXPECT_EQ(n, u);
}

TEST(ControlStep, NonFiniteStateGivesErrorAndZeroCommand) {
  const ur::UrModel m = ur::MakeUr10();
  const auto ref = MakeTrajectory(PaperEllipse());
  CommonOptions common;
  ActorCriticController ac(m, common, MakeFf(FeedForwardRule::kJacobianPinv, m, *ref),
                           ActorCriticOptions{});
  ClikController clik(m, common, MakeFf(FeedForwardRule::kJacobianPinv, m, *ref), ClikOptions{});
  for (KinematicController* c :
       {static_cast<KinematicController*>(&ac), static_cast<KinematicController*>(&clik)}) {
    StepOutput out;
    Vector6d q = Vector6d::Zero();
    q[2] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(c->Step(0, q, ref->Position(0), ref->Position(0.002), &out),
              StepStatus::kNonFiniteInput);
    EXPECT_EQ(out.u, Vector6d::Zero());
    Vector3d xd = ref->Position(0);
    xd[1] = std::numeric_limits<double>::infinity();
    EXPECT_EQ(c->Step(0, Vector6d::Zero(), xd, ref->Position(0.002), &out),
              StepStatus::kNonFiniteInput);
    EXPECT_EQ(out.u, Vector6d::Zero());
  }
  // NaN weights → non-finite output, zero command.
  ac.mutable_actor().W_out(0, 0) = std::numeric_limits<double>::quiet_NaN();
  StepOutput out;
  EXPECT_EQ(ac.Step(0, Vector6d::Zero(), ref->Position(0), ref->Position(0.002), &out),
            StepStatus::kNonFiniteOutput);
  EXPECT_EQ(out.u, Vector6d::Zero());
}

TEST(ControlStep, ActorCriticTargetsFollowTheEquations) {
  // One step checked against (eq. 3), (eq. 12), (eq. 13) and (eq. 15), evaluated independently.
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  const auto ref = MakeTrajectory(PaperEllipse());
  CommonOptions common;
  ActorCriticOptions opt;
  opt.init_weight_min = -1.0;
  opt.init_weight_max = 1.0;
  ActorCriticController ac(m, common, MakeFf(FeedForwardRule::kZero, m, *ref), opt);
  const Network critic0 = ac.critic();
  const Network actor0 = ac.actor();
  Vector6d q;
  q << 0.2, -1.1, 1.4, -0.5, 1.2, 0.3;
  StepOutput out;
  ASSERT_EQ(ac.Step(0, q, ref->Position(0), ref->Position(0.002), &out), StepStatus::kOk);
  ur::Ur10Data d(m);
  ur::ComputeKinematics(m, q, &d);
  const Vector3d e = ref->Position(0) - d.p_BE;
  NetworkEval a, ck, cn;
  Evaluate(actor0, e, &a);
  Vector6d u = a.out;
  ApplySpeedLimits(SpeedLimitMode::kClamp, m.qd_max_rad_s, &u);
  const Vector3d G = ref->Position(0.002) - ref->Position(0);
  const Vector3d e_next = e + G - 0.002 * d.J_position * u;
  Evaluate(critic0, e, &ck);
  Evaluate(critic0, e_next, &cn);
  const Vector6d lambda = -d.J_position.transpose() * common.Q * e + cn.out;
  const Vector6d u_star = -0.002 * common.R.inverse() * cn.out;  // u_d = 0
  EXPECT_LT((out.e_next - e_next).norm(), 1e-14);
  EXPECT_LT((out.e_c - (ck.out - lambda)).norm(), 1e-12);
  EXPECT_LT((out.u_star - u_star).norm(), 1e-12);
  EXPECT_LT((out.u - u).norm(), 1e-14);
  // The actor moved toward u*: ‖û − u*‖ decreased at the same input.
  NetworkEval a1;
  Evaluate(ac.actor(), e, &a1);
  EXPECT_LT((a1.out - u_star).norm(), (a.out - u_star).norm());
}

TEST(KinematicController, LearningHooksExposeTheActorCriticAndNothingOfABaseline) {
  const ur::UrModel m = ur::MakeUr10();
  const auto ref = MakeTrajectory(PaperEllipse());
  CommonOptions common;
  ActorCriticOptions opt;
  opt.critic.xi = 7.0;
  ActorCriticController ac(m, common, MakeFf(FeedForwardRule::kZero, m, *ref), opt);
  ClikController clik(m, common, MakeFf(FeedForwardRule::kZero, m, *ref), ClikOptions{});
  DlsController dls(m, common, MakeFf(FeedForwardRule::kZero, m, *ref), DlsOptions{});
  for (KinematicController* c :
       {static_cast<KinematicController*>(&clik), static_cast<KinematicController*>(&dls)}) {
    EXPECT_FALSE(c->learns()) << c->name();
    EXPECT_EQ(c->actor_network(), nullptr);
    EXPECT_EQ(c->critic_network(), nullptr);
    EXPECT_EQ(c->critic_law(), nullptr);
    EXPECT_THROW(c->SetWeights(ac.actor(), ac.critic()), std::invalid_argument);
  }
  KinematicController& base = ac;
  ASSERT_TRUE(base.learns());
  EXPECT_EQ(base.actor_network(), &ac.actor());
  EXPECT_EQ(base.critic_network(), &ac.critic());
  ASSERT_NE(base.critic_law(), nullptr);
  EXPECT_EQ(base.critic_law()->xi, 7.0);

  // SetWeights replaces both networks; Reset() restores the initial ones.
  const Network actor0 = ac.actor(), critic0 = ac.critic();
  Network actor = actor0, critic = critic0;
  actor.W_out *= 2.0;
  critic.W_in *= 3.0;
  base.SetWeights(actor, critic);
  EXPECT_TRUE(ac.actor().W_out == actor.W_out && ac.actor().W_in == actor.W_in);
  EXPECT_TRUE(ac.critic().W_out == critic.W_out && ac.critic().W_in == critic.W_in);
  base.Reset();
  EXPECT_TRUE(ac.actor().W_out == actor0.W_out && ac.critic().W_in == critic0.W_in);

  // Networks of another hidden size would not fit the step's workspace: rejected, named.
  std::mt19937_64 rng(3);
  Network small;
  small.Initialize(opt.hidden_units - 1, -0.1, 0.1, &rng);
  try {
    base.SetWeights(actor, small);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("weights.critic"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(ac.actor().W_out == actor0.W_out);  // nothing changed
}

SimulationResult RunClik(const Vector6d& q0, double duration_s, FeedForwardRule rule,
                         const TrajectoryOptions& topt, ur::BaseFrame frame) {
  const ur::UrModel m = ur::MakeUr10(frame);
  const auto ref = MakeTrajectory(topt);
  CommonOptions common;
  ClikController clik(m, common,
                      FeedForward(rule, m, *ref, common.sample_time_s,
                                  NumSteps(duration_s, common.sample_time_s), q0, 1e-12),
                      ClikOptions{});
  SimulationOptions so;
  so.duration_s = duration_s;
  so.q0 = q0;
  return Simulate(*ref, &clik, so);
}

TEST(Clik, TracksThePaperEllipseFromAStartOnTheTrajectory) {
  // Start on the reference: solve IK for x_d(0) from a comfortable elbow-up posture.
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  const auto ref = MakeTrajectory(PaperEllipse());
  Vector6d guess, q0;
  guess << 0.0, -1.2, 1.5, -0.3, 1.57, 0.0;
  ASSERT_LT(SolvePositionIk(m, ref->Position(0), guess, 500, &q0), 1e-12);
  const auto r =
      RunClik(q0, 10.0, FeedForwardRule::kJacobianPinv, PaperEllipse(), ur::BaseFrame::kBaseLink);
  // RMS over the whole run, not only the tail.
  EXPECT_LT(r.steps.back().running_rms, 1e-3);
  EXPECT_EQ(r.summary.error_steps, 0);
}

TEST(Clik, ConvergesFromThePaperFarStart) {
  const auto r = RunClik(Vector6d::Zero(), 20.0, FeedForwardRule::kJacobianPinv, PaperEllipse(),
                         ur::BaseFrame::kBaseLink);
  ASSERT_TRUE(r.summary.time_to_1cm_s.has_value());
  EXPECT_LT(*r.summary.time_to_1cm_s, 20.0);
  EXPECT_LT(r.summary.rms_error_m, 1e-3);
  EXPECT_EQ(r.summary.speed_limit_violations, 0);  // clamped, never sent beyond the limits
  RecordProperty("time_to_1cm_s", std::to_string(*r.summary.time_to_1cm_s));
}

// Through an actuator other than exact, the closed loop sends the command on the wire's grid
// and the joints follow ur::ActuatorSim fed with exactly those commands.
TEST(Simulation, AnActuatorGetsTheCommandAsSentAndMovesTheJoints) {
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  const auto ref = MakeTrajectory(PaperEllipse());
  CommonOptions common;
  const int n = NumSteps(1.0, common.sample_time_s);
  ClikController clik(m, common,
                      FeedForward(FeedForwardRule::kJacobianPinv, m, *ref, common.sample_time_s, n,
                                  Vector6d::Zero(), 1e-12),
                      ClikOptions{});
  SimulationOptions so;
  so.duration_s = 1.0;
  so.actuator = ur::ActuatorPreset("ur-e-series");
  so.actuator_seed = 3;
  const SimulationResult r = Simulate(*ref, &clik, so);
  ur::ActuatorSim arm(so.actuator, common.sample_time_s, Vector6d::Zero(), 3);
  for (std::size_t k = 0; k + 1 < r.steps.size(); ++k) {
    const Vector6d& u = r.steps[k].u;
    for (int j = 0; j < kNumJoints; ++j) {
      const double micro = u[j] * 1e6;
      ASSERT_NEAR(micro, std::nearbyint(micro), 1e-6) << k;  // on the 1e-6 rad/s grid
      ASSERT_LE(std::abs(u[j]), m.qd_max_rad_s[j]);
    }
    ASSERT_EQ(arm.Step(u), r.steps[k + 1].q) << k;  // the same arm, the same commands
  }
}

// ac-certified-prior (or `actor`) with its filter made for `filter_actuator`, paper-sim's ellipse
// from q = 0, a_c = 10 rad/s².
CertifiedController LatencyTestController(const ur::UrModel& m, const Trajectory& ref, int n,
                                          const ur::ActuatorModel& filter_actuator,
                                          CertifiedActor actor = CertifiedActor::kPrior) {
  CommonOptions common;
  CertifiedOptions o;
  o.filter.actuator = filter_actuator;
  o.filter.command_accel_rad_s2 = 10.0;
  o.filter.ball_radius_m = 1e-4;
  return CertifiedController(m, common,
                             FeedForward(FeedForwardRule::kJacobianPinv, m, ref,
                                         common.sample_time_s, n, Vector6d::Zero(), 1e-12),
                             ActorCriticOptions{}, o, actor);
}

// Behind a latency of d = 1 (ur-e-series) ac-certified computes its command for the state a
// period ahead (lyapunov_filter.h): q̂ = q + T u_plant(k−1), ê = x_d(k+1) − f(q̂), Ĝ = x_d(k+2) −
// x_d(k+1); the command acting in the period now starting is u_plant(k−1) (zero at k = 0), or
// after a missed period the last command written, held. A caller that passes no reference ahead
// gets kMissingLookahead and a zero command.
TEST(CertifiedController, PredictsTheStateALatencyAhead) {
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  const auto ref = MakeTrajectory(PaperEllipse());
  const double T = 0.002;
  CertifiedController c = LatencyTestController(m, *ref, 200, ur::ActuatorPreset("ur-e-series"));
  ASSERT_EQ(c.lookahead_periods(), 1);
  StepOutput out;
  Vector6d q = Vector6d::Zero();
  EXPECT_EQ(c.Step(0, q, ref->Position(0), ref->Position(T), &out), StepStatus::kMissingLookahead);
  EXPECT_EQ(out.u, Vector6d::Zero());
  c.Reset();
  ur::Ur10Data d(m);
  Vector6d u_plant_prev = Vector6d::Zero();
  for (int k = 0; k < 200; ++k) {
    const ReferenceAhead ahead{ref->Position((k + 1) * T), ref->Position((k + 2) * T)};
    ASSERT_EQ(c.Step(k, q, ref->Position(k * T), ref->Position((k + 1) * T), &out, &ahead),
              StepStatus::kOk);
    const Vector6d q_hat = q + T * u_plant_prev;
    ASSERT_EQ(out.q_pred, q_hat) << k;
    ur::ComputeForwardKinematics(m, q_hat, &d);
    ASSERT_TRUE(lyapac::testing::MatricesNear(out.e_pred, ahead.x_d - d.p_BE, 1e-15)) << k;
    ASSERT_EQ(out.G_pred, ahead.x_d_next - ahead.x_d) << k;
    ASSERT_EQ(out.u_acting, u_plant_prev) << k;
    // The measured error stays the measured one.
    ur::ComputeForwardKinematics(m, q, &d);
    ASSERT_TRUE(lyapac::testing::MatricesNear(out.e, ref->Position(k * T) - d.p_BE, 1e-15)) << k;
    q += T * out.u_acting;  // the latent plant, without noise
    u_plant_prev = out.u_plant;
  }
  EXPECT_GT(u_plant_prev.norm(), 0.1);
  // A missed period (step 200 never comes): in period 201 nothing written at 200 acts, so the
  // arm holds the command written at 199 at its own speed (its ramp has finished), not the
  // ramp's average.
  const Vector6d u_199 = out.u;
  ASSERT_NE(u_199, out.u_plant);
  const int k = 201;
  const ReferenceAhead ahead{ref->Position((k + 1) * T), ref->Position((k + 2) * T)};
  ASSERT_EQ(c.Step(k, q, ref->Position(k * T), ref->Position((k + 1) * T), &out, &ahead),
            StepStatus::kOk);
  EXPECT_EQ(out.q_pred, q + T * u_199);
  EXPECT_EQ(out.u_acting, u_199);
}

// The filter's claim on the measured errors behind a latency of one period and a noise of
// 1e-6 rad per period (ur-e-series, ur::ActuatorSim): wherever the command that acted in period
// k was feasible (its filter call at k − d), y(k+1) = ‖Lᵀe(k+1)‖ ≤ max(√(1 − α) y(k), b_f)
// (tolerance 1e-13, the filter's own margin_abs for the FK's rounding). The filter alone on u_d
// (ac-certified-filter) keeps its constraint active outside the ball, so the claim is tight;
// the same arm behind a filter made for the ideal actuator (no prediction, W = 0) breaks it.
TEST(CertifiedController, TheDecreaseHoldsOnTheMeasuredErrorsBehindALatency) {
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  const auto ref = MakeTrajectory(PaperEllipse());
  const double duration = 6.0;
  const int n = NumSteps(duration, 0.002);
  SimulationOptions so;
  so.duration_s = duration;
  so.actuator = ur::ActuatorPreset("ur-e-series");
  so.actuator_seed = 7;
  auto violations = [&](const ur::ActuatorModel& filter_actuator, long* checked) {
    CertifiedController c =
        LatencyTestController(m, *ref, n, filter_actuator, CertifiedActor::kFeedForward);
    const SimulationResult r = Simulate(*ref, &c, so);
    const auto& k = c.filter().constants();
    const int d = k.latency_periods;
    int bad = 0;
    *checked = 0;
    for (int i = d; i + 1 < static_cast<int>(r.steps.size()); ++i) {
      if (r.steps[i - d].filter_flags & kFilterInfeasible) continue;
      const double y0 = (k.L.transpose() * r.steps[i].e).norm();
      const double y1 = (k.L.transpose() * r.steps[i + 1].e).norm();
      ++*checked;
      if (y1 > std::max(std::sqrt(1.0 - k.alpha) * y0, k.b_floor) + 1e-13) ++bad;
    }
    return bad;
  };
  long checked = 0;
  EXPECT_EQ(violations(ur::ActuatorPreset("ur-e-series"), &checked), 0);
  EXPECT_GT(checked, n - 50);
  long checked_ideal = 0;
  const int ideal = violations(ur::ActuatorPreset("ideal"), &checked_ideal);
  EXPECT_GT(ideal, 0);
  RecordProperty("violations_without_prediction", std::to_string(ideal));
}

// The null-space term of the prior (nullspace_sigma_gain): at one state, û with the term minus û
// without it is u_σ. It leaves the task untouched (J u_σ = 0 up to rounding: ‖J‖‖u_σ‖ ε ≈ 1e-15),
// climbs σ_min (∇σ_min · u_σ > 0), and with gain 0 û is the prior's bit for bit.
TEST(CertifiedController, TheNullspaceTermClimbsSigmaMinAndLeavesTheTaskAlone) {
  const ur::UrModel m = ur::MakeUr10e();
  const auto ref = MakeTrajectory(PaperEllipse());
  CommonOptions common;
  ActorCriticOptions ac;
  auto actor_command = [&](double gain) {
    CertifiedOptions o;
    o.nullspace_sigma_gain = gain;
    CertifiedController c(m, common, MakeFf(FeedForwardRule::kJacobianPinv, m, *ref), ac, o,
                          CertifiedActor::kPrior);
    Vector6d q;
    q << 2.4, -1.9, 0.83, 0.52, -0.36, 0.0;  // σ_min ≈ 0.10 (README's e-Series run at 10.6 s)
    StepOutput out;
    EXPECT_EQ(c.Step(0, q, ref->Position(0), ref->Position(0.002), &out), StepStatus::kOk);
    return c.last_actor_command();
  };
  const Vector6d u0 = actor_command(0.0);
  const Vector6d u1 = actor_command(1.0);
  const Vector6d u_sigma = u1 - u0;
  Vector6d q;
  q << 2.4, -1.9, 0.83, 0.52, -0.36, 0.0;
  ur::Ur10Data d(m);
  ur::ComputeKinematics(m, q, &d);
  Vector6d grad;
  const double sigma = ur::PositionSigmaMinGradient(d, &grad);
  EXPECT_GT(sigma, 0.09);
  EXPECT_LT(sigma, 0.12);
  EXPECT_GT(u_sigma.norm(), 1e-2);  // the term is there, of the order of k_σ ‖∇σ‖
  EXPECT_LT((d.J_position * u_sigma).norm(), 1e-12 * (1.0 + u_sigma.norm()));
  EXPECT_GT(grad.dot(u_sigma), 0.0);
  EXPECT_EQ(actor_command(0.0), u0);  // deterministic, and gain 0 adds nothing
}

TEST(Simulation, SummaryMatchesTheLog) {
  const auto r = RunClik(Vector6d::Zero(), 2.0, FeedForwardRule::kJacobianPinv, PaperEllipse(),
                         ur::BaseFrame::kBaseLink);
  ASSERT_EQ(r.summary.steps, 1000);
  double cost = 0.0, peak0 = 0.0;
  int clamped = 0;
  for (const auto& s : r.steps) {
    cost += s.psi;
    peak0 = std::max(peak0, std::abs(s.u[0]));
    clamped += s.clamped;
  }
  EXPECT_DOUBLE_EQ(r.summary.accumulated_cost, cost);
  EXPECT_DOUBLE_EQ(r.summary.max_abs_joint_speed_rad_s[0], peak0);
  EXPECT_EQ(r.summary.clamped_steps, clamped);
  // q(k+1) = q(k) + T u(k) exactly (eq. 1).
  for (size_t k = 0; k + 1 < r.steps.size(); k += 97) {
    EXPECT_LT((r.steps[k + 1].q - r.steps[k].q - 0.002 * r.steps[k].u).norm(), 1e-15);
  }
}

}  // namespace
}  // namespace lyapac::controller
