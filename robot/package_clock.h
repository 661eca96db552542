#pragma once
/// The robot's clock on the host's: how old a data package (or the command answering it) is on
/// the host's clock, from the robot's timestamp alone. The robot stamps each package with its
/// own time ts; the host receives it at h. The offset h − ts is the clock difference plus the
/// package's delay; its smallest value so far dates the robot's clock with the least delay seen,
/// so age = (h − ts) − min is how much later than the fastest delivery this package arrived
/// (or, with h the time a command is written, how long after the robot's tick the command
/// leaves). The minimum may rise by `drift` seconds per second of robot time: a host clock
/// running slower than the robot's is tracked at up to that rate, a faster one at any rate.
/// Allocation-free; never throws.

#include <algorithm>

namespace lyapac::robot {

class PackageClock {
 public:
  /// drift ≥ 0 [s/s]: 1e-4 (100 ppm) is ten times a quartz oscillator's tolerance.
  explicit PackageClock(double drift = 1e-4) : drift_(std::max(drift, 0.0)) {}

  /// A package with robot timestamp robot_s received at host_s [s, each on its own clock].
  void Receive(double host_s, double robot_s) {
    const double sample = host_s - robot_s;
    if (!dated_) {
      offset_s_ = sample;
      dated_ = true;
    } else {
      offset_s_ = std::min(offset_s_ + drift_ * std::max(robot_s - last_robot_s_, 0.0), sample);
    }
    last_robot_s_ = robot_s;
  }
  /// How long after the fastest delivery host_s is, for the package stamped robot_s [s]; 0 before
  /// the first package.
  double Age(double host_s, double robot_s) const {
    return dated_ ? host_s - robot_s - offset_s_ : 0.0;
  }
  bool dated() const { return dated_; }
  double offset_s() const { return offset_s_; }

 private:
  double drift_;
  bool dated_ = false;
  double offset_s_ = 0.0;
  double last_robot_s_ = 0.0;
};

}  // namespace lyapac::robot
