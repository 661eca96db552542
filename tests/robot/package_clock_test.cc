#include "robot/package_clock.h"

#include <gtest/gtest.h>

#include <random>

namespace lyapac::robot {
namespace {

constexpr double kT = 0.002;         // 500 Hz
constexpr double kHostStart = 1e4;   // the host's clock reads 10⁴ s at the robot's 0
constexpr double kRounding = 1e-11;  // doubles near 10⁴ s are 1.8e-12 s apart

// A package delivered late by the host's stall shows its lateness; the ones on time show none.
TEST(PackageClock, AStalledPackageShowsHowLateItArrived) {
  PackageClock c;
  EXPECT_EQ(c.Age(5.0, 1.0), 0.0);  // not dated yet
  for (int k = 0; k < 5000; ++k) {
    const double ts = k * kT;
    const double delay = 50e-6 + (k == 2500 ? 3e-3 : 0.0);
    const double h = kHostStart + ts + delay;
    c.Receive(h, ts);
    // The command leaves 30 µs after the package arrived.
    const double age = c.Age(h + 30e-6, ts);
    if (k == 2500) {
      // Less the minimum's allowed rise over the period (100 ppm of 2 ms): it dates this one.
      EXPECT_NEAR(age, 3e-3 + 30e-6 - 1e-4 * kT, kRounding);
    } else {
      EXPECT_NEAR(age, 30e-6, kRounding) << "package " << k;
    }
  }
}

// Delays spread over [50, 300] µs: ages are the delay above the fastest delivery seen.
TEST(PackageClock, AgesAreTheDelayAboveTheFastestDelivery) {
  PackageClock c;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> delay(50e-6, 300e-6);
  double max_age = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double ts = k * kT;
    const double d = k == 0 ? 50e-6 : delay(rng);
    c.Receive(kHostStart + ts + d, ts);
    const double age = c.Age(kHostStart + ts + d, ts);
    EXPECT_GE(age, -kRounding);
    max_age = std::max(max_age, age);
  }
  // The minimum rises at most 100 ppm over 40 s (4 ms), and deliveries near 50 µs keep it down.
  EXPECT_LE(max_age, 250e-6 + kRounding);
  EXPECT_GT(max_age, 240e-6);
}

// The host's clock drifting from the robot's within the allowance (±50 ppm) is tracked: ages stay
// zero for on-time packages. Beyond it (+500 ppm, or a simulated robot clock that does not run in
// real time) ages grow by the excess: 400 ppm × 10 s = 4 ms.
TEST(PackageClock, DriftWithinTheAllowanceIsTrackedAndBeyondItShowsAsAge) {
  for (const double ppm : {-50.0, 50.0, 500.0}) {
    PackageClock c(1e-4);
    double age = 0.0;
    for (int k = 0; k <= 5000; ++k) {
      const double ts = k * kT;
      const double h = kHostStart + ts * (1.0 + ppm * 1e-6) + 50e-6;
      c.Receive(h, ts);
      age = c.Age(h, ts);
    }
    if (ppm <= 50.0) {
      EXPECT_NEAR(age, 0.0, 5000 * 4 * 1.8e-12) << ppm << " ppm";
    } else {
      // Each of the 5000 updates rounds the minimum near 10⁴ s (1.8e-12 s apart).
      EXPECT_NEAR(age, 400e-6 * 10.0, 5000 * 4 * 1.8e-12) << ppm << " ppm";
    }
  }
}

}  // namespace
}  // namespace lyapac::robot
