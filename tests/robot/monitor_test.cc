#include "robot/monitor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "controller/lyapunov_filter.h"
#include "lyapunov/online_lyapunov.h"
#include "verify/constants.h"

namespace lyapac::robot {
namespace {

RuntimeMonitor::Options Opts() {
  RuntimeMonitor::Options o;
  o.Q = 5.0 * Matrix3d::Identity();
  o.uub_radius_m = 0.02;
  o.max_increase_steps = 3;
  o.error_growth = 1.25;
  return o;
}

// Opts() for a filtered controller: the ΔV radius r and, with W > 0, the actuator check at
// T = 2 ms.
RuntimeMonitor::Options FilteredOpts(double radius_m, double residual_bound_rad = 0.0) {
  RuntimeMonitor::Options o = Opts();
  o.filter_radius_m = radius_m;
  if (residual_bound_rad > 0.0) {
    o.residual_bound_rad = residual_bound_rad;
    o.sample_time_s = 0.002;
  }
  return o;
}

TEST(RuntimeMonitor, DecreasingErrorNeverTrips) {
  RuntimeMonitor m(Opts());
  Vector3d e(0.5, -0.3, 0.2);
  for (int k = 0; k < 200; ++k) {
    Vector3d next = 0.97 * e;
    std::uint32_t f = m.Update(e, next);
    EXPECT_EQ(f & kMonitorTripMask, 0u) << k;
    if (k > 0) {
      EXPECT_LT(m.last_delta_v(), 0.0);
      EXPECT_NEAR(m.last_residual_m(), 0.0, 1e-15);  // the prediction was exact
    }
    e = next;
  }
}

TEST(RuntimeMonitor, ConsecutiveLyapunovIncreasesOutsideTheBallTrip) {
  RuntimeMonitor m(Opts());
  Vector3d e(0.1, 0, 0);
  std::uint32_t f = m.Update(e, e);
  EXPECT_EQ(f, 0u);
  // Two increases, a decrease (resets), then three increases: the third trips.
  double seq[] = {0.101, 0.102, 0.1, 0.101, 0.102, 0.103};
  std::uint32_t flags[6];
  for (int i = 0; i < 6; ++i) {
    Vector3d ei(seq[i], 0, 0);
    flags[i] = m.Update(ei, ei);
  }
  EXPECT_TRUE(flags[0] & kMonitorLyapunovIncrease);
  EXPECT_FALSE(flags[1] & kMonitorLyapunovTrip);
  EXPECT_FALSE(flags[2] & kMonitorLyapunovIncrease);
  EXPECT_FALSE(flags[4] & kMonitorLyapunovTrip);
  EXPECT_TRUE(flags[5] & kMonitorLyapunovTrip);
  EXPECT_NE(std::string(m.trip_reason()).find("Lyapunov"), std::string::npos);
}

TEST(RuntimeMonitor, IncreasesInsideTheUubBallAreAllowed) {
  RuntimeMonitor m(Opts());
  for (int k = 0; k < 50; ++k) {
    Vector3d e(0.001 * (k % 10), 0, 0);  // grows and shrinks inside r = 2 cm
    EXPECT_EQ(m.Update(e, e) & kMonitorTripMask, 0u);
  }
}

TEST(RuntimeMonitor, ErrorAboveTheGrowthBoundTrips) {
  RuntimeMonitor m(Opts());
  m.Update(Vector3d(0.4, 0, 0), Vector3d(0.4, 0, 0));
  EXPECT_DOUBLE_EQ(m.error_bound_m(), 0.5);
  EXPECT_EQ(m.Update(Vector3d(0.3, 0, 0), Vector3d(0.3, 0, 0)) & kMonitorErrorBoundTrip, 0u);
  EXPECT_TRUE(m.Update(Vector3d(0.51, 0, 0), Vector3d(0, 0, 0)) & kMonitorErrorBoundTrip);
  m.Reset();
  EXPECT_EQ(m.Update(Vector3d(0.51, 0, 0), Vector3d(0.51, 0, 0)) & kMonitorTripMask, 0u);
}

TEST(RuntimeMonitor, NothingTripsDuringTheGraceAfterASwitch) {
  RuntimeMonitor m(Opts());
  m.Update(Vector3d(0.1, 0, 0), Vector3d(0.1, 0, 0));
  m.Reset(10);
  double e = 0.1;
  for (int k = 0; k < 10; ++k) {
    e *= 1.05;  // still growing: the arm is braking the previous motion
    std::uint32_t f = m.Update(Vector3d(e, 0, 0), Vector3d(e, 0, 0));
    EXPECT_EQ(f & kMonitorTripMask, 0u) << k;
  }
  // After the grace the history restarts: the bound is taken from the current error.
  EXPECT_EQ(m.Update(Vector3d(e, 0, 0), Vector3d(e, 0, 0)) & kMonitorTripMask, 0u);
  EXPECT_NEAR(m.error_bound_m(), 1.25 * e, 1e-12);
  for (int k = 0; k < 3; ++k) e *= 1.01, m.Update(Vector3d(e, 0, 0), Vector3d(e, 0, 0));
  EXPECT_TRUE(m.Update(Vector3d(e * 1.01, 0, 0), Vector3d(e, 0, 0)) & kMonitorLyapunovTrip);
}

TEST(RuntimeMonitor, ResidualIsFlaggedAndTripsOnlyWhenEnabled) {
  RuntimeMonitor::Options o = Opts();
  RuntimeMonitor m(o);
  m.Update(Vector3d(0.01, 0, 0), Vector3d(0.0, 0, 0));
  std::uint32_t f = m.Update(Vector3d(0.01, 0, 0), Vector3d(0.0, 0, 0));
  EXPECT_TRUE(f & kMonitorResidual);
  EXPECT_FALSE(f & kMonitorResidualTrip);
  o.max_residual_steps = 2;
  RuntimeMonitor m2(o);
  m2.Update(Vector3d(0.01, 0, 0), Vector3d(0.0, 0, 0));
  m2.Update(Vector3d(0.01, 0, 0), Vector3d(0.0, 0, 0));
  EXPECT_TRUE(m2.Update(Vector3d(0.01, 0, 0), Vector3d(0.0, 0, 0)) & kMonitorResidualTrip);
}

TEST(RuntimeMonitor, ReadsTheUubRadiusFromTheVerificationLayersConstants) {
  // The layout lyapac verify writes (verify/constants.cc ToJson under "constants").
  EXPECT_DOUBLE_EQ(
      lyapunov::UubRadiusFromDesignConstants(
          R"({"constants": {"sample_time_s": 0.008, "r_e_m": 0.0123, "gamma": 3}})", 0.008),
      0.0123);
  EXPECT_DOUBLE_EQ(
      lyapunov::UubRadiusFromDesignConstants(R"({"sample_time_s": 0.002, "r_e_m": 0.5})", 0.002),
      0.5);
  auto why = [](const std::string& text, double T) {
    try {
      lyapunov::UubRadiusFromDesignConstants(text, T);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(why(R"({"constants": {"sample_time_s": 0.002, "r_e_m": 0.1}})", 0.008)
                .find("expected the robot period"),
            std::string::npos);
  EXPECT_NE(
      why(R"({"constants": {"sample_time_s": 0.008, "r_e_m": null}})", 0.008).find("infinite"),
      std::string::npos);
  EXPECT_NE(why(R"({"constants": {"sample_time_s": 0.008}})", 0.008).find("r_e_m"),
            std::string::npos);
  EXPECT_NE(why("not json", 0.008).find("parse error"), std::string::npos);
  EXPECT_NE(why(R"({"constants": {"sample_time_s": 0.008, "r_e_m": -1}})", 0.008).find("finite"),
            std::string::npos);
}

TEST(RuntimeMonitor, OptionsAndNamesAreValidated) {
  RuntimeMonitor::Options o = Opts();
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.max_increase_steps = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("max_increase_steps"), std::string::npos);
  for (MonitorAction a : {MonitorAction::kOff, MonitorAction::kFallback, MonitorAction::kStop}) {
    EXPECT_EQ(MonitorActionFromString(ToString(a)), a);
  }
  EXPECT_THROW(MonitorActionFromString("panic"), std::invalid_argument);
}

// ---- the exact Lyapunov check (eq. 16, eq. 18, eq. 21, eq. 22) ----

// Hand-made design constants (T = 8 ms, Ξ = 10, Γ = 1, Q = 5 I, R = I): the UUB set of (eq. 22)
// is set directly to ‖e‖ ≤ 1 cm and ‖u_e‖ ≤ 0.1 rad/s.
lyapunov::DesignConstants HandConstants() {
  lyapunov::DesignConstants c;
  c.sample_time_s = 0.008;
  c.xi = 10.0;
  c.hidden_units = 15;
  c.norm_Q = 5.0;
  c.norm_R = 1.0;
  c.norm_R_inv = 1.0;
  c.lambda_J = 1.5;
  c.K_J = 0.008 * 0.008 * 1.5;
  c.sigma_M = std::sqrt(15.0);
  c.phi_cM = 0.3;
  c.eps_cM = 6.0;
  c.gamma = 1.0;
  c.r_e = 0.01;
  c.r_ue = 0.1;
  return c;
}

RuntimeMonitor::Options ExactOpts() {
  RuntimeMonitor::Options o = Opts();  // Q = 5 I, r = 2 cm, 3 consecutive cycles
  o.R = Matrix6d::Identity();
  o.constants = HandConstants();
  return o;
}

// A cycle with error e along x, critic error e_c = ec·(1, …, 1), λ̂ = 0 (so ΔJ = 0 with the
// critic's estimate), u = u_d = 0, J = [I₃ 0].
controller::StepOutput Cycle(double e, double ec) {
  controller::StepOutput o;
  o.e = Vector3d(e, 0, 0);
  o.e_next = o.e;
  o.e_c = Vector6d::Constant(ec);
  o.J.setZero();
  o.J.leftCols<3>().setIdentity();
  o.psi = 0.5 * 5.0 * e * e;
  return o;
}

TEST(RuntimeMonitorExactCheck, TripsOnLyapunovIncreasesOutsideTheUubSetThatDeltaVMisses) {
  RuntimeMonitor m(ExactOpts());
  const Vector6d q = Vector6d::Zero();
  // ‖e‖ shrinks (ΔV < 0: the measured check is satisfied) while the critic error grows, so
  // ΔL_c = Δ‖e‖² + Ξ/2 Δ‖e_c‖² > 0, with ‖e‖ = 10 cm outside the 1 cm set.
  std::uint32_t f = m.Update(0, q, Cycle(0.100, 0.50), true);
  EXPECT_EQ(f, 0u);
  EXPECT_EQ(m.last_lyapunov().flags, 0u);  // nothing to difference yet
  double e = 0.100, ec = 0.50;
  std::uint32_t flags[3];
  for (int k = 1; k <= 3; ++k) {
    const double e1 = e - 0.001, ec1 = ec + 0.01;
    flags[k - 1] = m.Update(k, q, Cycle(e1, ec1), true);
    const lyapunov::OnlineLyapunovSample& s = m.last_lyapunov();
    ASSERT_TRUE(s.flags & lyapunov::kLcEvaluated);
    EXPECT_EQ(s.step, k - 1);
    // (eq. 18) by hand: (e1² − e²) + Ξ/2 · 6 (ec1² − ec²); ΔJ = ½(λ̂ + λ̂')ᵀΔq = 0.
    EXPECT_NEAR(s.dL, (e1 * e1 - e * e) + 0.5 * 10.0 * 6.0 * (ec1 * ec1 - ec * ec), 1e-15);
    EXPECT_GT(s.dL, 0.0);
    EXPECT_TRUE(s.flags & lyapunov::kLcOutsideUub);
    EXPECT_LT(m.last_delta_v(), 0.0);
    e = e1, ec = ec1;
  }
  EXPECT_TRUE(flags[0] & kMonitorLcIncreaseOutsideUub);
  EXPECT_FALSE(flags[1] & kMonitorTripMask);
  EXPECT_TRUE(flags[2] & kMonitorLcUubTrip);
  EXPECT_EQ(flags[2] & kMonitorTripMask, kMonitorLcUubTrip);  // ΔV, growth: no trip
  EXPECT_NE(std::string(m.trip_reason()).find("eq. 22"), std::string::npos) << m.trip_reason();
  EXPECT_EQ(m.lyapunov_counts()->not_decreasing_outside_uub, 3);
  EXPECT_EQ(MonitorFlagNames(flags[2] & kMonitorTripMask), "lc_uub_trip");
}

TEST(RuntimeMonitorExactCheck, IncreasesInsideTheUubSetDoNotTrip) {
  RuntimeMonitor m(ExactOpts());
  const Vector6d q = Vector6d::Zero();
  // ‖e‖ ≤ 8 mm < r_e = 1 cm and u_e = 0: inside (eq. 22)'s set ΔL_c may be positive.
  for (int k = 0; k < 40; ++k) {
    const std::uint32_t f = m.Update(k, q, Cycle(0.001 * (k % 9), 0.5 + 0.01 * k), true);
    EXPECT_EQ(f & kMonitorTripMask, 0u) << k;
    EXPECT_FALSE(f & kMonitorLcIncreaseOutsideUub) << k;
    if (k > 0) {
      EXPECT_FALSE(m.last_lyapunov().flags & lyapunov::kLcOutsideUub) << k;
    }
  }
  EXPECT_EQ(m.lyapunov_counts()->evaluated, 39);
  EXPECT_GT(m.lyapunov_counts()->not_decreasing, 30);  // it did increase
  EXPECT_EQ(m.lyapunov_counts()->outside_uub, 0);
  // ‖u_e‖ = 0.2 rad/s > r_ue takes the same errors outside the set: now it trips.
  RuntimeMonitor m2(ExactOpts());
  std::uint32_t last = 0;
  for (int k = 0; k < 5; ++k) {
    controller::StepOutput o = Cycle(0.001 * k, 0.5 + 0.01 * k);
    o.u_d[0] = 0.2;
    last = m2.Update(k, q, o, true);
  }
  EXPECT_TRUE(last & kMonitorLcUubTrip);
}

TEST(RuntimeMonitorExactCheck, OnlyRunsForTheActorCriticAndOnlyTripsWhenEnabled) {
  const Vector6d q = Vector6d::Zero();
  auto run = [&](RuntimeMonitor* m, bool exact) {
    std::uint32_t all = 0;
    for (int k = 0; k < 6; ++k)
      all |= m->Update(k, q, Cycle(0.1 - 0.001 * k, 0.5 + 0.01 * k), exact);
    return all;
  };
  RuntimeMonitor not_ac(ExactOpts());
  EXPECT_EQ(run(&not_ac, false), 0u);  // CLIK after the switch: measured checks only
  EXPECT_EQ(not_ac.lyapunov_counts()->evaluated, 0);
  RuntimeMonitor::Options o = ExactOpts();
  SetMonitorTrips("dv,growth", &o);
  RuntimeMonitor off(o);
  const std::uint32_t f = run(&off, true);
  EXPECT_TRUE(f & kMonitorLcIncreaseOutsideUub);  // computed and flagged ...
  EXPECT_FALSE(f & kMonitorTripMask);             // ... never acted on
  // (b): with a bound (eq. 21) that ΔL_c > 0 exceeds (Γ large makes (eq. 21) very negative).
  o = ExactOpts();
  o.constants->gamma = 100.0;
  SetMonitorTrips("lc-bound21", &o);
  RuntimeMonitor b(o);
  const std::uint32_t fb = run(&b, true);
  EXPECT_TRUE(fb & kMonitorLcBound21Trip);
  EXPECT_FALSE(fb & kMonitorLcUubTrip);
  EXPECT_NE(std::string(b.trip_reason()).find("eq. 21"), std::string::npos) << b.trip_reason();
  RuntimeMonitor none(ExactOpts());
  EXPECT_EQ(none.lyapunov_counts()->evaluated, 0);
  RuntimeMonitor::Options no_constants = Opts();
  EXPECT_EQ(RuntimeMonitor(no_constants).lyapunov_counts(), nullptr);
}

TEST(RuntimeMonitorExactCheck, AGapNeitherCountsNorResetsAndASwitchResets) {
  RuntimeMonitor m(ExactOpts());
  const Vector6d q = Vector6d::Zero();
  m.Update(0, q, Cycle(0.100, 0.50), true);
  m.Update(1, q, Cycle(0.099, 0.51), true);
  m.Update(2, q, Cycle(0.098, 0.52), true);
  EXPECT_TRUE(m.Update(4, q, Cycle(0.097, 0.53), true) == 0u);  // a coalesced package: a gap
  EXPECT_EQ(m.last_lyapunov().flags, lyapunov::kLcGap);
  EXPECT_TRUE(m.Update(5, q, Cycle(0.096, 0.54), true) & kMonitorLcUubTrip);  // 3rd increase
  m.Reset(2);
  EXPECT_EQ(m.Update(6, q, Cycle(0.095, 0.55), true) & kMonitorTripMask, 0u);
  EXPECT_EQ(m.Update(7, q, Cycle(0.094, 0.56), true) & kMonitorTripMask, 0u);  // grace
  EXPECT_EQ(m.Update(8, q, Cycle(0.093, 0.57), true) & kMonitorTripMask, 0u);  // restarted
}

TEST(RuntimeMonitorExactCheck, TripListsAndConstantsAreValidated) {
  RuntimeMonitor::Options o = Opts();
  SetMonitorTrips("lc-bound21,growth", &o);
  EXPECT_FALSE(o.trip_lc_uub);
  EXPECT_TRUE(o.trip_lc_bound21);
  EXPECT_FALSE(o.trip_delta_v);
  EXPECT_TRUE(o.trip_error_growth);
  EXPECT_EQ(MonitorTripsToString(o), "lc-bound21,growth");
  SetMonitorTrips("none", &o);
  EXPECT_EQ(MonitorTripsToString(o), "none");
  // region: only with a region; actuator: only while a filtered controller is active.
  EXPECT_EQ(MonitorTripsToString(RuntimeMonitor::Options()), "lc-uub,dv,growth,region,actuator");
  try {
    SetMonitorTrips("lc-uub,panic", &o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--monitor-trips"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'panic'"), std::string::npos);
  }
  RuntimeMonitor::Options bad = ExactOpts();
  bad.R = 0.1 * Matrix6d::Identity();  // constants are for R = I
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("constants.norm_R"), std::string::npos) << why;
  EXPECT_THROW(RuntimeMonitor m(bad), std::invalid_argument);
  bad = ExactOpts();
  bad.lyapunov.cost_to_go = lyapunov::CostToGo::kRollout;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("cost_to_go"), std::string::npos) << why;
}

TEST(RuntimeMonitorExactCheck, ReadsTheWholeConstantsBlockOfAVerifyRun) {
  nlohmann::json c = lyapunov::ToJson(HandConstants());
  const nlohmann::json j = {{"constants", c}};
  const lyapunov::DesignConstants d = lyapunov::DesignConstantsFromVerifyJson(j.dump(), 0.008);
  EXPECT_EQ(d.gamma, 1.0);
  EXPECT_EQ(d.xi, 10.0);
  c.erase("gamma");
  try {
    lyapunov::DesignConstantsFromVerifyJson(nlohmann::json{{"constants", c}}.dump(), 0.008);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("constants.gamma"), std::string::npos) << e.what();
  }
  EXPECT_THROW(lyapunov::DesignConstantsFromVerifyJson(j.dump(), 0.002), std::invalid_argument);
}

// A controller with a Lyapunov filter is watched on its own claim: ΔV outside the filter's
// radius (here 1 mm, inside the 2 cm UUB radius), with the same consecutive-cycle tolerance.
TEST(RuntimeMonitor, AFilteredControllerIsCheckedOutsideTheFilterRadius) {
  RuntimeMonitor::Options o = FilteredOpts(1e-3);
  controller::StepOutput out;
  const Vector6d q = Vector6d::Zero();
  for (bool filtered : {false, true}) {
    RuntimeMonitor m(o);
    std::uint32_t all = 0;
    for (int k = 0; k < 10; ++k) {
      out.e = Vector3d(5e-3, 0, 0);  // ΔV = 0 between 1 mm and 2 cm
      out.e_next = out.e;
      all |= m.Update(k, q, out, /*exact=*/false, filtered);
    }
    EXPECT_EQ((all & kMonitorLyapunovTrip) != 0, filtered);
    EXPECT_EQ(m.filter_counts().cycles, filtered ? 10 : 0);
    EXPECT_EQ(m.filter_counts().dv_outside_radius, filtered ? 9 : 0);
    EXPECT_EQ(m.filter_counts().dv_nonnegative_outside, filtered ? 9 : 0);
    if (filtered) {
      EXPECT_NE(std::string(m.trip_reason()).find("filter's radius"), std::string::npos);
    }
  }
}

// Five filtered cycles whose error grows (ΔV > 0 on every period, inside the UUB radius 0.02)
// with `mark` setting cycle k's StepOutput flags; the filter's counters after them, and whether
// any cycle tripped.
RuntimeMonitor::FilterCounts GrowingErrorCounts(
    const std::function<void(int, controller::StepOutput*)>& mark, bool* tripped) {
  RuntimeMonitor::Options o = FilteredOpts(1e-3);
  controller::StepOutput out;
  const Vector6d q = Vector6d::Zero();
  RuntimeMonitor m(o);
  *tripped = false;
  for (int k = 0; k < 5; ++k) {
    out.e = Vector3d(5e-3 + 1e-4 * k, 0, 0);
    out.e_next = out.e;
    mark(k, &out);
    *tripped |= (m.Update(k, q, out, /*exact=*/false, /*filtered=*/true) & kMonitorTripMask) != 0;
  }
  return m.filter_counts();
}

// Behind a latency the first d periods run no command of the filter's (StepOutput::
// no_command_acting: the arm at rest while the reference moves on): their ΔV is not counted
// against the filter's claim; from the first period a filtered command acts in, it is.
TEST(RuntimeMonitor, PeriodsWithNoFilteredCommandActingAreNotTheFiltersClaim) {
  bool tripped = false;
  const RuntimeMonitor::FilterCounts n =
      GrowingErrorCounts([](int k, controller::StepOutput* out) { out->no_command_acting = k < 2; },
                         &tripped);  // d = 2
  // Periods 0 and 1 had nothing of the filter's acting; periods 2 and 3 did.
  EXPECT_EQ(n.dv_evaluated, 2);
  EXPECT_EQ(n.dv_nonnegative_outside, 2);
}

// A period whose acting command had no decreasing one (kFilterInfeasible: the first steps from
// rest behind a moving reference, at the start or after a restart) is not the filter's claim
// either: its ΔV is checked against the UUB radius, as a plain controller's.
TEST(RuntimeMonitor, PeriodsWhoseActingCommandWasInfeasibleAreNotTheFiltersClaim) {
  bool tripped = false;
  const RuntimeMonitor::FilterCounts n = GrowingErrorCounts(
      [](int k, controller::StepOutput* out) { out->acting_infeasible = k == 1 || k == 2; },
      &tripped);
  EXPECT_FALSE(tripped);
  // ΔV of periods 0 and 3 is the filter's claim (violated); of 1 and 2 it is not.
  EXPECT_EQ(n.dv_evaluated, 2);
  EXPECT_EQ(n.dv_nonnegative_outside, 2);
}

// Across a gap in the robot's steps (packages coalesced or lost: the last speedj ran for
// several periods) the one-step checks are not evaluated: increases there neither count nor
// reset, and the gap is counted. Steps 0,1,2 increase twice; 2 -> 5 and 5 -> 9 are gaps with
// large increases and residuals; 9 -> 10 is the third consecutive increase and trips.
TEST(RuntimeMonitor, OneStepChecksAreNotEvaluatedAcrossAGapInTheRobotSteps) {
  RuntimeMonitor::Options o = Opts();
  o.max_residual_m = 1e-3;
  o.max_residual_steps = 1;
  RuntimeMonitor m(o);
  controller::StepOutput out;
  const Vector6d q = Vector6d::Zero();
  auto at = [&](int k, double e) {
    out.e = Vector3d(e, 0, 0);
    out.e_next = out.e;
    return m.Update(k, q, out, /*exact=*/false, /*filtered=*/false);
  };
  EXPECT_EQ(at(0, 0.100) & kMonitorTripMask, 0u);
  EXPECT_TRUE(at(1, 0.1005) & kMonitorLyapunovIncrease);
  EXPECT_TRUE(at(2, 0.1010) & kMonitorLyapunovIncrease);
  EXPECT_EQ(at(5, 0.1100), 0u);  // a gap: no ΔV, no residual (0.009 m > its bound) flags
  EXPECT_EQ(at(9, 0.1150), 0u);
  EXPECT_EQ(m.gap_cycles(), 2);
  EXPECT_TRUE(at(10, 0.1151) & kMonitorLyapunovTrip);  // the 3rd consecutive one-step increase
}

TEST(RuntimeMonitor, DefaultTripsFollowTheControllersClaim) {
  RuntimeMonitor::Options o;
  SetMonitorTrips("dv,region,growth", &o);
  EXPECT_TRUE(o.trip_region);
  EXPECT_FALSE(o.trip_lc_uub);
  EXPECT_EQ(MonitorTripsToString(o), "dv,growth,region");
  SetMonitorTrips("none", &o);
  EXPECT_FALSE(o.trip_region);
  EXPECT_THROW(SetMonitorTrips("dv,regio", &o), std::invalid_argument);
  EXPECT_EQ(MonitorFlagNames(kMonitorOutsideRegion | kMonitorRegionTrip),
            "outside_region,region_trip");
}

// The actuator assumption (lyapunov_filter.h "The actuator"): the measured step q(k+1) − q(k)
// is T u_plant(k) + w with |w_j| ≤ W (u_plant: the average speed the controller expects). A
// residual of exactly W passes (the rounding of the difference itself is allowed for, nothing
// more); W + 1e-9 rad trips at once, naming the joint; a gap is not differenced; a controller
// without a filter is not checked.
TEST(RuntimeMonitor, TheActuatorResidualIsCheckedAgainstTheCertificatesBound) {
  RuntimeMonitor::Options o = FilteredOpts(1e-3, 5e-6);
  controller::StepOutput out;
  out.e = Vector3d(5e-4, 0, 0);  // inside the filter radius: no ΔV trip
  out.e_next = out.e;
  out.u = Vector6d::Constant(0.5);
  out.u_plant = out.u;         // the average the controller expects (the ramp's, when it models it)
  out.u_acting = out.u_plant;  // no latency: the command acts in the period after it
  const Vector6d step = 0.002 * out.u_acting;
  RuntimeMonitor m(o);
  Vector6d q = Vector6d::Constant(1.2);
  EXPECT_EQ(m.Update(0, q, out, false, true) & kMonitorTripMask, 0u);
  q += step;
  q[2] -= 5e-6;  // the ramp's shortfall, exactly W
  EXPECT_EQ(m.Update(1, q, out, false, true) & kMonitorTripMask, 0u);
  q += step;
  q[4] += 3e-3;  // across a gap: not differenced
  EXPECT_EQ(m.Update(3, q, out, false, true) & kMonitorTripMask, 0u);
  EXPECT_EQ(m.filter_counts().residual_checked, 1);
  EXPECT_NEAR(m.filter_counts().max_residual_rad, 5e-6, 1e-15);
  q += step;
  EXPECT_EQ(m.Update(4, q, out, false, true) & kMonitorTripMask, 0u);
  q += step;
  q[3] += 5e-6 + 1e-9;
  const std::uint32_t f = m.Update(5, q, out, false, true);
  EXPECT_TRUE(f & kMonitorActuatorOutside);
  EXPECT_TRUE(f & kMonitorActuatorTrip);
  EXPECT_NE(std::string(m.trip_reason()).find("joint 4"), std::string::npos) << m.trip_reason();
  EXPECT_NE(std::string(m.trip_reason()).find("W = 5e-06 rad"), std::string::npos)
      << m.trip_reason();
  EXPECT_EQ(m.filter_counts().first_actuator_step, 5);
  EXPECT_EQ(m.filter_counts().residual_outside, 1);

  // Not a filtered controller: nothing is differenced.
  RuntimeMonitor plain(o);
  Vector6d p = Vector6d::Zero();
  for (int k = 0; k < 3; ++k, p += Vector6d::Constant(0.1)) {
    EXPECT_EQ(plain.Update(k, p, out, false, false) & kMonitorTripMask, 0u);
  }
  EXPECT_EQ(plain.filter_counts().residual_checked, 0);

  // Reported only when the trip is off.
  RuntimeMonitor::Options off = o;
  SetMonitorTrips("dv,region,growth", &off);
  RuntimeMonitor quiet(off);
  Vector6d r = Vector6d::Zero();
  quiet.Update(0, r, out, false, true);
  r += step + Vector6d::Constant(1e-4);
  const std::uint32_t g = quiet.Update(1, r, out, false, true);
  EXPECT_TRUE(g & kMonitorActuatorOutside);
  EXPECT_FALSE(g & kMonitorTripMask);
}

// A robot that scales speeds (slider, reduced or safeguard mode) is outside the filter's proof.
TEST(RuntimeMonitor, AScaledSpeedTripsTheActuatorCheck) {
  RuntimeMonitor m(Opts());
  EXPECT_EQ(m.UpdateSpeedScaling(0, 1.0), 0u);
  const std::uint32_t f = m.UpdateSpeedScaling(1, 0.5);
  EXPECT_TRUE(f & kMonitorActuatorTrip);
  EXPECT_NE(std::string(m.trip_reason()).find("scales every speed by 0.5"), std::string::npos)
      << m.trip_reason();
  EXPECT_EQ(m.filter_counts().speed_scaled, 1);
  EXPECT_EQ(m.filter_counts().first_actuator_step, 1);
}

// No decreasing command within the rate box: before the first feasible step (the arm starting
// from rest behind a moving reference) it is counted and the claim starts later; after it, the
// step is outside the proof and trips.
TEST(RuntimeMonitor, AnInfeasibleFilterStepTripsOnceTheProofHasStarted) {
  RuntimeMonitor::Options o = FilteredOpts(1e-3);
  RuntimeMonitor m(o);
  controller::StepOutput out;
  out.e = Vector3d(5e-4, 0, 0);
  out.e_next = out.e;
  const Vector6d q = Vector6d::Zero();
  out.filter_flags = controller::kFilterActive | controller::kFilterInfeasible;
  EXPECT_EQ(m.Update(0, q, out, false, true) & kMonitorTripMask, 0u);
  EXPECT_EQ(m.Update(1, q, out, false, true) & kMonitorTripMask, 0u);
  out.filter_flags = controller::kFilterActive | controller::kFilterConstraint;
  EXPECT_EQ(m.Update(2, q, out, false, true) & kMonitorTripMask, 0u);
  EXPECT_EQ(m.filter_counts().infeasible_before_start, 2);
  EXPECT_EQ(m.filter_counts().proof_start_step, 2);
  out.filter_flags = controller::kFilterActive | controller::kFilterInfeasible;
  EXPECT_TRUE(m.Update(3, q, out, false, true) & kMonitorActuatorTrip);
  EXPECT_NE(std::string(m.trip_reason()).find("rate box"), std::string::npos) << m.trip_reason();
  EXPECT_EQ(m.filter_counts().infeasible, 1);
}

// Cycles the loop marks off the robot's schedule (a late command, a restart from rest): their
// one-step checks are not evaluated, neither counted nor reset; past the window a residual
// outside W trips again; the region and the error bound are still checked.
TEST(RuntimeMonitor, CyclesOffTheScheduleAreNotDifferencedAndTheCheckResumesAfterThem) {
  RuntimeMonitor::Options o = FilteredOpts(1e-4, 1e-6);
  controller::StepOutput out;
  out.e = Vector3d(5e-4, 0, 0);  // outside r: ΔV is the filter's claim
  out.e_next = out.e;
  out.u = Vector6d::Constant(0.1);
  out.u_plant = out.u;
  out.u_acting = out.u;
  const Vector6d step = 0.002 * out.u_acting;
  RuntimeMonitor m(o);
  Vector6d q = Vector6d::Constant(0.3);
  EXPECT_EQ(m.Update(0, q, out, false, true) & kMonitorTripMask, 0u);
  m.MarkOffSchedule(3);  // the command of step 0 reached the arm a tick late
  for (int k = 1; k <= 3; ++k) {
    q += step + Vector6d::Constant(1e-4);  // 100 W off T u, and ΔV ≥ 0 (e does not fall)
    EXPECT_EQ(m.Update(k, q, out, false, true) & kMonitorTripMask, 0u) << "step " << k;
  }
  EXPECT_EQ(m.filter_counts().off_schedule, 3);
  EXPECT_EQ(m.filter_counts().first_off_schedule_step, 1);
  EXPECT_EQ(m.filter_counts().residual_checked, 0);
  EXPECT_EQ(m.filter_counts().dv_evaluated, 0);
  EXPECT_EQ(m.gap_cycles(), 0);  // not a gap in the robot's steps
  out.e *= 0.9;                  // decreasing
  q += step;
  EXPECT_EQ(m.Update(4, q, out, false, true) & kMonitorTripMask, 0u);
  EXPECT_EQ(m.filter_counts().residual_checked, 1);
  EXPECT_EQ(m.filter_counts().dv_evaluated, 1);
  q += step + Vector6d::Constant(2e-6);
  out.e *= 0.9;
  const std::uint32_t f = m.Update(5, q, out, false, true);
  EXPECT_TRUE(f & kMonitorActuatorTrip) << MonitorFlagNames(f);
  EXPECT_NE(std::string(m.trip_reason()).find("residual bound W"), std::string::npos)
      << m.trip_reason();
  EXPECT_EQ(m.filter_counts().first_actuator_step, 5);

  // The error bound still trips inside a window.
  RuntimeMonitor g(o);
  controller::StepOutput big = out;
  g.Update(0, q, big, false, true);
  g.MarkOffSchedule(10);
  big.e *= 10.0;
  EXPECT_TRUE(g.Update(1, q, big, false, true) & kMonitorErrorBoundTrip);
}

// A loop that cannot keep the period: more than max_off_schedule_steps consecutive cycles off
// the schedule trip the actuator check, naming the timing.
TEST(RuntimeMonitor, TooManyConsecutiveCyclesOffTheScheduleTrip) {
  RuntimeMonitor::Options o = FilteredOpts(1e-3);
  o.max_off_schedule_steps = 4;
  controller::StepOutput out;
  out.e = Vector3d(5e-4, 0, 0);
  out.e_next = out.e;
  RuntimeMonitor m(o);
  const Vector6d q = Vector6d::Zero();
  m.Update(0, q, out, false, true);
  m.MarkOffSchedule(4);
  for (int k = 1; k <= 4; ++k) {
    EXPECT_EQ(m.Update(k, q, out, false, true) & kMonitorTripMask, 0u) << "step " << k;
  }
  EXPECT_EQ(m.Update(5, q, out, false, true) & kMonitorTripMask, 0u);  // back on schedule
  m.MarkOffSchedule(10);
  std::uint32_t f = 0;
  int k = 6;
  for (; k <= 10 && !(f & kMonitorTripMask); ++k) f = m.Update(k, q, out, false, true);
  EXPECT_TRUE(f & kMonitorActuatorTrip) << MonitorFlagNames(f);
  EXPECT_EQ(k - 1, 10);  // the fifth in a row
  EXPECT_NE(std::string(m.trip_reason()).find("5 consecutive cycles off the robot's schedule"),
            std::string::npos)
      << m.trip_reason();
  // 0: never trips.
  o.max_off_schedule_steps = 0;
  RuntimeMonitor never(o);
  never.MarkOffSchedule(1000);
  for (int j = 0; j < 200; ++j) {
    EXPECT_EQ(never.Update(j, q, out, false, true) & kMonitorTripMask, 0u);
  }
}

// A restart from rest: the command before the brake is not differenced, and the claim starts
// again at the next feasible step (infeasible steps before it are not trips).
TEST(RuntimeMonitor, ARestartFromRestRestartsTheClaim) {
  RuntimeMonitor::Options o = FilteredOpts(1e-3, 1e-6);
  controller::StepOutput out;
  out.e = Vector3d(5e-4, 0, 0);
  out.e_next = out.e;
  out.u_acting = Vector6d::Constant(0.2);
  RuntimeMonitor m(o);
  Vector6d q = Vector6d::Zero();
  out.filter_flags = controller::kFilterActive;
  m.Update(0, q, out, false, true);
  EXPECT_EQ(m.filter_counts().proof_start_step, 0);
  m.RestartFromRest(1);
  out.filter_flags = controller::kFilterActive | controller::kFilterInfeasible;
  out.u_acting.setZero();         // from rest
  q += Vector6d::Constant(1e-3);  // the braking moved the arm: not T u of step 0's command
  EXPECT_EQ(m.Update(1, q, out, false, true) & kMonitorTripMask, 0u);
  EXPECT_EQ(m.Update(2, q, out, false, true) & kMonitorTripMask, 0u);  // at rest, infeasible
  EXPECT_EQ(m.filter_counts().restarts, 1);
  EXPECT_EQ(m.filter_counts().infeasible_before_start, 2);
  EXPECT_EQ(m.filter_counts().residual_outside, 0);
  EXPECT_EQ(m.filter_counts().residual_checked, 1);  // step 1 → 2, at rest: 0 off T · 0
  out.filter_flags = controller::kFilterActive;
  EXPECT_EQ(m.Update(3, q, out, false, true) & kMonitorTripMask, 0u);
  out.filter_flags = controller::kFilterActive | controller::kFilterInfeasible;
  EXPECT_TRUE(m.Update(4, q, out, false, true) & kMonitorActuatorTrip);
  EXPECT_EQ(m.filter_counts().proof_start_step, 0);  // the first start is kept
}

}  // namespace
}  // namespace lyapac::robot
