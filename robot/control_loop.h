#pragma once
/// The robot control loop: paced by the robot's RTDE data packages, one controller step and
/// one speedj command per fresh state, with deadline monitoring, a ride-through of late or
/// missing packages (counted and bridged by the previous speedj) and a watchdog that stops
/// only on a sustained loss (no fresh state for `watchdog_ms`), NaN and speed-limit guards on the
/// wire, the runtime monitor with a switch to the fallback controller (or a stop), and a stop
/// command (stopj) on every exit path — completion, Ctrl-C, fault, error.
///
/// Time base: the controller's step k is the robot's clock, k = round((t − t0) / T) with t the
/// package timestamp and T = 1/rate, so coalesced or lost packages advance the reference as
/// physical time does. The tick (Run's per-cycle body) does not allocate after start-up.

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "common/enum_names.h"
#include "controller/controller.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "robot/monitor.h"
#include "ur/actuator.h"
#include "ur/model.h"
#include "ur_io/rtde/codec.h"

namespace lyapac::robot {

/// How a run ended.
enum class EndReason {
  kCompleted,           ///< duration reached
  kInterrupted,         ///< Ctrl-C / SIGTERM
  kConnectFailed,       ///< could not connect or complete the handshake
  kRobotNotReady,       ///< robot_mode not RUNNING or safety_mode not NORMAL at start
  kDisconnected,        ///< the controller closed a connection
  kWatchdog,            ///< no fresh state for watchdog_ms (a sustained loss), or stale data
  kProtectiveStop,      ///< safety_mode PROTECTIVE_STOP reported
  kSafetyStop,          ///< another non-normal safety_mode, or robot_mode left RUNNING
  kNonFiniteState,      ///< NaN/Inf joint state
  kNonFiniteCommand,    ///< the controller produced NaN/Inf
  kMonitorStop,         ///< the runtime monitor tripped with nothing to fall back to
  kProtocolError,       ///< malformed package or unexpected reply
  kSendFailed,          ///< a command could not be written
  kProgramStopped,      ///< the program was stopped (dashboard, pendant) while the loop streamed
  kStartOutsideRegion,  ///< the first state is outside the certified region: nothing streamed
};
/// The names of EndReason values (common/enum_names.h).
inline constexpr common::EnumName<EndReason> kEndReasonNames[] = {
    {EndReason::kCompleted, "completed"},
    {EndReason::kInterrupted, "interrupted"},
    {EndReason::kConnectFailed, "connect_failed"},
    {EndReason::kRobotNotReady, "robot_not_ready"},
    {EndReason::kDisconnected, "disconnected"},
    {EndReason::kWatchdog, "watchdog"},
    {EndReason::kProtectiveStop, "protective_stop"},
    {EndReason::kSafetyStop, "safety_stop"},
    {EndReason::kNonFiniteState, "non_finite_state"},
    {EndReason::kNonFiniteCommand, "non_finite_command"},
    {EndReason::kMonitorStop, "monitor_stop"},
    {EndReason::kProtocolError, "protocol_error"},
    {EndReason::kSendFailed, "send_failed"},
    {EndReason::kProgramStopped, "program_stopped"},
    {EndReason::kStartOutsideRegion, "start_outside_region"},
};
std::string_view ToString(EndReason r);
/// Inverse of ToString; throws std::invalid_argument.
EndReason EndReasonFromString(std::string_view name);
/// Process exit status for a reason: 0 completed, 130 interrupted, 1 otherwise.
int ExitStatus(EndReason r);

/// Per-cycle timing and guard data (the columns run-ur adds to simulate's steps.csv).
struct CycleRecord {
  double robot_time_s = 0.0;  ///< package timestamp
  double latency_ms = 0.0;    ///< package received -> command written
  double period_ms = 0.0;     ///< since the previous fresh package arrived
  bool late = false;          ///< latency above the deadline
  int skipped_packages = 0;   ///< older packages coalesced into this cycle
  std::uint32_t monitor_flags = 0;
  double lyapunov_delta = 0.0;  ///< ΔV(k−1) measured this cycle
  double residual_m = 0.0;      ///< plant residual measured this cycle
  /// Exact ΔL_c(k−1) (eq. 18) and bound (eq. 21) at state k−1, completed this cycle; NaN when not
  /// evaluated (no constants, not the actor-critic, first cycle, a gap).
  double lc_delta = std::numeric_limits<double>::quiet_NaN();
  double lc_bound21 = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t lc_flags = 0;  ///< lyapunov::OnlineLyapunovFlag bits of that evaluation
  bool fallback_active = false;
  bool guard_clamped = false;  ///< the wire guard clamped a joint speed
  bool sent = false;           ///< a command was written (false in dry runs)
  /// The command's age when written [ms]: from the robot's package timestamp, on the host's
  /// clock less the smallest receipt offset seen (LoopOptions::timing_check); 0 when unchecked.
  double command_age_ms = 0.0;
  bool off_schedule = false;  ///< older than the deadline: it may miss the tick meant to start it
  bool braking = false;       ///< a restart from rest: the loop braked the arm, sent no speedj
};

struct LoopOptions {
  std::string host = "127.0.0.1";
  std::uint16_t rtde_port = 30004;
  std::uint16_t script_port = 30002;
  double rate_hz = 125.0;             ///< robot rate; the controllers' T must be 1/rate_hz
  double duration_s = 10.0;           ///< run length in robot time [s]
  bool dry_run = false;               ///< compute and log commands, send none
  double speedj_accel_rad_s2 = 40.0;  ///< speedj a (URCL's value; SDU's maximum)
  double speedj_time_periods = 4.0;   ///< speedj t in robot periods: the arm stops by itself
                                      ///< this long after the last command
  double stop_accel_rad_s2 = 4.0;     ///< stopj a (URCL's STOPJ_ACCELERATION)
  /// No fresh state for this long [ms] -> stop: a sustained loss. Shorter gaps are ridden
  /// through, counted in LoopSummary::bridged_cycles: the previous speedj keeps the motion
  /// bounded for its t (speedj_time_periods) and then the arm decelerates to rest by itself,
  /// so the watchdog decides when the run is lost, not whether the arm is safe. 50 ms is 25
  /// periods at 500 Hz and 6.25 at 125 Hz: it rides through the scheduling stalls of a host
  /// without a real-time kernel (10-20 ms measured on a loaded 2-core machine, where a
  /// 2-period watchdog ended 500 Hz runs after 44-2133 cycles) and still ends a run within a
  /// tenth of a second of a real loss (cable pulled, controller hung).
  double watchdog_ms = 50.0;
  /// Consecutive packages whose timestamp did not advance (stale data) before a stop; with
  /// one package per period this is the watchdog counted in robot time.
  int stale_packages_limit = 2;
  double deadline_fraction = 0.5;  ///< a cycle is late when latency > this · T
  /// The timing a filtered controller's proof assumes (robot/monitor.h MarkOffSchedule): a
  /// command older than deadline_fraction · T since the robot stamped its package (the host's
  /// clock against the robot's: the smallest receipt offset so far, allowed to drift 100 ppm)
  /// may miss the tick that should start it, so the monitor does not difference the periods it
  /// acts in. false: packages are not dated (a robot on a simulated clock, ur-sim --lockstep,
  /// waits for every command, and the host's clock says nothing about it). Whatever this is,
  /// a gap of speedj's t or longer in robot time (the last speedj may have run out, the arm
  /// decelerating by itself) brakes the arm (stopj at speedj's a on every cycle until it is at
  /// rest) and restarts a filtered controller from rest (KinematicController::ForgetMotion).
  bool timing_check = true;
  double connect_timeout_s = 2.0;
  double startup_timeout_s = 2.0;  ///< first data package after START
  RuntimeMonitor::Options monitor;
  /// The pose the run is meant to start from (the scenario's q0) [rad]; NaN: not checked. At the
  /// first fresh state, before the first command, every joint further than start_tolerance_rad
  /// from it is named in LoopSummary::start_offset and passed to on_start_offset.
  Vector6d expected_start_q_rad = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// 1 mrad: far above the encoders' noise, below any pose difference that matters to a run.
  double start_tolerance_rad = 1e-3;
  /// Called once with LoopSummary::start_offset when the start differs (run-ur's warning).
  std::function<void(const std::string&)> on_start_offset;
  /// The certified region's joint box [rad] (the certificate's), for the message when the start
  /// is outside monitor.region; NaN: the joints are not named. A filtered primary whose first
  /// state is outside monitor.region ends the run before the first command
  /// (EndReason::kStartOutsideRegion) instead of falling back at step 0.
  Vector6d region_box_lo_rad = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  Vector6d region_box_hi_rad = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  bool IsValid(std::string* why) const;
};

/// Whether the actuator a filtered controller's proof assumes (its plant.actuator) can hold on
/// this loop: speedj ramps at the loop's a, so the model needs 0 < accel_rad_s2 ≤ a (an exact
/// model cannot hold on a UR arm), and its command grid must be the URScript line's
/// (10^-kDecimals rad/s) or an integer multiple of it. False names the field in *why. The
/// ControlLoop refuses a filtered primary that fails it.
bool ActuatorFitsTheLoop(const ur::ActuatorModel& m, const LoopOptions& o, std::string* why);

/// Headline numbers and the story of a run.
struct LoopSummary {
  EndReason end_reason = EndReason::kCompleted;
  std::string message;  ///< human-readable reason
  int cycles = 0;       ///< controller steps taken
  int commands_sent = 0;
  int late_cycles = 0;
  /// Commands older than the deadline when written (timing_check): the periods they act in are
  /// off the schedule the filter's proof assumes, and not differenced.
  bool timing_check = false;  ///< packages dated (LoopOptions::timing_check, a filtered primary)
  int off_schedule_commands = 0;
  double command_age_max_ms = 0.0;  ///< the oldest command written (timing_check)
  /// Restarts from rest after a gap of speedj's t or longer (a filtered controller in
  /// control) and the first one's step (−1: none).
  int restarts = 0;
  int first_restart_step = -1;
  int skipped_packages = 0;  ///< packages coalesced by the client (a newer one was queued)
  /// Cycles that bridged a gap: the robot clock advanced more than one period since the
  /// previous fresh state (packages coalesced or lost), ridden through with the previous speedj.
  int bridged_cycles = 0;
  int missed_periods = 0;  ///< robot periods without a command of their own, summed over gaps
  int stale_packages = 0;  ///< packages whose timestamp did not advance
  int guard_clamps = 0;    ///< cycles where the wire guard clamped
  int monitor_flagged_cycles = 0;
  double latency_p50_ms = 0.0;
  double latency_p99_ms = 0.0;
  double latency_max_ms = 0.0;
  double period_max_ms = 0.0;  ///< the longest gap between fresh states that a cycle ran after
  /// The gap that ended the run on the watchdog (no fresh state for watchdog_ms): its length
  /// measured from the last fresh state to the stop [ms], the last step taken before it and that
  /// step's robot time [s]. period_max_ms and late_cycles count only cycles that ran, so they
  /// do not include this gap. 0 and −1 when the watchdog did not end the run on time.
  double watchdog_gap_ms = 0.0;
  int watchdog_gap_after_step = -1;
  double watchdog_gap_after_s = 0.0;
  /// The first state's offset from LoopOptions::expected_start_q_rad, one clause per joint
  /// beyond the tolerance ("q1 (shoulder) = 0.5236 rad, q0 2.094 rad: −1.571 rad"); "" at q0.
  std::string start_offset;
  double start_max_offset_rad = 0.0;  ///< the largest |q(0) − q0| over the joints [rad]
  bool stop_sent = false;             ///< stopj written to the script port
  std::string stop_detail;            ///< how (existing connection / reconnect) or why not
  bool fallback_engaged = false;
  int fallback_step = -1;
  std::string fallback_reason;
  std::uint32_t fallback_flags = 0;  ///< the monitor's MonitorFlag bits at the trip
  /// The exact Lyapunov check (eq. 16, eq. 18, eq. 21, eq. 22): whether it ran (constants given
  /// and the primary controller an actor-critic) and its counters over the run.
  bool lyapunov_check = false;
  lyapunov::OnlineLyapunovCounts lyapunov_counts;
  /// The Lyapunov filter's checks (the primary controller has a filter): ΔV outside
  /// filter_radius_m and, with a certificate, the certified region; their counters.
  bool filter_check = false;
  double filter_radius_m = 0.0;
  bool region_check = false;        ///< a certified region was given
  double residual_bound_rad = 0.0;  ///< W of the filter's actuator (the monitor's check)
  RuntimeMonitor::FilterCounts filter_counts;
  std::string active_controller;
  std::uint16_t protocol = 0;
  ur_io::rtde::ControllerVersion controller_version;
  std::vector<std::string> faults;          ///< faults detected, in order
  std::vector<std::string> robot_messages;  ///< RTDE text messages received
  double sample_time_s = 0.0;
  /// One line per headline number.
  std::string BriefReport() const;
};

/// Runs the loop against a UR controller (or the simulator).
class ControlLoop {
 public:
  /// `primary` and (optional) `fallback` must have T = 1/options.rate_hz and the model's
  /// limits; with options.monitor.constants and an actor-critic primary, the constants must
  /// be that controller's (T, Ξ, h, ‖Q‖, ‖R‖). A primary with a Lyapunov filter is monitored
  /// on its own claim (robot/monitor.h); without options.monitor.filter_radius_m the filter's
  /// ball radius is used. Throws std::invalid_argument naming the field otherwise or on
  /// invalid options.
  ControlLoop(const ur::UrModel& model, const controller::Trajectory& reference,
              controller::KinematicController* primary, controller::KinematicController* fallback,
              LoopOptions options);

  /// Connects, runs until the duration, an interrupt (*interrupt becomes true), or a fault,
  /// then stops the arm and disconnects. Fills *steps (simulate's records) and *cycles (one
  /// per step). Never throws for robot-side outcomes: they are in the summary.
  LoopSummary Run(const std::atomic<bool>* interrupt, std::vector<controller::StepRecord>* steps,
                  std::vector<CycleRecord>* cycles);

 private:
  class Session;  // one run: its connections, buffers, counters and steps (control_loop.cc)

  const ur::UrModel& model_;
  const controller::Trajectory& reference_;
  controller::KinematicController* primary_;
  controller::KinematicController* fallback_;
  LoopOptions options_;
  /// The primary controller when it learns (the exact Lyapunov check runs on it).
  const controller::KinematicController* primary_ac_ = nullptr;
};

/// Latency percentile (nearest rank, p in [0, 100]) of a sample; 0 when empty.
double Percentile(std::vector<double> values, double p);

}  // namespace lyapac::robot
