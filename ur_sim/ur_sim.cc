#include "ur_sim/ur_sim.h"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <span>
#include <stdexcept>

#include "ur/calibration.h"
#include "ur/kinematics.h"
#include "ur_sim/detail/clock.h"
#include "ur_sim/detail/dashboard_server.h"
#include "ur_sim/detail/fault_injector.h"
#include "ur_sim/detail/plant.h"
#include "ur_sim/detail/primary_server.h"
#include "ur_sim/detail/rtde_server.h"
#include "ur_sim/detail/script_server.h"

namespace lyapac::ur_sim {

namespace {

using detail::SteadyClock;

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

// The calibration: applicable to the model and a DH chain (the primary interface serves it).
bool CalibrationIsValid(const UrSim::Options& o, std::string* why) {
  if (!o.calibration) return true;
  ur::UrModel m;
  try {
    m = SimModel(o);
  } catch (const std::invalid_argument& e) {
    return Fail(why, std::string("ur-sim calibration: ") + e.what());
  }
  std::array<ur::DhJoint, 6> dh;
  return CalibrationDh(m, &dh, why);
}

// Joint i's DH values from its origin O_i = Tx(a) Rx(alpha) Tz(d) Rz(theta) (a, alpha of the
// previous joint); false with *why when the origin is not of this form.
bool DhOfOrigin(int i, const ur::JointOrigin& o, double* a, double* alpha, double* d, double* theta,
                std::string* why) {
  constexpr double kTol = 1e-9;  // [m] and [rad]: far below a calibration, far above rounding
  const Matrix3d R = ur::RotationFromRpy(o.rpy_rad);
  // Rx(alpha) Rz(theta) = [[c, -s, 0], [ca s, ca c, -sa], [sa s, sa c, ca]].
  *alpha = std::atan2(-R(1, 2), R(2, 2));
  *theta = std::atan2(-R(0, 1), R(0, 0));
  const Matrix3d back = Eigen::AngleAxisd(*alpha, Vector3d::UnitX()).toRotationMatrix() *
                        Eigen::AngleAxisd(*theta, Vector3d::UnitZ()).toRotationMatrix();
  const double sa = std::sin(*alpha), ca = std::cos(*alpha);
  *a = o.xyz_m[0];
  *d = -sa * o.xyz_m[1] + ca * o.xyz_m[2];
  const double off_axis = std::abs(ca * o.xyz_m[1] + sa * o.xyz_m[2]);
  const double rot_err = (back - R).cwiseAbs().maxCoeff();
  const std::string joint(ur::CalibrationJointNames()[i]);
  if (rot_err > kTol || off_axis > kTol ||
      (i == 0 && (std::abs(*a) > kTol || std::abs(*alpha) > kTol))) {
    return Fail(why, "ur-sim calibration kinematics." + joint +
                         ": expected a DH origin Tx(a) Rx(alpha) Tz(d) Rz(theta) (the controller "
                         "serves a DH table), got a rotation residual " +
                         std::to_string(rot_err) + " rad and an offset of " +
                         std::to_string(off_axis) +
                         " m off the DH form (a corrected ur_calibration file?)");
  }
  return true;
}

}  // namespace

ur::UrModel SimModel(const UrSim::Options& options) {
  ur::UrModel m = ur::MakeModel(options.model);
  if (options.calibration) m = ur::ApplyCalibration(m, *options.calibration);
  return m;
}

bool CalibrationDh(const ur::UrModel& model, std::array<ur::DhJoint, 6>* dh, std::string* why) {
  if (!model.calibration) {
    *dh = model.dh;
    return true;
  }
  std::array<double, 7> a{}, alpha{};  // a[i], alpha[i]: of joint i-1 (a[0] = alpha[0] = 0)
  for (int i = 0; i < 6; ++i) {
    double theta = 0.0, d = 0.0;
    if (!DhOfOrigin(i, model.calibration->joints[i], &a[i], &alpha[i], &d, &theta, why)) {
      return false;
    }
    (*dh)[i].d_m = d;
    (*dh)[i].theta_offset_rad = theta;
    if (i > 0) {
      (*dh)[i - 1].a_m = a[i];
      (*dh)[i - 1].alpha_rad = alpha[i];
    }
  }
  (*dh)[5].a_m = 0.0;
  (*dh)[5].alpha_rad = 0.0;
  // The DH table reproduces the chain (same flange pose over the check configurations).
  ur::UrModel as_dh = model;
  as_dh.calibration.reset();
  as_dh.dh = *dh;
  const double dev = ur::CalibrationDeviation(as_dh, model);
  if (!(dev <= 1e-9)) {
    return Fail(why, "ur-sim calibration: its DH table is " + std::to_string(dev) +
                         " m from the chain, expected <= 1e-9 m");
  }
  return true;
}

ur_io::rtde::ControllerVersion SimControllerVersion(double rate_hz) {
  if (rate_hz > 125.0) return ur_io::rtde::ControllerVersion{5, 11, 1, 108318};
  return ur_io::rtde::ControllerVersion{3, 15, 7, 106331};
}

ur_io::rtde::ControllerVersion SimControllerVersion(const UrSim::Options& options) {
  const ur_io::rtde::ControllerVersion& v = options.software_version;
  if (v.major == 0 && v.minor == 0 && v.bugfix == 0 && v.build == 0) {
    return SimControllerVersion(options.rate_hz);
  }
  return v;
}

bool UrSim::Options::IsValid(std::string* why) const {
  if (rate_hz != 125.0 && rate_hz != 500.0) {
    return Fail(why, "ur-sim rate: expected 125 or 500 Hz, got " + std::to_string(rate_hz));
  }
  std::string aw;
  if (!actuator.IsValid(&aw)) return Fail(why, "ur-sim --actuator: " + aw);
  if (actuator.speed_scaling != 1.0) {
    return Fail(why, "ur-sim --actuator: speed_scaling is the speed slider here (--speed-slider)");
  }
  const ur_io::rtde::ControllerVersion& v = software_version;
  bool version_set = v.major != 0 || v.minor != 0 || v.bugfix != 0 || v.build != 0;
  if (version_set && (v.major == 3) != (rate_hz == 125.0)) {
    return Fail(why,
                "ur-sim software_version: expected major 3 at 125 Hz and 5 or more at "
                "500 Hz, got " +
                    std::to_string(v.major) + " at " + std::to_string(rate_hz) + " Hz");
  }
  if (version_set && v.major != 3 && v.major < 5) {
    return Fail(
        why, "ur-sim software_version: expected major 3 or >= 5, got " + std::to_string(v.major));
  }
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(q0[i]))
      return Fail(why, "ur-sim q0[" + std::to_string(i) + "]: expected a finite angle");
  }
  ur::UrModel m = ur::MakeModel(model);
  for (int i = 0; i < 6; ++i) {
    if (q0[i] < m.q_min_rad[i] || q0[i] > m.q_max_rad[i]) {
      return Fail(why, "ur-sim q0[" + std::to_string(i) + "]: expected within the joint limits [" +
                           std::to_string(m.q_min_rad[i]) + ", " + std::to_string(m.q_max_rad[i]) +
                           "], got " + std::to_string(q0[i]));
    }
  }
  if (max_clients_per_port < 1 || max_clients_per_port > 256) {
    return Fail(why, "ur-sim max_clients_per_port: expected 1..256, got " +
                         std::to_string(max_clients_per_port));
  }
  if (!(speed_slider >= 0.0 && speed_slider <= 1.0)) {
    return Fail(why, "ur-sim speed_slider: expected a fraction in [0, 1], got " +
                         std::to_string(speed_slider));
  }
  if (!(unlock_delay_s >= 0.0)) return Fail(why, "ur-sim unlock_delay_s: expected >= 0");
  if (!(lockstep_timeout_s > 0.0) || lockstep_timeout_s > 60.0) {
    return Fail(why, "ur-sim lockstep_timeout_s: expected 0 < s <= 60");
  }
  // On the simulated clock faults are timed in robot time; the ones about wall time (a held
  // stream, stale data, a dropped connection) need the wall clock. A lost package is a tick
  // with nothing to answer, followed on the wall clock: a gap of N periods in robot time.
  for (const Fault& f : faults) {
    if (lockstep && f.kind != FaultKind::kProtectiveStop && f.kind != FaultKind::kProgramStop &&
        f.kind != FaultKind::kSlider && f.kind != FaultKind::kReduced &&
        f.kind != FaultKind::kLose) {
      return Fail(why, "ur-sim lockstep: fault '" + ToString(f) +
                           "' is timed on the wall clock; run it without lockstep (lockstep "
                           "takes protective-stop, program-stop, slider, reduced and lose)");
    }
  }
  if (!(protective_stop_decel_rad_s2 > 0.0)) {
    return Fail(why, "ur-sim protective_stop_decel_rad_s2: expected > 0");
  }
  if (!(speed_limit_tolerance_rad_s >= 0.0)) {
    return Fail(why, "ur-sim speed_limit_tolerance_rad_s: expected >= 0");
  }
  if (!(max_runtime_s >= 0.0)) return Fail(why, "ur-sim max_runtime_s: expected >= 0");
  if (realtime_priority < 0 || realtime_priority > 99) {
    return Fail(why, "ur-sim realtime_priority: expected 0..99");
  }
  for (const Fault& f : faults) {
    if (!(f.at_s >= 0.0)) return Fail(why, "ur-sim fault " + ToString(f) + ": time expected >= 0");
  }
  return CalibrationIsValid(*this, why);
}

// ---------------------------------------------------------------------------------------

// The simulator's parts and its event loop: one thread serves every socket and the control
// ticks. The parts share the clock; see each part's header for what it owns.
struct UrSim::Impl {
  explicit Impl(const Options& o)
      : clock(o),
        plant(&clock),
        rtde(&clock, &plant),
        script(&clock, &plant, &rtde),
        dashboard(&clock, &plant),
        primary(&clock),
        servers{&rtde, &script, &dashboard, &primary},
        faults(&clock, &plant, &rtde, servers) {
    plant.set_speed_fraction(o.speed_slider);
    plant.set_protective_stop_listener([this](const std::string& reason) {
      rtde.Broadcast(ur_io::rtde::MessageLevel::kError, "SafetySystem",
                     "Protective stop: " + reason);
    });
  }

  detail::SimClock clock;
  detail::Plant plant;
  detail::RtdeServer rtde;
  detail::ScriptServer script;
  detail::DashboardServer dashboard;
  detail::PrimaryServer primary;
  // In poll order.
  static constexpr std::size_t kServers = 4;
  const std::array<detail::Server*, kServers> servers;
  detail::FaultInjector faults;
  int wake_fd = -1;  // eventfd: UrSim::Stop wakes the loop through it

  // ---- the control tick ----
  void Tick(bool publish) {
    plant.Integrate();
    clock.Advance();
    SimState s = plant.Snapshot();
    clock.Locked([&](detail::Record& r) {
      r.published = s;
      ++r.stats.ticks;
    });
    // A program stopped or a slider moved at this tick shows in this tick's package (the
    // operator acted before the controller sampled its state).
    if (faults.Fire()) {
      s = plant.Snapshot();
      clock.Locked([&](detail::Record& r) { r.published = s; });
    }
    if (publish) Publish(faults.stale() ? faults.stale_state() : s);
  }

  void Publish(const SimState& s) {
    std::array<double, 6> pose, tcp_speed;
    plant.TcpPoseAndSpeed(s, &pose, &tcp_speed);
    bool lose = faults.TakeLoss();
    bool hold = faults.Holding();
    rtde.Publish(s, pose, tcp_speed, lose, hold);
    primary.Publish(s);
  }

  // Integrates and publishes every tick that is due. After a late wake-up (a host that is
  // not real-time) the ticks missed are caught up, each with its package: the real
  // controller sends one package every period, and the host's lateness is the simulator's
  // artefact, not the controller's, so it is counted (overrun_ticks) but never turns into
  // lost packages. A controller that is itself short of time sends only the newest package
  // (ur-interface.md §1.5); that is modelled by the `lose` fault, not by scheduling luck.
  void RunDueTicks(SteadyClock::time_point now, SteadyClock::duration period,
                   SteadyClock::time_point* next_tick) {
    long long due = 1 + (now - *next_tick) / period;
    for (long long k = 0; k < due; ++k) Tick(true);
    *next_tick += due * period;
    if (due > 1) {
      clock.Locked([due](detail::Record& r) {
        r.stats.overrun_ticks += static_cast<std::uint64_t>(due - 1);
        r.stats.late_wakeups += 1;
      });
    }
  }

  // ---- the event loop ----
  void SetRealtimePriority() {
    const Options& opt = clock.options();
    if (opt.realtime_priority <= 0) return;
    sched_param sp{};
    sp.sched_priority = std::min(opt.realtime_priority, ::sched_get_priority_max(SCHED_FIFO));
    int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
    clock.Log(rc == 0 ? "event SCHED_FIFO priority " + std::to_string(sp.sched_priority)
                      : "event warning: SCHED_FIFO refused (" + std::string(std::strerror(rc)) +
                            "); ticks run on the default scheduler");
  }

  // The wake-up descriptor, the listeners, then each server's connections; *counts: how many
  // connections of each server.
  void BuildPollSet(std::vector<pollfd>* fds, std::array<std::size_t, kServers>* counts) const {
    fds->clear();
    fds->push_back({wake_fd, POLLIN, 0});
    for (const detail::Server* s : servers) fds->push_back({s->listener_fd(), POLLIN, 0});
    for (std::size_t i = 0; i < servers.size(); ++i) (*counts)[i] = servers[i]->AppendPollFds(fds);
  }

  // Sleeps until the next tick, the end of a delay hold or socket activity, and serves it.
  void PollOnce(SteadyClock::time_point now, SteadyClock::time_point next_tick,
                std::vector<pollfd>* fds) {
    std::array<std::size_t, kServers> counts{};
    BuildPollSet(fds, &counts);
    SteadyClock::time_point wake = next_tick;
    if (faults.hold_until() && *faults.hold_until() < wake) wake = *faults.hold_until();
    auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(wake - now);
    timespec ts{static_cast<time_t>(left.count() / 1000000000),
                static_cast<long>(left.count() % 1000000000)};
    int r = ::ppoll(fds->data(), fds->size(), &ts, nullptr);
    if (r <= 0) {
      if (faults.HoldExpired()) faults.Fire();
      return;
    }
    Dispatch(*fds, counts);
  }

  void Dispatch(std::span<const pollfd> fds, const std::array<std::size_t, kServers>& counts) {
    if (fds[0].revents) {
      std::uint64_t v;
      [[maybe_unused]] ssize_t n = ::read(wake_fd, &v, sizeof(v));
    }
    bool pending = false;
    for (std::size_t i = 0; i < servers.size(); ++i) pending |= fds[1 + i].revents != 0;
    if (pending) {
      for (detail::Server* s : servers) s->AcceptPending();
    }
    std::size_t k = 1 + servers.size();
    for (std::size_t i = 0; i < servers.size(); ++i) {
      servers[i]->Serve(fds.subspan(k, counts[i]));
      k += counts[i];
    }
    for (detail::Server* s : servers) s->Reap();
  }

  void Run() {
    SetRealtimePriority();
    const Options& opt = clock.options();
    const SteadyClock::time_point started_at = SteadyClock::now();
    const auto period = std::chrono::duration_cast<SteadyClock::duration>(
        std::chrono::duration<double>(clock.dt()));
    SteadyClock::time_point next_tick = started_at + period;
    clock.Locked([this](detail::Record& r) { r.published = plant.Snapshot(); });
    std::vector<pollfd> fds;
    int lines_at_tick = 0;           // lockstep: script lines seen at the last tick
    std::uint64_t sent_at_tick = 0;  // lockstep: packages sent before the last tick
    SteadyClock::time_point last_tick = started_at;
    while (!clock.stop) {
      SteadyClock::time_point now = SteadyClock::now();
      if (opt.max_runtime_s > 0.0 &&
          std::chrono::duration<double>(now - started_at).count() > opt.max_runtime_s) {
        clock.Log("event max runtime reached");
        break;
      }
      if (opt.lockstep && clock.FaultTime() >= 0.0) {
        // Simulated clock: a tick per answered package (or per timeout without an answer).
        // A tick that sent no package (a recipe slower than the robot rate, no client) has
        // nothing to answer: the next one runs on the wall clock, as without lockstep.
        const auto [lines, sent] = clock.Locked([](detail::Record& r) {
          return std::make_pair(r.stats.script_lines, r.stats.packages_sent);
        });
        const auto timeout = std::chrono::duration_cast<SteadyClock::duration>(
            std::chrono::duration<double>(opt.lockstep_timeout_s));
        const SteadyClock::time_point due =
            sent == sent_at_tick ? last_tick + period : last_tick + timeout;
        if (lines != lines_at_tick || now >= due) {
          lines_at_tick = lines;
          sent_at_tick = sent;
          Tick(true);
          last_tick = now;
          continue;
        }
        PollOnce(now, due, &fds);
        continue;
      }
      if (now >= next_tick) {
        RunDueTicks(now, period, &next_tick);
        last_tick = now;
        continue;
      }
      PollOnce(now, next_tick, &fds);
    }
    for (detail::Server* s : servers) s->CloseConnections("simulator stopped");
    for (detail::Server* s : servers) s->Reap();
  }
};

// ---------------------------------------------------------------------------------------

UrSim::UrSim(Options options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

UrSim::~UrSim() { Stop(); }

bool UrSim::Start(std::string* why) {
  if (thread_.joinable()) return Fail(why, "ur-sim: already started");
  impl_ = std::make_unique<Impl>(options_);
  if (!impl_->rtde.Listen(options_.bind_address, options_.rtde_port, &rtde_port_, why) ||
      !impl_->script.Listen(options_.bind_address, options_.script_port, &script_port_, why) ||
      !impl_->dashboard.Listen(options_.bind_address, options_.dashboard_port, &dashboard_port_,
                               why) ||
      !impl_->primary.Listen(options_.bind_address, options_.primary_port, &primary_port_, why)) {
    impl_.reset();
    return false;
  }
  impl_->wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (impl_->wake_fd < 0) {
    impl_.reset();
    return Fail(why, std::string("ur-sim: eventfd: ") + std::strerror(errno));
  }
  impl_->clock.Log(
      "event ur-sim listening on " + options_.bind_address + ": rtde " +
      std::to_string(rtde_port_) + ", script " + std::to_string(script_port_) + ", dashboard " +
      std::to_string(dashboard_port_) + ", primary " + std::to_string(primary_port_) + ", model " +
      std::string(ToString(options_.model)) + ", " + std::to_string(options_.rate_hz) + " Hz");
  running_ = true;
  thread_ = std::thread([this] {
    impl_->Run();
    running_ = false;
  });
  return true;
}

void UrSim::Stop() {
  if (impl_) {
    impl_->clock.stop = true;
    std::uint64_t one = 1;
    [[maybe_unused]] ssize_t n = ::write(impl_->wake_fd, &one, sizeof(one));
  }
  Wait();
}

void UrSim::Wait() {
  if (thread_.joinable()) thread_.join();
  if (impl_) impl_->clock.FlushLog();  // the log's writer thread has written every line
  if (impl_ && impl_->wake_fd >= 0) {
    ::close(impl_->wake_fd);
    impl_->wake_fd = -1;
  }
}

std::vector<ScriptLogEntry> UrSim::script_log() const {
  if (!impl_) return {};
  return impl_->clock.Locked([](const detail::Record& r) { return r.script_log; });
}

SimState UrSim::state() const {
  if (!impl_) return {};
  return impl_->clock.Locked([](const detail::Record& r) { return r.published; });
}

SimStats UrSim::stats() const {
  if (!impl_) return {};
  return impl_->clock.Locked([](const detail::Record& r) { return r.stats; });
}

}  // namespace lyapac::ur_sim
