#pragma once
// Internal to ur_sim (not public API): the simulated arm.

#include <array>
#include <deque>
#include <functional>
#include <random>
#include <string>

#include "ur/actuator.h"
#include "ur/kinematics.h"
#include "ur/model.h"
#include "ur_io/rtde/fields.h"
#include "ur_io/script/script.h"
#include "ur_sim/detail/clock.h"
#include "ur_sim/ur_sim.h"

namespace lyapac::ur_sim::detail {

// The arm: a perfect joint-velocity plant integrated with speedj's semantics (ur_sim.h), its
// motion modes (speedj, stopj, servoj, speedl, stopl), robot and safety modes, the protective
// stop and the speed slider.
//
// Threads: event-loop thread only (no member is read elsewhere; what other threads see is
// the SimState the loop copies into SimClock's record under its mutex).
class Plant {
 public:
  // Called after a protective stop was entered, with its reason (the RTDE server tells every
  // client).
  using ProtectiveStopListener = std::function<void(const std::string& reason)>;

  explicit Plant(SimClock* clock);
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  void set_protective_stop_listener(ProtectiveStopListener listener) {
    on_protective_stop_ = std::move(listener);
  }

  // ---- the script port ----
  // Applies a parsed command when the robot and safety modes allow it; false with *why.
  bool Execute(const ur_io::script::Command& cmd, std::string* why);

  // ---- the dashboard ----
  void PowerOn();
  void PowerOff();
  void BrakeRelease();
  // Releases a protective stop; false (and no change) before options().unlock_delay_s.
  bool UnlockProtectiveStop();
  void RestartSafety();
  // "stop": a running motion decelerates like stopj at URCL's STOPJ_ACCELERATION.
  void StopProgram();
  // "pause": as StopProgram; false when no motion runs.
  bool PauseProgram();
  // True while speedj, servoj or speedl runs.
  bool ProgramRunning() const;
  /// Motion runs in safety modes NORMAL and REDUCED.
  bool MotionAllowed() const;
  ur_io::rtde::RobotMode robot_mode() const { return robot_mode_; }
  ur_io::rtde::SafetyMode safety_mode() const { return safety_mode_; }

  // ---- RTDE inputs and faults ----
  // Speed slider fraction in [0, 1].
  void set_speed_fraction(double fraction) { speed_fraction_ = fraction; }
  /// Safety mode REDUCED: motion continues, every speed scaled by `scaling` (0, 1].
  void EnterReducedMode(double scaling);
  /// What scales every commanded speed: the slider times the reduced mode's scaling.
  double SpeedScaling() const { return speed_fraction_ * reduced_scaling_; }
  void ProtectiveStop(const std::string& reason);

  // ---- the control tick ----
  // Integrates one control period [t_k, t_k+1] with the current command.
  void Integrate();
  // The state at the clock's current step.
  SimState Snapshot() const;
  // Tool pose (x, y, z, rotation vector) and twist of a state, in the base frame.
  void TcpPoseAndSpeed(const SimState& s, std::array<double, 6>* pose,
                       std::array<double, 6>* tcp_speed);

 private:
  enum class Motion { kIdle, kSpeedj, kStopj, kServoj, kSpeedl, kStopl, kProtectiveStop };

  bool Apply(const ur_io::script::Command& cmd, std::string* why);
  bool ApplySpeedj(const ur_io::script::Command& cmd, std::string* why);
  void StartSpeedj(const ur_io::script::Command& cmd);
  // Starts the speedj commands whose latency has passed (the actuator model's).
  void StartDueSpeedj();
  Vector6d TcpTwist();
  // Each fills the end speed and displacement of this period for its motion.
  void IntegrateSpeedj(Vector6d* end, Vector6d* disp);
  void IntegrateStop(Vector6d* end, Vector6d* disp);
  void IntegrateServoj(Vector6d* end, Vector6d* disp);
  // False when a protective stop was entered instead (the period is then integrated again).
  bool IntegrateSpeedl(Vector6d* end, Vector6d* disp);
  // False when the end speed broke a joint speed limit (protective stop entered).
  bool WithinSpeedLimits(const Vector6d& end);
  // q += disp, clamped at the joint limits (a protective stop there, *end = 0); qd = *end.
  void Step(Vector6d* end, const Vector6d& disp);

  SimClock* const clock_;
  const ur::UrModel model_;
  ur::Ur10Data data_;  // kinematics workspace
  ProtectiveStopListener on_protective_stop_;

  // qd_: the commanded (ramped) speeds, target_qd; v_: the actual ones, actual_qd (v_ = qd_
  // without a time constant).
  Vector6d q_, qd_, qdd_, v_;
  const ur::ActuatorModel actuator_;
  std::mt19937_64 rng_;                                                   // noise and jitter
  std::deque<std::pair<std::uint64_t, ur_io::script::Command>> pending_;  // (due step, speedj)
  Vector6d v_next_ = Vector6d::Zero();  // the tracking's end speed of the period integrated
  bool has_v_next_ = false;
  Motion motion_ = Motion::kIdle;
  Vector6d target_qd_ = Vector6d::Zero();
  Vector6d target_q_ = Vector6d::Zero();
  Vector6d target_twist_ = Vector6d::Zero();
  Vector6d twist_ = Vector6d::Zero();
  double accel_ = 1.0, accel_rot_ = 1.0;
  double remaining_t_ = 0.0;
  bool has_t_ = false;
  ur_io::rtde::RobotMode robot_mode_ = ur_io::rtde::RobotMode::kRunning;
  ur_io::rtde::SafetyMode safety_mode_ = ur_io::rtde::SafetyMode::kNormal;
  double protective_stop_time_ = -1e9;
  double speed_fraction_ = 1.0;
  double reduced_scaling_ = 1.0;  // 1 unless safety mode REDUCED
};

}  // namespace lyapac::ur_sim::detail
