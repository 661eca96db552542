// The actuator model (ur/actuator.h): each effect against its closed form or a fine numerical
// integration, the presets, quantisation, determinism.
#include "ur/actuator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace lyapac::ur {
namespace {

Vector6d Speeds() { return (Vector6d() << 0.3, -0.2, 0.1, 0.05, -0.4, 0.25).finished(); }

TEST(Actuator, ExactMovesByTheCommandTimesThePeriod) {
  const Vector6d q0 = Vector6d::Constant(0.1);
  ActuatorSim sim(ActuatorPreset("exact"), 0.002, q0, 1);
  const Vector6d q1 = sim.Step(Speeds());
  EXPECT_EQ(q1, q0 + 0.002 * Speeds());
  EXPECT_EQ(sim.actual_speed(), Speeds());
}

// From rest to u at a: the ramp lasts τ = max|u|/a ≤ T and the joints move by ½uτ + u(T − τ).
TEST(Actuator, SpeedjRampMatchesItsClosedForm) {
  ActuatorModel m = ActuatorPreset("exact");
  m.accel_rad_s2 = 400.0;
  ActuatorSim sim(m, 0.002, Vector6d::Zero(), 1);
  const double tau = 0.4 / 400.0;
  const Vector6d expected = 0.5 * Speeds() * tau + Speeds() * (0.002 - tau);
  EXPECT_LT((sim.Step(Speeds()) - expected).cwiseAbs().maxCoeff(), 1e-18);
  // A ramp longer than the period stops part-way and goes on in the next period, all joints at
  // the same fraction of their change.
  m.accel_rad_s2 = 40.0;
  ActuatorSim slow(m, 0.002, Vector6d::Zero(), 1);
  slow.Step(Speeds());
  const Vector6d c = slow.target_speed();
  EXPECT_LT((c - Speeds() * (40.0 * 0.002 / 0.4)).norm(), 1e-15) << c.transpose();
}

// Ramp and tracking together against an Euler integration with 2·10⁵ sub-steps.
TEST(Actuator, RampAndTrackingMatchAFineIntegration) {
  ActuatorModel m = ActuatorPreset("exact");
  m.accel_rad_s2 = 60.0;
  m.time_constant_s = 0.004;
  const double T = 0.002;
  ActuatorSim sim(m, T, Vector6d::Zero(), 1);
  Vector6d c = Vector6d::Zero(), v = Vector6d::Zero(), q = Vector6d::Zero();
  const int n = 200000;
  const double h = T / n;
  for (int k = 0; k < 3; ++k) {
    const Vector6d u = (k + 1) * Speeds();
    const double lead = (u - c).cwiseAbs().maxCoeff();
    const Vector6d slope = (u - c) * (60.0 / lead);
    for (int i = 0; i < n; ++i) {
      Vector6d c_next = c + slope * h;
      if (((u - c_next).array() * (u - c).array() <= 0.0).any()) c_next = u;  // ramp done
      const Vector6d c_mid = 0.5 * (c + c_next);
      const Vector6d v_next = v + h * (c_mid - v) / 0.004;
      q += 0.5 * h * (v + v_next);
      v = v_next;
      c = c_next;
    }
    const Vector6d q_sim = sim.Step(u);
    EXPECT_LT((q_sim - q).cwiseAbs().maxCoeff(), 1e-9) << k;
    EXPECT_LT((sim.actual_speed() - v).cwiseAbs().maxCoeff(), 1e-6) << k;
  }
}

TEST(Actuator, LatencyDelaysTheCommandByItsPeriods) {
  ActuatorModel m = ActuatorPreset("exact");
  m.latency_periods = 2;
  ActuatorSim sim(m, 0.01, Vector6d::Zero(), 1);
  EXPECT_EQ(sim.Step(Speeds()), Vector6d::Zero());
  EXPECT_EQ(sim.Step(2.0 * Speeds()), Vector6d::Zero());
  EXPECT_EQ(sim.Step(Vector6d::Zero()), 0.01 * Speeds());
  EXPECT_EQ(sim.Step(Vector6d::Zero()), 0.01 * Speeds() + 0.02 * Speeds());
}

TEST(Actuator, ScalingNoiseAndJitterStayWithinTheirBoundsAndRepeatForASeed) {
  ActuatorModel m = ActuatorPreset("exact");
  m.speed_scaling = 0.5;
  m.noise_rad = 1e-5;
  m.jitter_fraction = 0.1;
  ActuatorSim a(m, 0.002, Vector6d::Zero(), 7), b(m, 0.002, Vector6d::Zero(), 7);
  Vector6d prev = Vector6d::Zero();
  for (int k = 0; k < 200; ++k) {
    const Vector6d q = a.Step(Speeds());
    EXPECT_EQ(q, b.Step(Speeds()));
    const double h = a.last_period_s();
    EXPECT_GE(h, 0.0018);
    EXPECT_LE(h, 0.0022);
    EXPECT_LE(((q - prev) - 0.5 * h * Speeds()).cwiseAbs().maxCoeff(), 1e-5 * (1 + 1e-12));
    prev = q;
  }
}

TEST(Actuator, QuantizeRoundsToTheGridWithinTheLimit) {
  EXPECT_DOUBLE_EQ(QuantizeSpeed(0.0000124, 1e-6, 1.0), 1.2e-5);
  EXPECT_DOUBLE_EQ(QuantizeSpeed(-0.0000126, 1e-6, 1.0), -1.3e-5);
  EXPECT_EQ(QuantizeSpeed(0.3, 0.0, 1.0), 0.3);
  // 2.0943951 rounds up to 2.094396 > the limit: moved toward zero, to 2.094395.
  const double limit = 2.0943951023931953;
  EXPECT_LE(std::abs(QuantizeSpeed(limit, 1e-6, limit)), limit);
  EXPECT_NEAR(QuantizeSpeed(limit, 1e-6, limit), 2.094395, 1e-12);
  EXPECT_NEAR(QuantizeSpeed(-limit, 1e-6, limit), -2.094395, 1e-12);
}

TEST(Actuator, PresetsAreNamedAndBadModelsRefused) {
  ASSERT_EQ(ActuatorPresetNames().size(), 4u);
  for (const std::string_view n : ActuatorPresetNames()) {
    std::string why;
    EXPECT_TRUE(ActuatorPreset(n).IsValid(&why)) << n << ": " << why;
    EXPECT_EQ(ActuatorPreset(n).name, n);
  }
  EXPECT_EQ(ActuatorPreset("ideal").command_quantum_rad_s, 1e-6);
  EXPECT_EQ(ActuatorPreset("ur-e-series").latency_periods, 1);
  try {
    ActuatorPreset("ur5");
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "plant.actuator: expected 'exact', 'ideal', 'ur-cb3' or 'ur-e-series', got 'ur5'");
  }
  ActuatorModel m;
  m.speed_scaling = 0.0;
  std::string why;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("plant.actuator.speed_scaling"), std::string::npos) << why;
  EXPECT_THROW(ActuatorSim(m, 0.002, Vector6d::Zero(), 1), std::invalid_argument);
}

}  // namespace
}  // namespace lyapac::ur
