#pragma once
/// A loopback simulator of the UR controller's host-facing side, wire-compatible with UR's
/// published RTDE clients (ur-interface.md §1.4):
/// - RTDE server (protocol v2 and v1; version and controller-version requests; output and
///   input recipes with NOT_FOUND / IN_USE answers; start/pause; data packages at the
///   controller rate or a divisor of it; text messages both ways; several clients at once);
/// - a URScript port taking one command per line from the subset of ur_io/script/script.h;
///   anything else is answered with an ERROR text message on every RTDE connection and
///   causes no motion;
/// - a dashboard server with the common commands (ur_io/dashboard/dashboard.h);
/// - the primary client interface (ur_io/primary/primary.h): version message, then robot
///   state with RobotModeData and JointData (10 Hz) and, first, KinematicsInfo with the
///   arm's DH table (calibrated with Options::calibration) and ConfigurationData (limits,
///   DH table, robot type).
/// The arm is a perfect joint-velocity plant integrated exactly with speedj's semantics
/// (linear ramp of the leading axis at a, then constant speed; when t expires without a new
/// command the joints decelerate at a to rest). Position and speed limit violations cause a
/// protective stop, reported through safety_mode / safety_status_bits. Timing: tick k+1
/// integrates the period [t_k, t_k+1] with the newest command received before it and then
/// publishes state k+1 (target and actual are the same: no servo lag), so a host that answers
/// state k within one period sees q(k+1) = q(k) + T u(k) after the ramp, as in (eq. 1); a late
/// command acts from the following tick. After a late wake-up the loop integrates every due
/// tick and publishes only the newest state, as a controller short of time does. Faults are
/// injected
/// from a plan (fault.h). One event-loop thread serves every socket and the control ticks.
///
/// RTDE fields: every output and input field of the RTDE guide for the reported software
/// version (ur_io/rtde/fields.h; a field gated out for that version, or unknown to UR,
/// answers NOT_FOUND, as the controller does). Outputs are modelled from the arm's state,
/// reflected from the I/O image (digital/analog outputs, speed slider, input registers, and
/// output registers set by `write_output_*_register` script lines) or documented constants
/// (README "RTDE fields served by ur-sim"). Inputs are stored; masked outputs latch.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "ur/actuator.h"
#include "ur/model.h"
#include "ur_io/rtde/codec.h"
#include "ur_io/rtde/fields.h"
#include "ur_sim/fault.h"

namespace lyapac::ur_sim {

/// One line received on the script port.
struct ScriptLogEntry {
  double controller_time_s = 0.0;  ///< the simulator's timestamp when the line arrived
  int connection = 0;              ///< script connection number (1, 2, ...)
  std::string line;                ///< as received, without the newline
  bool accepted = false;           ///< parsed, allowed in the current state and applied
  std::string error;               ///< why it was rejected
};

/// The arm's state as the simulator publishes it.
struct SimState {
  double timestamp_s = 0.0;
  std::uint64_t control_step = 0;
  std::array<double, 6> q{};
  std::array<double, 6> qd{};         ///< actual joint speeds (RTDE actual_qd)
  std::array<double, 6> target_qd{};  ///< commanded, ramped speeds (RTDE target_qd)
  std::array<double, 6> qdd{};
  ur_io::rtde::RobotMode robot_mode = ur_io::rtde::RobotMode::kRunning;
  ur_io::rtde::SafetyMode safety_mode = ur_io::rtde::SafetyMode::kNormal;
  ur_io::rtde::RuntimeState runtime_state = ur_io::rtde::RuntimeState::kStopped;
  double speed_fraction = 1.0;  ///< the speed slider (RTDE target_speed_fraction)
  double speed_scaling = 1.0;   ///< slider × reduced mode's scaling (RTDE speed_scaling)
};

/// Counters of a simulator run.
struct SimStats {
  std::uint64_t ticks = 0;
  std::uint64_t overrun_ticks =
      0;  ///< ticks run late (caught up, package sent) after a late wake-up
  std::uint64_t late_wakeups = 0;  ///< event-loop wake-ups that found more than one tick due
  std::uint64_t packages_sent = 0;
  std::uint64_t packages_lost = 0;  ///< dropped by a lose fault
  int rtde_connections = 0;
  int script_lines = 0;
  int script_rejected = 0;
  int protective_stops = 0;
  std::vector<std::string> faults_fired;
};

/// The simulator. Start() binds the sockets and runs the event loop in a thread.
class UrSim {
 public:
  struct Options {
    std::string bind_address = "127.0.0.1";  ///< loopback by default
    std::uint16_t rtde_port = 30004;         ///< 0: pick a free port (tests)
    std::uint16_t script_port = 30002;
    std::uint16_t dashboard_port = 29999;
    std::uint16_t primary_port = 30001;          ///< primary client interface (version, joints, DH)
    ur::ModelType model = ur::ModelType::kUr10;  ///< kinematics and limits
    /// The arm's factory calibration (kinematics YAML, ur/calibration.h), null: nominal. The
    /// plant's TCP pose and speed then follow the calibrated chain, and the primary interface
    /// serves its DH table in KinematicsInfo; so the chain must be a DH chain (CalibrationDh).
    std::shared_ptr<const ur::Calibration> calibration;
    double rate_hz = 125.0;  ///< control rate: 125 (CB3) or 500 (e-Series)
    /// Remote control (e-Series, PolyScope >= 5.6): off, the dashboard's `is in remote control`
    /// answers false and script-port lines are not run (each is rejected with the reason).
    bool remote_control = true;
    /// Initial speed slider fraction in [0, 1] (target_speed_fraction, speed_scaling).
    double speed_slider = 1.0;
    /// Reported controller version (RTDE 'v', dashboard, field gating); all zero: the default
    /// of the rate (SimControllerVersion(rate_hz)). Major 3 (CB3) at 125 Hz, 5 at 500 Hz.
    ur_io::rtde::ControllerVersion software_version{};
    std::array<double, 6> q0{};  ///< initial joint angles [rad]
    /// What the arm does between a speedj received and the joints a period later
    /// (ur/actuator.h): ur-sim applies the model's latency (speedj acts latency_periods ticks
    /// after it arrived; a stop clears what is pending), its time constant (actual_qd follows
    /// target_qd, the ramped command, at τ), its position noise and its period jitter (seeded
    /// by actuator_seed). The grid and the ramp's a come from the script line itself (its
    /// decimals, its a). Default `ideal`: no latency, no lag, no noise.
    ur::ActuatorModel actuator = ur::ActuatorPreset("ideal");
    std::uint64_t actuator_seed = 1;
    std::vector<Fault> faults;
    /// Dashboard refuses "unlock protective stop" until this long after the stop [s].
    double unlock_delay_s = 5.0;
    /// Deceleration of a protective stop [rad/s^2] (category 2 stop).
    double protective_stop_decel_rad_s2 = 20.0;
    /// Tolerance above the joint speed limit before a protective stop [rad/s]: covers the
    /// last digit of a 6-decimal command.
    double speed_limit_tolerance_rad_s = 1e-6;
    /// Where every received script line (and simulator events) is logged; may be null.
    std::ostream* log = nullptr;
    /// Seconds after which the event loop ends by itself (0: never). Bounds test processes.
    double max_runtime_s = 0.0;
    /// SCHED_FIFO priority of the event-loop thread (0: default scheduler). The thread sleeps
    /// in ppoll between ticks, so this costs no CPU; it keeps a loaded host from delaying
    /// the simulated controller's ticks. A refusal is logged and the loop runs unprivileged.
    int realtime_priority = 0;
    /// A simulated clock, for tests whose subject is not timing: once the RTDE stream has
    /// started, the next control tick runs as soon as a script line answers the last package
    /// (or after lockstep_timeout_s of wall time without one), not on the wall clock; a tick
    /// that sent no package (a slower recipe) is followed on the wall clock. Robot
    /// time (timestamps, the plant's integration step) is unchanged; a loaded host only makes
    /// the run slower, never different. Faults about the robot (protective-stop, program-stop,
    /// slider, reduced) and lose (N ticks without a package: a gap of N periods in robot time)
    /// are then timed in robot time; the others need the wall clock (IsValid refuses).
    bool lockstep = false;
    double lockstep_timeout_s = 1.0;
    /// Open connections per port; one more is told so (an RTDE text message or a text line)
    /// and closed. UR documents no limit; 32 is twice the 16 RTDE clients of the soak test.
    int max_clients_per_port = 32;
    /// Checks every field; false with *why naming it.
    bool IsValid(std::string* why) const;
  };

  /// Throws std::invalid_argument when options are invalid.
  explicit UrSim(Options options);
  ~UrSim();
  UrSim(const UrSim&) = delete;
  UrSim& operator=(const UrSim&) = delete;

  /// Binds the three listeners and starts the event loop; false with *why (e.g. port in use).
  bool Start(std::string* why);
  /// Ends the event loop and closes every socket (idempotent).
  void Stop();
  /// Blocks until the event loop has ended (Stop, dashboard "shutdown" or max_runtime_s).
  void Wait();
  /// True while the event loop runs.
  bool running() const { return running_.load(); }

  std::uint16_t rtde_port() const { return rtde_port_; }
  std::uint16_t script_port() const { return script_port_; }
  std::uint16_t dashboard_port() const { return dashboard_port_; }
  std::uint16_t primary_port() const { return primary_port_; }
  const Options& options() const { return options_; }

  /// Copies of the log, state and counters (thread-safe).
  std::vector<ScriptLogEntry> script_log() const;
  SimState state() const;
  SimStats stats() const;

 private:
  struct Impl;
  Options options_;
  std::unique_ptr<Impl> impl_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::uint16_t rtde_port_ = 0;
  std::uint16_t script_port_ = 0;
  std::uint16_t dashboard_port_ = 0;
  std::uint16_t primary_port_ = 0;
};

/// The simulated arm: MakeModel(options.model) with options.calibration attached
/// (ur::ApplyCalibration, which throws std::invalid_argument naming the field when refused).
ur::UrModel SimModel(const UrSim::Options& options);

/// The DH table whose kinematics equal a calibrated model's chain: the inverse of
/// ur::CalibrationFromDh (O_1 = Tz(d_1) Rz(θ_1), O_i = Tx(a_{i−1}) Rx(α_{i−1}) Tz(d_i) Rz(θ_i),
/// a_6 = α_6 = 0). What UR's controller stores and sends is a DH table (KinematicsInfo); a
/// kinematics YAML after ur_calibration's correction step is in general not of this form and
/// is refused: false with *why naming the joint and the residual. A nominal model gives its dh.
bool CalibrationDh(const ur::UrModel& model, std::array<ur::DhJoint, 6>* dh, std::string* why);

/// The controller version the simulator reports: a 3.15 CB3 at 125 Hz, a 5.11 e-Series at
/// 500 Hz (URCL and SDU pick the maximum output rate from the major version).
ur_io::rtde::ControllerVersion SimControllerVersion(double rate_hz);
/// options.software_version, or SimControllerVersion(options.rate_hz) when it is all zero.
ur_io::rtde::ControllerVersion SimControllerVersion(const UrSim::Options& options);

}  // namespace lyapac::ur_sim
