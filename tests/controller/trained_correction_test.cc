// The trained correction of ac-certified (controller/trained_correction.h): its features, its
// gate, and what it adds to the actor's command.
#include "controller/trained_correction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "controller/certified.h"
#include "controller/registry.h"
#include "controller/spec.h"
#include "ur/actuator.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace lyapac::controller {
namespace {

TrainedCorrection Correction(double lo, double hi, double scale) {
  TrainedCorrection c;
  c.gate_low_m = lo;
  c.gate_high_m = hi;
  c.phase_rate_rad_s = 0.2;
  c.phase_offset_rad = 0.3;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-scale, scale);
  for (int i = 0; i < c.A.size(); ++i) c.A.data()[i] = U(rng);
  return c;
}

TEST(TrainedCorrection, FeaturesAreTheDocumentedFiftyFive) {
  const TrainedCorrection c = Correction(0.002, 0.01, 1.0);
  const Vector3d e(0.01, -0.02, 0.03);
  Vector6d q;
  q << 0.1, -0.7, 1.2, -0.4, 0.9, 2.5;
  const double t = 1.75;
  CorrectionFeatureVector phi;
  CorrectionFeatures(c, e, q, t, &phi);
  double s[12];
  for (int j = 0; j < 5; ++j) {
    s[j] = std::sin(q[j]);
    s[5 + j] = std::cos(q[j]);
  }
  s[10] = std::sin(0.2 * t + 0.3);
  s[11] = std::cos(0.2 * t + 0.3);
  EXPECT_EQ(phi[0], 1.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(phi[1 + i], e[i]);
    EXPECT_DOUBLE_EQ(phi[4 + i], e.norm() * e[i]);
    for (int j = 0; j < 12; ++j) EXPECT_DOUBLE_EQ(phi[19 + 12 * i + j], e[i] * s[j]);
  }
  for (int j = 0; j < 12; ++j) EXPECT_DOUBLE_EQ(phi[7 + j], s[j]);
  // q6 does not move the tool point and is no input.
  Vector6d q6 = q;
  q6[5] += 1.0;
  CorrectionFeatureVector phi6;
  CorrectionFeatures(c, e, q6, t, &phi6);
  EXPECT_EQ(phi, phi6);
}

TEST(TrainedCorrection, TheGateRampsFromLowToHighAndScalesTheCorrection) {
  const TrainedCorrection c = Correction(0.002, 0.01, 1.0);
  EXPECT_EQ(CorrectionGate(c, 0.0), 0.0);
  EXPECT_EQ(CorrectionGate(c, 0.002), 0.0);
  EXPECT_DOUBLE_EQ(CorrectionGate(c, 0.006), 0.5);
  EXPECT_EQ(CorrectionGate(c, 0.01), 1.0);
  EXPECT_EQ(CorrectionGate(c, 3.0), 1.0);
  Vector6d q = Vector6d::Constant(0.4);
  CorrectionFeatureVector phi;
  const Vector3d e_half(0.006, 0.0, 0.0);
  CorrectionFeatures(c, e_half, q, 2.0, &phi);
  const Vector6d expected = 0.5 * (c.A * phi);
  EXPECT_LT((EvaluateCorrection(c, e_half, q, 2.0) - expected).norm(), 1e-15 * expected.norm());
  // Below the gate nothing is added, whatever A is.
  TrainedCorrection huge = c;
  huge.A.setConstant(1e300);
  EXPECT_EQ(EvaluateCorrection(huge, Vector3d(0.001, 0.0, 0.0), q, 2.0), Vector6d::Zero());
}

TEST(TrainedCorrection, InvalidWeightsAreRefusedNamingTheEntry) {
  TrainedCorrection c = Correction(0.002, 0.01, 1.0);
  std::string why;
  EXPECT_TRUE(c.IsValid(&why)) << why;
  c.A(4, 17) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("weights.A"), std::string::npos) << why;
  EXPECT_NE(why.find("row 4, column 17"), std::string::npos) << why;
  c = Correction(0.01, 0.01, 1.0);
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("weights.gate_m"), std::string::npos) << why;
  // The controller's options refuse a weights path that was not read.
  CertifiedOptions o;
  o.weights = "/nowhere/weights.json";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("ac_certified.weights"), std::string::npos) << why;
}

// A run of ac-certified from the paper's start (paper-sim's plant and reference, short).
RunSpec ShortRun() {
  RunSpec r;
  r.model = ur::MakeModel(ur::ModelType::kUr10);
  r.common.sample_time_s = 0.002;
  r.common.Q = 10.0 * Matrix3d::Identity();
  r.common.R = 0.1 * Matrix6d::Identity();
  r.duration_s = 1.0;
  r.q0 << 0.0, -1.0, 1.2, -0.4, 0.8, 0.0;
  r.options.Mutable<CertifiedOptions>().feedback_gain_1_s = 3.0;
  return r;
}

TEST(TrainedCorrection, TheActorsCommandIsThePriorsPlusTheNetworkPlusTheCorrection) {
  RunSpec r = ShortRun();
  const auto plain = MakeController(r, "ac-certified");
  auto c = std::make_shared<TrainedCorrection>(Correction(0.0, 1e-9, 0.05));
  r.options.Mutable<CertifiedOptions>().correction = c;
  const auto trained = MakeController(r, "ac-certified");
  const auto reference = MakeTrajectory(r.reference);
  const double T = r.common.sample_time_s;
  const Vector3d x0 = reference->Position(0.0), x1 = reference->Position(T);
  StepOutput a, b;
  ASSERT_EQ(plain->Step(0, r.q0, x0, x1, &a), StepStatus::kOk);
  ASSERT_EQ(trained->Step(0, r.q0, x0, x1, &b), StepStatus::kOk);
  // Step 0: no learning yet, so the commands differ by exactly the correction at (e, q, 0).
  const Vector6d diff = b.u_actor - a.u_actor;
  const Vector6d corr = EvaluateCorrection(*c, a.e, r.q0, 0.0);
  ASSERT_GT(corr.norm(), 1e-3);
  EXPECT_LT((diff - corr).norm(), 1e-12 * corr.norm());
  // The ablation never uses it.
  const auto prior_plain = MakeController(ShortRun(), "ac-certified-prior");
  const auto prior_w = MakeController(r, "ac-certified-prior");
  ASSERT_EQ(prior_plain->Step(0, r.q0, x0, x1, &a), StepStatus::kOk);
  ASSERT_EQ(prior_w->Step(0, r.q0, x0, x1, &b), StepStatus::kOk);
  EXPECT_EQ(a.u_actor, b.u_actor);
}

// Behind a latency (ur-e-series, d = 1) the correction is evaluated at the predicted state q̂,
// ê and the time (k + d) T of the period the command acts in.
TEST(TrainedCorrection, BehindALatencyItActsAtThePredictedStateAndTime) {
  RunSpec r = ShortRun();
  r.actuator = ur::ActuatorPreset("ur-e-series");
  // A rate box of 2e-9 rad/s per period keeps both controllers' commands, hence their commands
  // in flight and predictions, equal to 1e-9 rad/s although their actors differ.
  r.options.Mutable<CertifiedOptions>().filter.command_accel_rad_s2 = 1e-6;
  ActorCriticOptions& ac = r.options.Mutable<ActorCriticOptions>();
  ac.actor_learning_rate = 0.0;  // the network stays the same in both controllers
  const auto plain = MakeController(r, "ac-certified");
  auto c = std::make_shared<TrainedCorrection>(Correction(0.0, 1e-9, 0.05));
  r.options.Mutable<CertifiedOptions>().correction = c;
  const auto trained = MakeController(r, "ac-certified");
  ASSERT_EQ(trained->lookahead_periods(), 1);
  const auto reference = MakeTrajectory(r.reference);
  const double T = r.common.sample_time_s;
  // Both driven along the same joint path (the plain controller's commands).
  Vector6d q = r.q0;
  StepOutput a, b;
  for (int k = 0; k < 6; ++k) {
    const Vector3d x0 = reference->Position(k * T), x1 = reference->Position((k + 1) * T);
    const ReferenceAhead ahead = ReferenceAheadOf(*reference, k, 1, T);
    ASSERT_EQ(plain->Step(k, q, x0, x1, &a, &ahead), StepStatus::kOk);
    ASSERT_EQ(trained->Step(k, q, x0, x1, &b, &ahead), StepStatus::kOk);
    if (k >= 2) {
      const Vector6d corr = EvaluateCorrection(*c, a.e_pred, a.q_pred, (k + 1) * T);
      ASSERT_LT((b.q_pred - a.q_pred).norm(), 1e-10) << "step " << k;
      EXPECT_LT((b.u_actor - a.u_actor - corr).norm(), 1e-8) << "step " << k;
      // Not at the time k T (nor at e(k)): that differs by far more.
      EXPECT_GT((corr - EvaluateCorrection(*c, a.e, q, k * T)).norm(), 1e-6) << "step " << k;
    }
    q += T * a.u;
  }
}

TEST(TrainedCorrection, AClosedGateLeavesAcCertifiedBitIdentical) {
  RunSpec r = ShortRun();
  const SimulationResult plain = [&] {
    const auto ctl = MakeController(r, "ac-certified");
    return Simulate(*MakeTrajectory(r.reference), ctl.get(), r.simulation());
  }();
  r.options.Mutable<CertifiedOptions>().correction =
      std::make_shared<TrainedCorrection>(Correction(100.0, 200.0, 1.0));
  const auto ctl = MakeController(r, "ac-certified");
  const SimulationResult closed = Simulate(*MakeTrajectory(r.reference), ctl.get(), r.simulation());
  ASSERT_EQ(plain.steps.size(), closed.steps.size());
  ASSERT_GT(plain.steps.size(), 400u);
  for (size_t k = 0; k < plain.steps.size(); ++k) {
    ASSERT_EQ(plain.steps[k].u, closed.steps[k].u) << "step " << k;
  }
}

}  // namespace
}  // namespace lyapac::controller
