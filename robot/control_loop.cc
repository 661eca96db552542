#include "robot/control_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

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

// The output recipe the loop reads.
const std::vector<std::string>& OutputFields() {
  static const std::vector<std::string> f = {"timestamp",   "actual_q",           "robot_mode",
                                             "safety_mode", "safety_status_bits", "runtime_state"};
  return f;
}

constexpr std::size_t kMaxRobotMessages = 200;

}  // namespace

std::string_view ToString(EndReason r) {
  switch (r) {
    case EndReason::kCompleted:
      return "completed";
    case EndReason::kInterrupted:
      return "interrupted";
    case EndReason::kConnectFailed:
      return "connect_failed";
    case EndReason::kRobotNotReady:
      return "robot_not_ready";
    case EndReason::kDisconnected:
      return "disconnected";
    case EndReason::kWatchdog:
      return "watchdog";
    case EndReason::kProtectiveStop:
      return "protective_stop";
    case EndReason::kSafetyStop:
      return "safety_stop";
    case EndReason::kNonFiniteState:
      return "non_finite_state";
    case EndReason::kNonFiniteCommand:
      return "non_finite_command";
    case EndReason::kMonitorStop:
      return "monitor_stop";
    case EndReason::kProtocolError:
      return "protocol_error";
    case EndReason::kSendFailed:
      return "send_failed";
  }
  return "unknown";
}

EndReason EndReasonFromString(std::string_view name) {
  for (int i = 0; i <= static_cast<int>(EndReason::kSendFailed); ++i) {
    if (ToString(static_cast<EndReason>(i)) == name) return static_cast<EndReason>(i);
  }
  throw std::invalid_argument("end reason: unknown name '" + std::string(name) + "'");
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
  if (!(watchdog_periods >= 1.0) || watchdog_periods > 1000.0) {
    return Fail(why, "watchdog_periods: expected 1..1000, got " + std::to_string(watchdog_periods));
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

std::string LoopSummary::BriefReport() const {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(3);
  os << "run ended: " << ToString(end_reason) << " — " << message << "\n";
  os << "  cycles " << cycles << ", commands sent " << commands_sent << ", late " << late_cycles
     << ", skipped packages " << skipped_packages << ", stale packages " << stale_packages << "\n";
  os << "  cycle latency p50 " << latency_p50_ms << " ms, p99 " << latency_p99_ms << " ms, max "
     << latency_max_ms << " ms (T = " << sample_time_s * 1e3 << " ms)\n";
  os << "  controller " << active_controller;
  if (fallback_engaged)
    os << " (fallback engaged at step " << fallback_step << ": " << fallback_reason << ")";
  if (lyapunov_check) {
    const lyapunov::OnlineLyapunovCounts& c = lyapunov_counts;
    os << "\n  exact Lyapunov check (eq. 16/18, 21, 22): " << c.evaluated << " cycles evaluated, "
       << "dL_c >= 0 outside the UUB set " << c.not_decreasing_outside_uub << ", (21) violated "
       << c.bound21_violated << ", worst dL_c - (21) " << c.worst_margin << " at step "
       << c.worst_margin_step;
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

ControlLoop::ControlLoop(const ur10::Ur10Model& model, const controller::Trajectory& reference,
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

LoopSummary ControlLoop::Run(const std::atomic<bool>* interrupt,
                             std::vector<controller::StepRecord>* steps,
                             std::vector<CycleRecord>* cycles) {
  const double T = 1.0 / options_.rate_hz;
  const int num_steps = controller::NumSteps(options_.duration_s, T);
  LoopSummary sum;
  sum.sample_time_s = T;
  sum.active_controller = std::string(primary_->name());
  steps->clear();
  cycles->clear();
  steps->reserve(static_cast<std::size_t>(num_steps) + 1);
  cycles->reserve(static_cast<std::size_t>(num_steps) + 1);
  bool ended = false;
  auto end = [&](EndReason r, std::string message) {
    if (ended) return;
    ended = true;
    sum.end_reason = r;
    sum.message = std::move(message);
    if (r != EndReason::kCompleted && r != EndReason::kInterrupted) {
      sum.faults.push_back(std::string(ToString(r)) + ": " + sum.message);
    }
  };

  ur_io::rtde::RtdeClient::Options ro;
  ro.connect_timeout_s = options_.connect_timeout_s;
  ro.send_timeout_s = std::max(T, 0.05);
  ur_io::rtde::RtdeClient rtde_client(ro);
  ur_io::net::Socket script;
  ur_io::rtde::Recipe recipe;
  std::string why;
  std::array<double, 6> qd_max;
  for (int i = 0; i < 6; ++i) qd_max[i] = model_.qd_max_rad_s[i];

  // ---- connect and hand-shake ----
  bool connected = rtde_client.Connect(options_.host, options_.rtde_port, &why) &&
                   rtde_client.NegotiateProtocol(&why) &&
                   rtde_client.GetControllerVersion(&sum.controller_version, &why);
  if (connected && options_.rate_hz > 125.0 && sum.controller_version.major < 5) {
    connected = Fail(&why, "controller version " + std::to_string(sum.controller_version.major) +
                               "." + std::to_string(sum.controller_version.minor) +
                               " (CB3) streams at most 125 Hz, --rate asked for " +
                               std::to_string(options_.rate_hz));
  }
  connected =
      connected && rtde_client.SetupOutputs(OutputFields(), options_.rate_hz, &recipe, &why);
  if (connected && !options_.dry_run) {
    connected = ur_io::net::ConnectTcp(options_.host, options_.script_port,
                                       options_.connect_timeout_s, &script, &why);
    if (!connected) why = "script port: " + why;
  }
  connected = connected && rtde_client.Start(&why);
  sum.protocol = rtde_client.protocol();
  if (!connected) end(EndReason::kConnectFailed, why);

  const int i_time = recipe.IndexOf("timestamp");
  const int i_q = recipe.IndexOf("actual_q");
  const int i_robot = recipe.IndexOf("robot_mode");
  const int i_safety = recipe.IndexOf("safety_mode");

  // ---- the loop ----
  RuntimeMonitor monitor(options_.monitor);
  const bool exact_check = options_.monitor.constants.has_value() && primary_ac_ != nullptr;
  sum.lyapunov_check = exact_check;
  const int grace_steps = static_cast<int>(std::ceil(2.0 * model_.qd_max_rad_s.maxCoeff() /
                                                     options_.speedj_accel_rad_s2 / T)) +
                          1;
  controller::KinematicController* active = primary_;
  controller::StepOutput out;
  ur_io::rtde::DataPackage pkg;
  pkg.values.reserve(OutputFields().size());
  ur_io::script::Line line;
  const double speedj_t = options_.speedj_time_periods * T;
  const double watchdog_s = options_.watchdog_periods * T;
  const int stale_limit = options_.stale_packages_limit;
  Clock::time_point last_fresh = Clock::now();
  double last_ts = -1.0, t0 = 0.0;
  bool have_first = false;
  int stale_run = 0;
  double sum_sq = 0.0;
  Vector6d q;

  while (!ended) {
    if (interrupt && interrupt->load()) {
      end(EndReason::kInterrupted, "interrupted by a signal (Ctrl-C / SIGTERM)");
      break;
    }
    const double allowance = have_first ? watchdog_s : options_.startup_timeout_s;
    const double left = allowance - Seconds(Clock::now() - last_fresh);
    int skipped = 0;
    ur_io::rtde::RtdeClient::Receive st =
        rtde_client.ReceiveLatest(std::max(left, 0.0), &pkg, &skipped, &why);
    const Clock::time_point t_recv = Clock::now();
    while (!rtde_client.text_messages().empty()) {
      const ur_io::rtde::TextMessage& m = rtde_client.text_messages().front();
      if (sum.robot_messages.size() < kMaxRobotMessages) {
        sum.robot_messages.push_back(std::string(ur_io::rtde::ToString(m.level)) + " " + m.source +
                                     ": " + m.message);
      }
      rtde_client.text_messages().pop_front();
    }
    if (st == ur_io::rtde::RtdeClient::Receive::kTimeout) {
      if (!have_first) {
        end(EndReason::kConnectFailed, "no data package within the start-up timeout of " +
                                           std::to_string(options_.startup_timeout_s) + " s");
      } else {
        end(EndReason::kWatchdog, "no fresh state for " +
                                      std::to_string(options_.watchdog_periods) + " periods (" +
                                      std::to_string(watchdog_s * 1e3) + " ms)");
      }
      break;
    }
    if (st == ur_io::rtde::RtdeClient::Receive::kClosed) {
      end(EndReason::kDisconnected, "RTDE connection closed by the controller");
      break;
    }
    if (st != ur_io::rtde::RtdeClient::Receive::kData) {
      end(EndReason::kProtocolError, why);
      break;
    }
    sum.skipped_packages += skipped;
    const double ts = std::get<double>(pkg.values[i_time]);
    if (!std::isfinite(ts)) {
      end(EndReason::kNonFiniteState, "timestamp is not finite");
      break;
    }
    if (have_first && !(ts > last_ts)) {
      // Coalesced packages count too: stale_run counts packages, i.e. robot periods.
      sum.stale_packages += 1 + skipped;
      stale_run += 1 + skipped;
      if (stale_run >= stale_limit) {
        end(EndReason::kWatchdog, "stale data: the timestamp did not advance for " +
                                      std::to_string(stale_run) + " packages");
        break;
      }
      continue;
    }
    stale_run = 0;
    const double period_ms = have_first ? Seconds(t_recv - last_fresh) * 1e3 : 0.0;
    last_fresh = t_recv;
    last_ts = ts;
    const auto robot_mode =
        static_cast<ur_io::rtde::RobotMode>(std::get<std::int32_t>(pkg.values[i_robot]));
    const auto safety_mode =
        static_cast<ur_io::rtde::SafetyMode>(std::get<std::int32_t>(pkg.values[i_safety]));
    if (safety_mode == ur_io::rtde::SafetyMode::kProtectiveStop) {
      end(EndReason::kProtectiveStop,
          "protective stop reported by the controller (safety_mode PROTECTIVE_STOP)");
      break;
    }
    if (safety_mode != ur_io::rtde::SafetyMode::kNormal ||
        robot_mode != ur_io::rtde::RobotMode::kRunning) {
      end(have_first ? EndReason::kSafetyStop : EndReason::kRobotNotReady,
          "robot_mode " + std::string(ur_io::rtde::ToString(robot_mode)) + ", safety_mode " +
              std::string(ur_io::rtde::ToString(safety_mode)) + " (expected RUNNING, NORMAL)");
      break;
    }
    const auto& qa = std::get<std::array<double, 6>>(pkg.values[i_q]);
    for (int i = 0; i < 6; ++i) q[i] = qa[i];
    if (!q.allFinite()) {
      end(EndReason::kNonFiniteState, "actual_q is not finite");
      break;
    }
    if (!have_first) {
      t0 = ts;
      have_first = true;
    }
    const int k = static_cast<int>(std::llround((ts - t0) / T));
    if (k >= num_steps) {
      end(EndReason::kCompleted,
          "duration of " + std::to_string(options_.duration_s) + " s reached");
      break;
    }
    const Vector3d x_d = reference_.Position(k * T);
    const Vector3d x_d_next = reference_.Position((k + 1) * T);
    controller::StepStatus status = active->Step(k, q, x_d, x_d_next, &out);
    if (status != controller::StepStatus::kOk) {
      end(EndReason::kNonFiniteCommand, "controller '" + std::string(active->name()) + "' step " +
                                            std::to_string(k) + ": " +
                                            std::string(controller::ToString(status)));
      break;
    }
    CycleRecord cr;
    // The exact check (eq. 16, eq. 18, eq. 21, eq. 22) applies while the actor-critic is in
    // control.
    cr.monitor_flags = monitor.Update(k, q, out, exact_check && active == primary_);
    cr.lyapunov_delta = monitor.last_delta_v();
    cr.residual_m = monitor.last_residual_m();
    const lyapunov::OnlineLyapunovSample& lc = monitor.last_lyapunov();
    cr.lc_flags = lc.flags;  // kLcEvaluated and the outcome bits, kLcGap, or 0
    if (lc.flags & lyapunov::kLcEvaluated) {
      cr.lc_delta = lc.dL;
      cr.lc_bound21 = lc.bound21;
    }
    // In a dry run the commands are not executed, so the monitor's checks say nothing about
    // the controller: they are logged, never acted on.
    if ((cr.monitor_flags & kMonitorTripMask) && !options_.dry_run &&
        options_.monitor.action != MonitorAction::kOff) {
      if (options_.monitor.action == MonitorAction::kFallback && fallback_ && active != fallback_) {
        sum.fallback_engaged = true;
        sum.fallback_step = k;
        sum.fallback_reason = monitor.trip_reason();
        sum.fallback_flags = cr.monitor_flags;
        sum.faults.push_back("monitor: " + sum.fallback_reason + " at step " + std::to_string(k) +
                             " [" + MonitorFlagNames(cr.monitor_flags & kMonitorTripMask) +
                             "]; switched from " + std::string(active->name()) + " to " +
                             std::string(fallback_->name()));
        active = fallback_;
        sum.active_controller = std::string(fallback_->name());
        // Grace: the time speedj's ramp needs to reverse the fastest joint (2 qd_max / a),
        // plus one step; the fallback cannot reduce V before the arm has braked.
        monitor.Reset(grace_steps);
        status = active->Step(k, q, x_d, x_d_next, &out);
        if (status != controller::StepStatus::kOk) {
          end(EndReason::kNonFiniteCommand, "fallback controller step " + std::to_string(k) + ": " +
                                                std::string(controller::ToString(status)));
          break;
        }
        monitor.Update(k, q, out, /*exact=*/false);
      } else {
        sum.fallback_flags = cr.monitor_flags;
        end(EndReason::kMonitorStop, std::string("runtime monitor: ") + monitor.trip_reason() +
                                         " at step " + std::to_string(k) + " [" +
                                         MonitorFlagNames(cr.monitor_flags & kMonitorTripMask) +
                                         "]");
        break;
      }
    }
    if (cr.monitor_flags) ++sum.monitor_flagged_cycles;
    // Wire guard: whatever the controller's limit mode, nothing beyond the joint speed limits
    // and nothing non-finite is formatted.
    std::array<double, 6> u;
    bool finite = true;
    for (int i = 0; i < 6; ++i) {
      u[i] = out.u[i];
      if (!std::isfinite(u[i])) finite = false;
      if (std::abs(u[i]) > qd_max[i]) {
        u[i] = std::copysign(qd_max[i], u[i]);
        cr.guard_clamped = true;
      }
    }
    if (!finite) {
      end(EndReason::kNonFiniteCommand, "command is not finite at step " + std::to_string(k));
      break;
    }
    if (!ur_io::script::FormatSpeedj(u, options_.speedj_accel_rad_s2, speedj_t, &qd_max, &line,
                                     &why)) {
      end(EndReason::kNonFiniteCommand, why);
      break;
    }
    if (!options_.dry_run) {
      ur_io::net::IoStatus io = ur_io::net::SendAll(script, line.view(), T, &why);
      if (io != ur_io::net::IoStatus::kOk) {
        end(io == ur_io::net::IoStatus::kClosed ? EndReason::kDisconnected : EndReason::kSendFailed,
            "script port: " + why);
        break;
      }
      // The secondary interface streams robot state we do not use: keep its buffer empty.
      if (ur_io::net::Drain(script, &why) == ur_io::net::IoStatus::kClosed) {
        end(EndReason::kDisconnected, "script connection closed by the controller");
        break;
      }
      cr.sent = true;
      ++sum.commands_sent;
    }
    const Clock::time_point t_sent = Clock::now();
    cr.robot_time_s = ts;
    cr.latency_ms = Seconds(t_sent - t_recv) * 1e3;
    cr.period_ms = period_ms;
    cr.late = cr.latency_ms > options_.deadline_fraction * T * 1e3;
    cr.skipped_packages = skipped;
    cr.fallback_active = active == fallback_ && fallback_ != nullptr;
    if (cr.late) ++sum.late_cycles;
    if (cr.guard_clamped) ++sum.guard_clamps;
    sum.period_max_ms = std::max(sum.period_max_ms, period_ms);

    controller::StepRecord r;
    r.t = k * T;
    r.q = q;
    for (int i = 0; i < 6; ++i) r.u[i] = u[i];
    r.u_d = out.u_d;
    r.x = out.x;
    r.x_d = x_d;
    r.e = out.e;
    r.e_norm = out.e.norm();
    sum_sq += r.e_norm * r.e_norm;
    r.running_rms = std::sqrt(sum_sq / static_cast<double>(steps->size() + 1));
    r.actor_norm = out.actor_norm;
    r.critic_norm = out.critic_norm;
    r.psi = out.psi;
    r.clamped = out.clamped || cr.guard_clamped;
    r.limited_joints = out.limited_joints;
    r.critic_flags = out.critic_flags;
    r.status = out.status;
    r.G_minus_Gd_norm = (out.G - T * out.J * out.u_d).norm();
    r.delta_ec_norm = out.delta_ec.norm();
    if (steps->size() < steps->capacity()) {
      steps->push_back(r);
      cycles->push_back(cr);
    }
    ++sum.cycles;
  }
  if (const lyapunov::OnlineLyapunovCounts* c = monitor.lyapunov_counts()) sum.lyapunov_counts = *c;

  // ---- every exit path: stop the arm, then disconnect ----
  if (options_.dry_run) {
    sum.stop_sent = false;
    sum.stop_detail = "dry run: no command was sent, so no stop is needed";
  } else {
    std::string err;
    if (!ur_io::script::FormatStopj(options_.stop_accel_rad_s2, &line, &err)) {
      sum.stop_detail = err;
    } else {
      // A write to a connection the peer has already closed still succeeds locally (the
      // reset comes later), so a stop written there can be lost. After a connection fault
      // (or a silent controller) the existing connection is not trusted: the stop also goes
      // out on a fresh connection. Otherwise the existing one is used if it is still open.
      const bool connection_fault =
          sum.end_reason == EndReason::kDisconnected || sum.end_reason == EndReason::kSendFailed ||
          sum.end_reason == EndReason::kProtocolError || sum.end_reason == EndReason::kWatchdog;
      std::string first = "no script connection";
      bool alive = script.valid();
      if (alive && ur_io::net::Drain(script, &err) != ur_io::net::IoStatus::kOk) {
        alive = false;
        first = "script connection closed by the controller";
      }
      bool on_existing = false;
      if (alive) {
        on_existing =
            ur_io::net::SendAll(script, line.view(), 0.1, &err) == ur_io::net::IoStatus::kOk;
        if (!on_existing) first = err;
      }
      if (on_existing && !connection_fault) {
        sum.stop_sent = true;
        sum.stop_detail = "stopj on the script connection";
      } else {
        if (on_existing) first = "after a connection fault the old connection is not trusted";
        script.Close();
        if (ur_io::net::ConnectTcp(options_.host, options_.script_port, options_.connect_timeout_s,
                                   &script, &err) &&
            ur_io::net::SendAll(script, line.view(), 0.5, &err) == ur_io::net::IoStatus::kOk) {
          sum.stop_sent = true;
          sum.stop_detail = std::string(on_existing ? "stopj on the script connection and " : "") +
                            "stopj after reconnecting to the script port (" + first + ")";
        } else {
          sum.stop_detail = "could not send stopj on a fresh connection: " + first +
                            "; reconnect: " + err +
                            (on_existing ? " (it was written to the old connection)" : "");
          sum.faults.push_back("stop: " + sum.stop_detail);
        }
      }
      if (sum.stop_sent) {
        sum.stop_detail += ": " + std::string(line.view().substr(0, line.view().size() - 1));
      }
    }
  }
  if (rtde_client.connected()) {
    std::string ignored;
    rtde_client.Pause(&ignored);
    rtde_client.Close();
  }
  script.Close();

  std::vector<double> lat;
  lat.reserve(cycles->size());
  for (const CycleRecord& c : *cycles) lat.push_back(c.latency_ms);
  sum.latency_p50_ms = Percentile(lat, 50.0);
  sum.latency_p99_ms = Percentile(lat, 99.0);
  sum.latency_max_ms = lat.empty() ? 0.0 : *std::max_element(lat.begin(), lat.end());
  return sum;
}

}  // namespace lyapac::robot
