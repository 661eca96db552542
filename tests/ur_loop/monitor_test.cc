#include "ur10/loop/monitor.h"

#include <gtest/gtest.h>

namespace lyapac::ur10::loop {
namespace {

RuntimeMonitor::Options Opts() {
  RuntimeMonitor::Options o;
  o.Q = 5.0 * Matrix3d::Identity();
  o.uub_radius_m = 0.02;
  o.max_increase_steps = 3;
  o.error_growth = 1.25;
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

}  // namespace
}  // namespace lyapac::ur10::loop
