#include "robot/control_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "controller/lyapunov_filter.h"
#include "robot/package_clock.h"
#include "ur_io/net/socket.h"
#include "ur_io/rtde/client.h"
#include "ur_io/rtde/fields.h"
#include "ur_io/script/script.h"

namespace lyapac::robot {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

}  // namespace

bool ActuatorFitsTheLoop(const ur::ActuatorModel& m, const LoopOptions& o, std::string* why) {
  // The residual bound W assumes speedj ramps at no less than the model's a (the shortfall
  // change²/(2a) shrinks with a): an instant model (a = 0) cannot hold on any UR arm.
  if (!(m.accel_rad_s2 > 0.0) || m.accel_rad_s2 > o.speedj_accel_rad_s2) {
    return Fail(why, "plant.actuator: the verified controller's proof assumes the actuator '" +
                         m.name + "' (speedj ramp at " + std::to_string(m.accel_rad_s2) +
                         " rad/s^2, 0: speeds change at once), but the loop's speedj ramps at " +
                         std::to_string(o.speedj_accel_rad_s2) +
                         " rad/s^2 (--speedj-accel): the measured residual would leave W = 0 "
                         "at the first change of speed; set plant.actuator to ideal, ur-cb3 or "
                         "ur-e-series (README \"Actuator presets\") with an accel_rad_s2 of at "
                         "most --speedj-accel");
  }
  // The speeds the robot receives are URScript decimals: the model's grid must be that grid
  // or a coarser one whose points the line writes exactly.
  const double wire = std::pow(10.0, -ur_io::script::kDecimals);
  const double ratio = m.command_quantum_rad_s / wire;
  if (!(ratio >= 1.0 - 1e-9) || std::abs(ratio - std::round(ratio)) > 1e-6) {
    return Fail(why, "plant.actuator.command_quantum_rad_s: expected the URScript line's grid " +
                         std::to_string(wire) + " rad/s or an integer multiple of it, got " +
                         std::to_string(m.command_quantum_rad_s) + " (actuator '" + m.name + "')");
  }
  return true;
}

namespace {

// The output recipe the loop reads.
const std::vector<std::string>& OutputFields() {
  static const std::vector<std::string> f = {"timestamp",    "actual_q",           "robot_mode",
                                             "safety_mode",  "safety_status_bits", "runtime_state",
                                             "speed_scaling"};
  return f;
}

constexpr std::size_t kMaxRobotMessages = 200;

}  // namespace

std::string_view ToString(EndReason v) { return common::NameOf<EndReason>(kEndReasonNames, v); }

EndReason EndReasonFromString(std::string_view name) {
  return common::ValueOf<EndReason>(kEndReasonNames, name, "end reason");
}

int ExitStatus(EndReason r) {
  if (r == EndReason::kCompleted) return 0;
  if (r == EndReason::kInterrupted) return 130;
  return 1;
}

bool LoopOptions::IsValid(std::string* why) const {
  if (host.empty()) return Fail(why, "--robot: expected a host name or address");
  if (rate_hz != 125.0 && rate_hz != 500.0) {
    return Fail(why, "--rate: expected 125 or 500, got " + std::to_string(rate_hz));
  }
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    return Fail(why,
                "--duration-s: expected a finite value > 0, got " + std::to_string(duration_s));
  }
  if (!(speedj_accel_rad_s2 > 0.0) || speedj_accel_rad_s2 > 1e3) {
    return Fail(why, "speedj_accel_rad_s2: expected 0 < a <= 1000");
  }
  if (!(speedj_time_periods >= 1.0) || speedj_time_periods > 100.0) {
    return Fail(why, "speedj_time_periods: expected 1..100");
  }
  if (!(stop_accel_rad_s2 > 0.0) || stop_accel_rad_s2 > 1e3) {
    return Fail(why, "stop_accel_rad_s2: expected 0 < a <= 1000");
  }
  if (!(watchdog_ms > 0.0) || watchdog_ms > 60000.0) {
    return Fail(why, "watchdog_ms: expected 0 < ms <= 60000, got " + std::to_string(watchdog_ms));
  }
  if (stale_packages_limit < 1 || stale_packages_limit > 1000) {
    return Fail(
        why, "stale_packages_limit: expected 1..1000, got " + std::to_string(stale_packages_limit));
  }
  if (!(deadline_fraction > 0.0) || deadline_fraction > 10.0) {
    return Fail(why, "deadline_fraction: expected 0 < f <= 10");
  }
  if (!(connect_timeout_s > 0.0)) return Fail(why, "connect_timeout_s: expected > 0");
  if (!(startup_timeout_s > 0.0)) return Fail(why, "startup_timeout_s: expected > 0");
  return monitor.IsValid(why);
}

namespace {

// A physical figure with its unit and 4 significant digits (5e-05 m, 1e-06 rad: fixed-point
// with 3 decimals printed both as 0.000).
std::string Sig(double x, const char* unit) {
  char b[48];
  std::snprintf(b, sizeof b, "%.4g %s", x, unit);
  return b;
}

}  // namespace

std::string LoopSummary::BriefReport() const {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(3);  // timings [ms, s]: microseconds
  os << "run ended: " << ToString(end_reason) << " — " << message << "\n";
  os << "  cycles " << cycles << ", commands sent " << commands_sent << ", late " << late_cycles
     << ", skipped packages " << skipped_packages << ", stale packages " << stale_packages
     << ", bridged gaps " << bridged_cycles << " (" << missed_periods << " periods)\n";
  if (watchdog_gap_after_step >= 0) {
    os << "  watchdog: the gap after step " << watchdog_gap_after_step
       << " (t = " << watchdog_gap_after_s << " s) lasted " << watchdog_gap_ms
       << " ms (not in period max " << period_max_ms << " ms)\n";
  }
  if (!start_offset.empty()) os << "  start: not at the scenario's q0: " << start_offset << "\n";
  os << "  cycle latency p50 " << latency_p50_ms << " ms, p99 " << latency_p99_ms << " ms, max "
     << latency_max_ms << " ms (T = " << sample_time_s * 1e3 << " ms)\n";
  os << "  controller " << active_controller;
  if (fallback_engaged)
    os << " (fallback engaged at step " << fallback_step << ": " << fallback_reason << ")";
  if (lyapunov_check) {
    const lyapunov::OnlineLyapunovCounts& c = lyapunov_counts;
    os << "\n  exact Lyapunov check (eq. 16/18, 21, 22): " << c.evaluated << " cycles evaluated, "
       << "dL_c >= 0 outside the UUB set " << c.not_decreasing_outside_uub << ", (21) violated "
       << c.bound21_violated << ", worst dL_c - (21) " << Sig(c.worst_margin, "") << "at step "
       << c.worst_margin_step;
    if (filter_check) {
      os << " (eq. 21 is the paper's bound for its unfiltered actor-critic, logged for "
            "comparison; the filter's own claim is the check below)";
    }
  }
  if (filter_check) {
    const RuntimeMonitor::FilterCounts& f = filter_counts;
    os << "\n  Lyapunov filter check: dV >= 0 outside r = " << Sig(filter_radius_m, "m") << " in "
       << f.dv_nonnegative_outside << " of " << f.dv_outside_radius << " cycles";
    if (region_check) {
      os << "; outside the certified region " << f.outside_region << " of " << f.region_checked
         << " cycles";
      if (f.first_outside_step >= 0) {
        os << " (first at step " << f.first_outside_step << ": "
           << lyapunov::ToString(f.first_outside) << ")";
      }
    }
    os << "\n  actuator check: residual outside W = " << Sig(residual_bound_rad, "rad") << " in "
       << f.residual_outside << " of " << f.residual_checked << " steps (largest "
       << Sig(f.max_residual_rad, "rad") << "), speed scaled in " << f.speed_scaled << " cycles";
    os << "\n  timing: " << off_schedule_commands << " commands older than the deadline (oldest "
       << command_age_max_ms << " ms), " << restarts << " restarts from rest";
    if (first_restart_step >= 0) os << " (first at step " << first_restart_step << ")";
    os << "; " << f.off_schedule << " cycles off the schedule, not differenced";
  }
  os << "\n  stop: " << (stop_sent ? "sent" : "not sent") << " — " << stop_detail << "\n";
  return os.str();
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  double rank = std::ceil(p / 100.0 * static_cast<double>(values.size()));
  std::size_t i =
      static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size())));
  return values[i - 1];
}

ControlLoop::ControlLoop(const ur::UrModel& model, const controller::Trajectory& reference,
                         controller::KinematicController* primary,
                         controller::KinematicController* fallback, LoopOptions options)
    : model_(model),
      reference_(reference),
      primary_(primary),
      fallback_(fallback),
      options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  if (!primary_) throw std::invalid_argument("run-ur: expected a controller");
  const double T = 1.0 / options_.rate_hz;
  for (controller::KinematicController* c : {primary_, fallback_}) {
    if (!c) continue;
    if (std::abs(c->common().sample_time_s - T) > 1e-12) {
      throw std::invalid_argument("sample_time_s: expected the robot period " + std::to_string(T) +
                                  " s for controller '" + std::string(c->name()) + "', got " +
                                  std::to_string(c->common().sample_time_s));
    }
  }
  primary_ac_ = primary_->learns() ? primary_ : nullptr;
  if (const controller::LyapunovFilter* f = primary_->lyapunov_filter()) {
    if (!ActuatorFitsTheLoop(f->options().actuator, options_, &why)) {
      throw std::invalid_argument(why);
    }
    if (!(options_.monitor.filter_radius_m > 0.0)) {
      options_.monitor.filter_radius_m = f->constants().ball_radius_m;
    }
  }
  if (options_.monitor.constants && primary_ac_) {
    std::string why2;
    if (!lyapunov::ConstantsMatchController(*options_.monitor.constants, *primary_ac_, &why2)) {
      throw std::invalid_argument("design constants for controller '" +
                                  std::string(primary_->name()) + "': " + why2);
    }
    if (options_.monitor.R != primary_ac_->common().R ||
        options_.monitor.Q != primary_ac_->common().Q) {
      throw std::invalid_argument(
          "monitor.Q/monitor.R: expected the controller's cost weights (eq. 5)");
    }
  }
}

// One run of the loop: the connections, buffers and counters of a run, and its steps: connect,
// then per cycle receive a fresh state / tick (controller, monitor, fallback) / guard / send /
// log, and on every exit path stop and disconnect. Nothing in a cycle allocates: strings are
// written only when the run ends.
class ControlLoop::Session {
 public:
  // How a receive ended: a fresh state to act on, a stale package (wait for the next one), or
  // the end of the run.
  enum class Received { kFresh, kStale, kEnded };

  Session(const ControlLoop& loop, std::vector<controller::StepRecord>* steps,
          std::vector<CycleRecord>* cycles);
  bool ended() const { return ended_; }
  // Ends the run; the first reason wins. Faults are also listed in the summary.
  void End(EndReason r, std::string message);

  void Connect();
  void StartCycles();
  Received ReceiveFreshState();
  bool CheckSchedule();
  bool Tick();
  bool GuardCommand();
  bool Send();
  void Log();
  void Stop();
  void Disconnect();
  LoopSummary Finish();

 private:
  bool ReceivePackage();
  void RecordWatchdogGap();
  bool CheckStart();
  void CollectRobotMessages();
  Received CheckTimestamp();
  bool ReadRobotState();
  void UpdateMonitor();
  controller::StepStatus StepActive();
  bool OnMonitorTrip();
  bool SwitchToFallback();
  void SendStop(std::string* err);
  void StartRestart();
  void MarkLateCommand(Clock::time_point t_sent);

  const ControlLoop& loop_;
  const LoopOptions& options_;
  const double T_;  // the robot period 1/rate [s]
  const int num_steps_;
  const double speedj_t_;      // speedj t [s]
  const int streak_for_stop_;  // speedj t in periods, plus one (send_streak_ below)
  const double watchdog_s_;    // no fresh state for this long -> stop [s]
  // Grace after a switch to the fallback [steps]: the time speedj's ramp needs to reverse the
  // fastest joint (2 qd_max / a), plus one step; the fallback cannot reduce V before the arm
  // has braked.
  const int grace_steps_;
  std::vector<controller::StepRecord>* steps_;
  std::vector<CycleRecord>* cycles_;
  LoopSummary sum_;
  bool ended_ = false;

  ur_io::rtde::RtdeClient rtde_client_;
  ur_io::net::Socket script_;
  ur_io::rtde::Recipe recipe_;
  std::string why_;
  std::array<double, 6> qd_max_;
  int i_time_ = -1, i_q_ = -1, i_robot_ = -1, i_safety_ = -1;  // fields of the recipe
  int i_runtime_ = -1, i_scaling_ = -1;
  double speed_scaling_ = 1.0;  // the robot's, this cycle
  bool playing_seen_ = false;   // the robot has reported the program playing
  // Commands sent on consecutive robot periods, up to this cycle's package, and the robot time
  // of the package the last one answered. A program that is not playing after a streak longer
  // than speedj's t was stopped; after a gap (the loop stalled, a package lost) the last speedj
  // may have run out by itself, and the arm is stopped without anyone having stopped it.
  int send_streak_ = 0;
  double last_sent_ts_ = -1.0;
  std::optional<RuntimeMonitor> monitor_;  // armed once connected
  bool exact_check_ = false;
  controller::KinematicController* active_;
  controller::StepOutput out_;
  ur_io::rtde::DataPackage pkg_;
  ur_io::script::Line line_;
  // Across cycles.
  Clock::time_point last_fresh_;
  double last_ts_ = -1.0, t0_ = 0.0;
  bool have_first_ = false;
  int stale_run_ = 0;
  double sum_sq_ = 0.0;
  // This cycle.
  int skipped_ = 0;
  Clock::time_point t_recv_;
  double ts_ = 0.0;
  double period_ms_ = 0.0;
  int k_ = 0;
  Vector6d q_;
  Vector3d x_d_, x_d_next_;
  controller::ReferenceAhead ahead_;  // the reference d periods ahead (a predicting controller)
  CycleRecord cr_;
  std::array<double, 6> u_;  // the guarded command
  // The timing (LoopOptions::timing_check): the robot's clock on the host's.
  PackageClock package_clock_;
  // A restart from rest: braking (stopj every cycle) until this step (−1: none).
  int braking_until_ = -1;
  bool braking_ = false;
};

namespace {

ur_io::rtde::RtdeClient::Options RtdeOptions(const LoopOptions& options, double T) {
  ur_io::rtde::RtdeClient::Options ro;
  ro.connect_timeout_s = options.connect_timeout_s;
  ro.send_timeout_s = std::max(T, 0.05);
  return ro;
}

}  // namespace

ControlLoop::Session::Session(const ControlLoop& loop, std::vector<controller::StepRecord>* steps,
                              std::vector<CycleRecord>* cycles)
    : loop_(loop),
      options_(loop.options_),
      T_(1.0 / options_.rate_hz),
      num_steps_(controller::NumSteps(options_.duration_s, T_)),
      speedj_t_(options_.speedj_time_periods * T_),
      streak_for_stop_(static_cast<int>(std::ceil(options_.speedj_time_periods)) + 1),
      watchdog_s_(options_.watchdog_ms * 1e-3),
      grace_steps_(static_cast<int>(std::ceil(2.0 * loop.model_.qd_max_rad_s.maxCoeff() /
                                              options_.speedj_accel_rad_s2 / T_)) +
                   1),
      steps_(steps),
      cycles_(cycles),
      rtde_client_(RtdeOptions(options_, T_)),
      active_(loop.primary_) {
  sum_.sample_time_s = T_;
  sum_.active_controller = std::string(loop_.primary_->name());
  steps_->clear();
  cycles_->clear();
  steps_->reserve(static_cast<std::size_t>(num_steps_) + 1);
  cycles_->reserve(static_cast<std::size_t>(num_steps_) + 1);
  for (int i = 0; i < 6; ++i) qd_max_[i] = loop_.model_.qd_max_rad_s[i];
  pkg_.values.reserve(OutputFields().size());
}

void ControlLoop::Session::End(EndReason r, std::string message) {
  if (ended_) return;
  ended_ = true;
  sum_.end_reason = r;
  sum_.message = std::move(message);
  if (r != EndReason::kCompleted && r != EndReason::kInterrupted) {
    sum_.faults.push_back(std::string(ToString(r)) + ": " + sum_.message);
  }
}

// RTDE (protocol, controller version, output recipe), the script port (not in a dry run), then
// the data stream; a failure ends the run before the first cycle.
void ControlLoop::Session::Connect() {
  bool connected = rtde_client_.Connect(options_.host, options_.rtde_port, &why_) &&
                   rtde_client_.NegotiateProtocol(&why_) &&
                   rtde_client_.GetControllerVersion(&sum_.controller_version, &why_);
  if (connected && options_.rate_hz > 125.0 && sum_.controller_version.major < 5) {
    connected = Fail(&why_, "controller version " + std::to_string(sum_.controller_version.major) +
                                "." + std::to_string(sum_.controller_version.minor) +
                                " (CB3) streams at most 125 Hz, --rate asked for " +
                                std::to_string(options_.rate_hz));
  }
  connected =
      connected && rtde_client_.SetupOutputs(OutputFields(), options_.rate_hz, &recipe_, &why_);
  if (connected && !options_.dry_run) {
    connected = ur_io::net::ConnectTcp(options_.host, options_.script_port,
                                       options_.connect_timeout_s, &script_, &why_);
    if (!connected) why_ = "script port: " + why_;
  }
  connected = connected && rtde_client_.Start(&why_);
  sum_.protocol = rtde_client_.protocol();
  if (!connected) End(EndReason::kConnectFailed, why_);
}

// Once connected: the recipe's field indices, the runtime monitor, and the watchdog's clock (the
// start-up timeout counts from here).
void ControlLoop::Session::StartCycles() {
  i_time_ = recipe_.IndexOf("timestamp");
  i_q_ = recipe_.IndexOf("actual_q");
  i_robot_ = recipe_.IndexOf("robot_mode");
  i_safety_ = recipe_.IndexOf("safety_mode");
  i_runtime_ = recipe_.IndexOf("runtime_state");
  i_scaling_ = recipe_.IndexOf("speed_scaling");
  RuntimeMonitor::Options mo = options_.monitor;
  if (const controller::LyapunovFilter* f = loop_.primary_->lyapunov_filter()) {
    // The assumption of the filter's decrease: the residual W of its actuator at its T.
    mo.residual_bound_rad = f->constants().residual_bound_rad;
    mo.sample_time_s = f->constants().sample_time_s;
    sum_.residual_bound_rad = mo.residual_bound_rad;
  }
  monitor_.emplace(mo);
  exact_check_ = options_.monitor.constants.has_value() && loop_.primary_ac_ != nullptr;
  sum_.lyapunov_check = exact_check_;
  sum_.filter_check = loop_.primary_->lyapunov_filter() != nullptr;
  sum_.timing_check = sum_.filter_check && options_.timing_check && !options_.dry_run;
  sum_.filter_radius_m = sum_.filter_check ? options_.monitor.filter_radius_m : 0.0;
  sum_.region_check = sum_.filter_check && options_.monitor.region != nullptr;
  last_fresh_ = Clock::now();
}

ControlLoop::Session::Received ControlLoop::Session::ReceiveFreshState() {
  if (!ReceivePackage()) return Received::kEnded;
  const Received r = CheckTimestamp();
  if (r != Received::kFresh) return r;
  return ReadRobotState() ? Received::kFresh : Received::kEnded;
}

// The latest package within the watchdog's allowance (before the first one, the start-up
// timeout); false when the run ends (timeout, connection closed, protocol error).
bool ControlLoop::Session::ReceivePackage() {
  const double allowance = have_first_ ? watchdog_s_ : options_.startup_timeout_s;
  const double left = allowance - Seconds(Clock::now() - last_fresh_);
  skipped_ = 0;
  ur_io::rtde::RtdeClient::Receive st =
      rtde_client_.ReceiveLatest(std::max(left, 0.0), &pkg_, &skipped_, &why_);
  t_recv_ = Clock::now();
  CollectRobotMessages();
  if (st == ur_io::rtde::RtdeClient::Receive::kTimeout) {
    if (!have_first_) {
      End(EndReason::kConnectFailed, "no data package within the start-up timeout of " +
                                         std::to_string(options_.startup_timeout_s) + " s");
    } else {
      RecordWatchdogGap();
    }
    return false;
  }
  if (st == ur_io::rtde::RtdeClient::Receive::kClosed) {
    End(EndReason::kDisconnected, "RTDE connection closed by the controller");
    return false;
  }
  if (st != ur_io::rtde::RtdeClient::Receive::kData) {
    End(EndReason::kProtocolError, why_);
    return false;
  }
  sum_.skipped_packages += skipped_;
  return true;
}

// The watchdog's stop: the gap that ended the run (from the last fresh state to now, after the
// last step taken) into the summary, and a message that says where such a gap comes from.
void ControlLoop::Session::RecordWatchdogGap() {
  sum_.watchdog_gap_ms = Seconds(t_recv_ - last_fresh_) * 1e3;
  sum_.watchdog_gap_after_step = k_;
  sum_.watchdog_gap_after_s = k_ * T_;
  char b[512];
  std::snprintf(b, sizeof b,
                "no fresh state for %.4g ms (the watchdog, %.4g periods): the gap after step %d "
                "(t = %.4g s) lasted %.4g ms, longer than any period the loop ran "
                "(period_max_ms %.4g; late_cycles count only cycles that ran). A sustained loss "
                "of the data stream, or a host that did not schedule the loop or the robot's "
                "(simulator's) sender for that long: on a loaded host raise --watchdog-ms (or "
                "--watchdog-periods) or reduce the host's load",
                options_.watchdog_ms, watchdog_s_ / T_, k_, k_ * T_, sum_.watchdog_gap_ms,
                sum_.period_max_ms);
  End(EndReason::kWatchdog, b);
}

namespace {

std::string Rad(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.4g rad", x);
  return b;
}

std::string JointName(int j) {
  static constexpr const char* kNames[] = {"shoulder", "upper_arm", "forearm",
                                           "wrist_1",  "wrist_2",   "wrist_3"};
  return "q" + std::to_string(j + 1) + " (" + kNames[j] + ")";
}

}  // namespace

// The first state, before the first command (start-up: strings may be built here): its offset
// from the expected start, and with a certified region for a filtered primary, the refusal of a
// start outside it. False when the run ends.
bool ControlLoop::Session::CheckStart() {
  const Vector6d& q0 = options_.expected_start_q_rad;
  for (int j = 0; j < 6; ++j) {
    if (!std::isfinite(q0[j])) continue;
    const double d = q_[j] - q0[j];
    sum_.start_max_offset_rad = std::max(sum_.start_max_offset_rad, std::abs(d));
    if (std::abs(d) <= options_.start_tolerance_rad) continue;
    sum_.start_offset += std::string(sum_.start_offset.empty() ? "" : "; ") + JointName(j) + " = " +
                         Rad(q_[j]) + ", q0 " + Rad(q0[j]) + ": " + Rad(d);
  }
  if (!sum_.start_offset.empty() && options_.on_start_offset) {
    options_.on_start_offset(sum_.start_offset);
  }
  const lyapunov::CertifiedRegion* region = options_.monitor.region.get();
  if (!region || !loop_.primary_->lyapunov_filter()) return true;
  const lyapunov::RegionStatus st = region->CheckJoints(q_);
  if (st == lyapunov::RegionStatus::kInside) return true;
  std::string why;
  const Vector6d& lo = options_.region_box_lo_rad;
  const Vector6d& hi = options_.region_box_hi_rad;
  for (int j = 0; j < 6; ++j) {
    if (!(q_[j] < lo[j] || q_[j] > hi[j])) continue;
    why += std::string(why.empty() ? "" : "; ") + JointName(j) + " = " + Rad(q_[j]) +
           (q_[j] < lo[j] ? " below the box's lower bound " + Rad(lo[j])
                          : " above the box's upper bound " + Rad(hi[j]));
  }
  if (why.empty()) {
    why = st == lyapunov::RegionStatus::kJointBox ? "a joint outside the certificate's joint box"
          : st == lyapunov::RegionStatus::kBelowBarrier
              ? "q in the joint box but in a leaf where h < h_min is proved (below the barrier)"
              : "q in the joint box but in a leaf where sigma_min >= s is not proved";
  }
  End(EndReason::kStartOutsideRegion,
      "the arm starts outside the certificate's region (" + why +
          "): refused before any command (the filter's proof does not hold there); move the "
          "arm into the region (the scenario's q0, e.g. a fresh ur-sim) or run without "
          "--certificate");
  return false;
}

// The RTDE text messages received so far, into the summary (up to kMaxRobotMessages).
void ControlLoop::Session::CollectRobotMessages() {
  while (!rtde_client_.text_messages().empty()) {
    const ur_io::rtde::TextMessage& m = rtde_client_.text_messages().front();
    if (sum_.robot_messages.size() < kMaxRobotMessages) {
      sum_.robot_messages.push_back(std::string(ur_io::rtde::ToString(m.level)) + " " + m.source +
                                    ": " + m.message);
    }
    rtde_client_.text_messages().pop_front();
  }
}

// A fresh state has a finite timestamp past the last one; packages whose timestamp did not
// advance count towards the stale-data watchdog.
ControlLoop::Session::Received ControlLoop::Session::CheckTimestamp() {
  ts_ = std::get<double>(pkg_.values[i_time_]);
  if (!std::isfinite(ts_)) {
    End(EndReason::kNonFiniteState, "timestamp is not finite");
    return Received::kEnded;
  }
  if (have_first_ && !(ts_ > last_ts_)) {
    // Coalesced packages count too: stale_run counts packages, i.e. robot periods.
    sum_.stale_packages += 1 + skipped_;
    stale_run_ += 1 + skipped_;
    if (stale_run_ >= options_.stale_packages_limit) {
      End(EndReason::kWatchdog, "stale data: the timestamp did not advance for " +
                                    std::to_string(stale_run_) + " packages");
      return Received::kEnded;
    }
    return Received::kStale;
  }
  stale_run_ = 0;
  period_ms_ = have_first_ ? Seconds(t_recv_ - last_fresh_) * 1e3 : 0.0;
  last_fresh_ = t_recv_;
  last_ts_ = ts_;
  package_clock_.Receive(Seconds(t_recv_.time_since_epoch()), ts_);
  return Received::kFresh;
}

// The robot must be running with normal safety and finite joints. The first fresh state fixes
// t0; k is the robot's clock. False when the run ends (a fault, or the duration reached).
bool ControlLoop::Session::ReadRobotState() {
  const auto robot_mode =
      static_cast<ur_io::rtde::RobotMode>(std::get<std::int32_t>(pkg_.values[i_robot_]));
  const auto safety_mode =
      static_cast<ur_io::rtde::SafetyMode>(std::get<std::int32_t>(pkg_.values[i_safety_]));
  if (safety_mode == ur_io::rtde::SafetyMode::kProtectiveStop) {
    End(EndReason::kProtectiveStop,
        "protective stop reported by the controller (safety_mode PROTECTIVE_STOP)");
    return false;
  }
  if (safety_mode != ur_io::rtde::SafetyMode::kNormal ||
      robot_mode != ur_io::rtde::RobotMode::kRunning) {
    End(have_first_ ? EndReason::kSafetyStop : EndReason::kRobotNotReady,
        "robot_mode " + std::string(ur_io::rtde::ToString(robot_mode)) + ", safety_mode " +
            std::string(ur_io::rtde::ToString(safety_mode)) + " (expected RUNNING, NORMAL)");
    return false;
  }
  if (i_scaling_ >= 0) speed_scaling_ = std::get<double>(pkg_.values[i_scaling_]);
  if (i_runtime_ >= 0) {
    const auto runtime =
        static_cast<ur_io::rtde::RuntimeState>(std::get<std::uint32_t>(pkg_.values[i_runtime_]));
    if (runtime == ur_io::rtde::RuntimeState::kPlaying) playing_seen_ = true;
    if (playing_seen_ && runtime != ur_io::rtde::RuntimeState::kPlaying &&
        send_streak_ >= streak_for_stop_ && ts_ - last_sent_ts_ < 1.5 * T_) {
      End(EndReason::kProgramStopped,
          "the robot's program is " + std::string(ur_io::rtde::ToString(runtime)) +
              " while the loop streamed a speedj every period for the last " +
              std::to_string(send_streak_) +
              " periods: stopped or paused from the dashboard or the pendant, or the commands "
              "reach the arm later than speedj's t (--speedj-time-periods)");
      return false;
    }
  }
  const auto& qa = std::get<std::array<double, 6>>(pkg_.values[i_q_]);
  for (int i = 0; i < 6; ++i) q_[i] = qa[i];
  if (!q_.allFinite()) {
    End(EndReason::kNonFiniteState, "actual_q is not finite");
    return false;
  }
  if (!have_first_) {
    t0_ = ts_;
    have_first_ = true;
    if (!CheckStart()) return false;
  }
  const int k_prev = k_;
  k_ = static_cast<int>(std::llround((ts_ - t0_) / T_));
  if (k_prev >= 0 && k_ > k_prev + 1) {
    ++sum_.bridged_cycles;
    sum_.missed_periods += k_ - k_prev - 1;
  }
  if (k_ >= num_steps_) {
    End(EndReason::kCompleted, "duration of " + std::to_string(options_.duration_s) + " s reached");
    return false;
  }
  return true;
}

// The active controller's step k on the measured joints, then the runtime monitor and, when it
// trips, the switch to the fallback (or the end of the run). False when the run ends.
bool ControlLoop::Session::Tick() {
  x_d_ = loop_.reference_.Position(k_ * T_);
  x_d_next_ = loop_.reference_.Position((k_ + 1) * T_);
  const controller::StepStatus status = StepActive();
  if (status != controller::StepStatus::kOk) {
    End(EndReason::kNonFiniteCommand, "controller '" + std::string(active_->name()) + "' step " +
                                          std::to_string(k_) + ": " +
                                          std::string(controller::ToString(status)));
    return false;
  }
  cr_ = CycleRecord();
  UpdateMonitor();
  // In a dry run the commands are not executed, so the monitor's checks say nothing about
  // the controller: they are logged, never acted on.
  if ((cr_.monitor_flags & kMonitorTripMask) && !options_.dry_run &&
      options_.monitor.action != MonitorAction::kOff && !OnMonitorTrip()) {
    return false;
  }
  if (cr_.monitor_flags) ++sum_.monitor_flagged_cycles;
  return true;
}

// The active controller's step on the measured joints, with the reference d periods ahead for
// one that predicts across its actuator's latency (controller.h lookahead_periods).
controller::StepStatus ControlLoop::Session::StepActive() {
  const int d = active_->lookahead_periods();
  if (d > 0) ahead_ = controller::ReferenceAheadOf(loop_.reference_, k_, d, T_);
  return active_->Step(k_, q_, x_d_, x_d_next_, &out_, d > 0 ? &ahead_ : nullptr);
}

// The monitor's checks of this cycle, into the cycle record.
void ControlLoop::Session::UpdateMonitor() {
  // The exact check (eq. 16, eq. 18, eq. 21, eq. 22) applies while the actor-critic is in
  // control; the filter's checks while a controller with a Lyapunov filter is.
  const bool filtered = active_->lyapunov_filter() != nullptr;
  cr_.monitor_flags =
      monitor_->Update(k_, q_, out_, exact_check_ && active_ == loop_.primary_, filtered);
  // The filter's proof assumes unscaled speeds: a slider, reduced or safeguard mode is outside.
  if (filtered) cr_.monitor_flags |= monitor_->UpdateSpeedScaling(k_, speed_scaling_);
  cr_.lyapunov_delta = monitor_->last_delta_v();
  cr_.residual_m = monitor_->last_residual_m();
  const lyapunov::OnlineLyapunovSample& lc = monitor_->last_lyapunov();
  cr_.lc_flags = lc.flags;  // kLcEvaluated and the outcome bits, kLcGap, or 0
  if (lc.flags & lyapunov::kLcEvaluated) {
    cr_.lc_delta = lc.dL;
    cr_.lc_bound21 = lc.bound21;
  }
}

// The monitor tripped: hand over to the fallback when there is one not yet in control, else
// end the run. False when the run ends.
bool ControlLoop::Session::OnMonitorTrip() {
  if (options_.monitor.action == MonitorAction::kFallback && loop_.fallback_ &&
      active_ != loop_.fallback_) {
    return SwitchToFallback();
  }
  sum_.fallback_flags = cr_.monitor_flags;
  End(EndReason::kMonitorStop, std::string("runtime monitor: ") + monitor_->trip_reason() +
                                   " at step " + std::to_string(k_) + " [" +
                                   MonitorFlagNames(cr_.monitor_flags & kMonitorTripMask) + "]");
  return false;
}

// The fallback takes over at step k and computes this cycle's command; the monitor restarts
// with a grace period. False when the run ends.
bool ControlLoop::Session::SwitchToFallback() {
  controller::KinematicController* fallback = loop_.fallback_;
  sum_.fallback_engaged = true;
  sum_.fallback_step = k_;
  sum_.fallback_reason = monitor_->trip_reason();
  sum_.fallback_flags = cr_.monitor_flags;
  sum_.faults.push_back("monitor: " + sum_.fallback_reason + " at step " + std::to_string(k_) +
                        " [" + MonitorFlagNames(cr_.monitor_flags & kMonitorTripMask) +
                        "]; switched from " + std::string(active_->name()) + " to " +
                        std::string(fallback->name()));
  active_ = fallback;
  sum_.active_controller = std::string(fallback->name());
  monitor_->Reset(grace_steps_);
  const controller::StepStatus status = StepActive();
  if (status != controller::StepStatus::kOk) {
    End(EndReason::kNonFiniteCommand, "fallback controller step " + std::to_string(k_) + ": " +
                                          std::string(controller::ToString(status)));
    return false;
  }
  monitor_->Update(k_, q_, out_, /*exact=*/false);
  return true;
}

// Wire guard: whatever the controller's limit mode, nothing beyond the joint speed limits and
// nothing non-finite is formatted. False when the run ends.
bool ControlLoop::Session::GuardCommand() {
  if (braking_) {
    // A restart from rest: a stopj every cycle until the arm is at rest (the same stop again,
    // and an answer to the package for a robot on a simulated clock).
    u_.fill(0.0);
    if (!ur_io::script::FormatStopj(options_.speedj_accel_rad_s2, &line_, &why_)) {
      End(EndReason::kNonFiniteCommand, why_);
      return false;
    }
    return true;
  }
  bool finite = true;
  for (int i = 0; i < 6; ++i) {
    u_[i] = out_.u[i];
    if (!std::isfinite(u_[i])) finite = false;
    if (std::abs(u_[i]) > qd_max_[i]) {
      u_[i] = std::copysign(qd_max_[i], u_[i]);
      cr_.guard_clamped = true;
    }
  }
  if (!finite) {
    End(EndReason::kNonFiniteCommand, "command is not finite at step " + std::to_string(k_));
    return false;
  }
  if (!ur_io::script::FormatSpeedj(u_, options_.speedj_accel_rad_s2, speedj_t_, &qd_max_, &line_,
                                   &why_)) {
    End(EndReason::kNonFiniteCommand, why_);
    return false;
  }
  return true;
}

// The speedj line on the script port (nothing in a dry run). False when the run ends.
bool ControlLoop::Session::Send() {
  if (options_.dry_run) return true;
  ur_io::net::IoStatus io = ur_io::net::SendAll(script_, line_.view(), T_, &why_);
  if (io != ur_io::net::IoStatus::kOk) {
    End(io == ur_io::net::IoStatus::kClosed ? EndReason::kDisconnected : EndReason::kSendFailed,
        "script port: " + why_);
    return false;
  }
  // The secondary interface streams robot state we do not use: keep its buffer empty.
  if (ur_io::net::Drain(script_, &why_) == ur_io::net::IoStatus::kClosed) {
    End(EndReason::kDisconnected, "script connection closed by the controller");
    return false;
  }
  if (braking_) return true;  // a stopj: not a speedj the streak counts
  cr_.sent = true;
  ++sum_.commands_sent;
  send_streak_ = last_sent_ts_ >= 0.0 && ts_ - last_sent_ts_ < 1.5 * T_ ? send_streak_ + 1 : 1;
  last_sent_ts_ = ts_;
  return true;
}

// Before the controller's step: a restart from rest that is due (the arm braked to rest: the
// controller and the monitor continue from rest), or one to start because the last speedj may
// have run out in the gap before this package. False when the run ends (never, today).
bool ControlLoop::Session::CheckSchedule() {
  braking_ = false;
  if (options_.dry_run || !active_->lyapunov_filter()) return true;
  if (braking_until_ >= 0) {
    if (k_ < braking_until_) {
      braking_ = true;
      return true;
    }
    braking_until_ = -1;
    active_->ForgetMotion();
    monitor_->RestartFromRest(k_);
    return true;
  }
  // The speedj written for the package at last_sent_ts_ runs for t from the tick that starts
  // it, at least one period after that package; the command for this package starts one period
  // after it. A gap of t or more may leave the arm decelerating by itself in between.
  if (last_sent_ts_ >= 0.0 && ts_ - last_sent_ts_ > speedj_t_ - 0.5 * T_) StartRestart();
  return true;
}

// Brake now (stopj at speedj's a: the arm at rest within max|u|/a) until the arm is at rest,
// and mark the cycles through the rest off the schedule.
void ControlLoop::Session::StartRestart() {
  double v = 0.0;
  for (double x : u_) v = std::max(v, std::abs(x));
  const int brake_periods = static_cast<int>(std::ceil(v / (options_.speedj_accel_rad_s2 * T_)));
  // The stop acts from the next tick; one period more for a stop that arrives late.
  braking_until_ = k_ + brake_periods + 3;
  monitor_->MarkOffSchedule(braking_until_);
  if (sum_.restarts++ == 0) sum_.first_restart_step = k_;
  braking_ = true;
}

// A command older than the deadline since the robot stamped its package may start a tick late:
// the periods it acts in (d periods on, and the next one, whose ramp starts from it) are off
// the schedule.
void ControlLoop::Session::MarkLateCommand(Clock::time_point t_sent) {
  if (!cr_.sent || !package_clock_.dated() || !options_.timing_check) return;
  const double age = package_clock_.Age(Seconds(t_sent.time_since_epoch()), ts_);
  cr_.command_age_ms = age * 1e3;
  sum_.command_age_max_ms = std::max(sum_.command_age_max_ms, cr_.command_age_ms);
  if (!(age > options_.deadline_fraction * T_)) return;
  cr_.off_schedule = true;
  ++sum_.off_schedule_commands;
  monitor_->MarkOffSchedule(k_ + active_->lookahead_periods() + 2);
}

// The cycle's timing and guard data and simulate's record of the step, while there is room
// (both were reserved for the whole run, so the tick does not allocate).
void ControlLoop::Session::Log() {
  const Clock::time_point t_sent = Clock::now();
  cr_.robot_time_s = ts_;
  cr_.latency_ms = Seconds(t_sent - t_recv_) * 1e3;
  cr_.period_ms = period_ms_;
  cr_.late = cr_.latency_ms > options_.deadline_fraction * T_ * 1e3;
  cr_.braking = braking_;
  MarkLateCommand(t_sent);
  cr_.skipped_packages = skipped_;
  cr_.fallback_active = active_ == loop_.fallback_ && loop_.fallback_ != nullptr;
  if (cr_.late) ++sum_.late_cycles;
  if (cr_.guard_clamped) ++sum_.guard_clamps;
  sum_.period_max_ms = std::max(sum_.period_max_ms, period_ms_);

  Vector6d u;
  for (int i = 0; i < 6; ++i) u[i] = u_[i];
  const controller::StepRecord r =
      controller::MakeStepRecord(k_ * T_, q_, u, out_.clamped || cr_.guard_clamped, x_d_, out_, T_,
                                 &sum_sq_, steps_->size() + 1);
  if (steps_->size() < steps_->capacity()) {
    steps_->push_back(r);
    cycles_->push_back(cr_);
  }
  ++sum_.cycles;
}

// Every exit path: stopj (none in a dry run, where nothing was sent).
void ControlLoop::Session::Stop() {
  if (options_.dry_run) {
    sum_.stop_sent = false;
    sum_.stop_detail = "dry run: no command was sent, so no stop is needed";
    return;
  }
  std::string err;
  if (!ur_io::script::FormatStopj(options_.stop_accel_rad_s2, &line_, &err)) {
    sum_.stop_detail = err;
    return;
  }
  SendStop(&err);
  if (sum_.stop_sent) {
    sum_.stop_detail += ": " + std::string(line_.view().substr(0, line_.view().size() - 1));
  }
}

// Writes the stopj line in line_. A write to a connection the peer has already closed still
// succeeds locally (the reset comes later), so a stop written there can be lost. After a
// connection fault (or a silent controller) the existing connection is not trusted: the stop
// also goes out on a fresh connection. Otherwise the existing one is used if it is still open.
void ControlLoop::Session::SendStop(std::string* err) {
  const bool connection_fault =
      sum_.end_reason == EndReason::kDisconnected || sum_.end_reason == EndReason::kSendFailed ||
      sum_.end_reason == EndReason::kProtocolError || sum_.end_reason == EndReason::kWatchdog;
  std::string first = "no script connection";
  bool alive = script_.valid();
  if (alive && ur_io::net::Drain(script_, err) != ur_io::net::IoStatus::kOk) {
    alive = false;
    first = "script connection closed by the controller";
  }
  bool on_existing = false;
  if (alive) {
    on_existing = ur_io::net::SendAll(script_, line_.view(), 0.1, err) == ur_io::net::IoStatus::kOk;
    if (!on_existing) first = *err;
  }
  if (on_existing && !connection_fault) {
    sum_.stop_sent = true;
    sum_.stop_detail = "stopj on the script connection";
    return;
  }
  if (on_existing) first = "after a connection fault the old connection is not trusted";
  script_.Close();
  if (ur_io::net::ConnectTcp(options_.host, options_.script_port, options_.connect_timeout_s,
                             &script_, err) &&
      ur_io::net::SendAll(script_, line_.view(), 0.5, err) == ur_io::net::IoStatus::kOk) {
    sum_.stop_sent = true;
    sum_.stop_detail = std::string(on_existing ? "stopj on the script connection and " : "") +
                       "stopj after reconnecting to the script port (" + first + ")";
  } else {
    sum_.stop_detail = "could not send stopj on a fresh connection: " + first +
                       "; reconnect: " + *err +
                       (on_existing ? " (it was written to the old connection)" : "");
    sum_.faults.push_back("stop: " + sum_.stop_detail);
  }
}

void ControlLoop::Session::Disconnect() {
  if (rtde_client_.connected()) {
    std::string ignored;
    rtde_client_.Pause(&ignored);
    rtde_client_.Close();
  }
  script_.Close();
}

// The summary: the exact check's counters and the cycle latency statistics.
LoopSummary ControlLoop::Session::Finish() {
  if (const lyapunov::OnlineLyapunovCounts* c = monitor_->lyapunov_counts()) {
    sum_.lyapunov_counts = *c;
  }
  sum_.filter_counts = monitor_->filter_counts();
  std::vector<double> lat;
  lat.reserve(cycles_->size());
  for (const CycleRecord& c : *cycles_) lat.push_back(c.latency_ms);
  sum_.latency_p50_ms = Percentile(lat, 50.0);
  sum_.latency_p99_ms = Percentile(lat, 99.0);
  sum_.latency_max_ms = lat.empty() ? 0.0 : *std::max_element(lat.begin(), lat.end());
  return std::move(sum_);
}

LoopSummary ControlLoop::Run(const std::atomic<bool>* interrupt,
                             std::vector<controller::StepRecord>* steps,
                             std::vector<CycleRecord>* cycles) {
  Session s(*this, steps, cycles);
  s.Connect();
  s.StartCycles();
  while (!s.ended()) {
    if (interrupt && interrupt->load()) {
      s.End(EndReason::kInterrupted, "interrupted by a signal (Ctrl-C / SIGTERM)");
      break;
    }
    const Session::Received r = s.ReceiveFreshState();
    if (r == Session::Received::kStale) continue;
    if (r == Session::Received::kEnded) break;
    if (!s.CheckSchedule() || !s.Tick() || !s.GuardCommand() || !s.Send()) break;
    s.Log();
  }
  s.Stop();  // on every exit path
  s.Disconnect();
  return s.Finish();
}

}  // namespace lyapac::robot
