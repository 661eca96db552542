#include "ur_sim/detail/plant.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace lyapac::ur_sim::detail {

namespace {

using ur_io::rtde::RobotMode;
using ur_io::rtde::RuntimeState;
using ur_io::rtde::SafetyMode;

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

// Linear ramp of the leading axis from `from` to `to` at `a` over dt; returns the end speed
// and the exact displacement (ramp, then constant speed).
void Ramp(const Vector6d& from, const Vector6d& to, double a, double dt, Vector6d* end,
          Vector6d* displacement) {
  Vector6d delta = to - from;
  double lead = delta.cwiseAbs().maxCoeff();
  double tau = lead > 0.0 ? lead / a : 0.0;
  if (tau <= dt) {
    *end = to;
    *displacement = from * tau + 0.5 * delta * tau + to * (dt - tau);
  } else {
    *end = from + delta * (dt / tau);
    *displacement = 0.5 * (from + *end) * dt;
  }
}

Vector6d ToVec(const std::array<double, 6>& a) { return Eigen::Map<const Vector6d>(a.data()); }
std::array<double, 6> ToArr(const Vector6d& v) {
  std::array<double, 6> a;
  for (int i = 0; i < 6; ++i) a[i] = v[i];
  return a;
}

}  // namespace

Plant::Plant(SimClock* clock)
    : clock_(clock),
      model_(SimModel(clock->options())),
      data_(model_),
      actuator_(clock->options().actuator),
      rng_(clock->options().actuator_seed) {
  q_ = ToVec(clock->options().q0);
  qd_.setZero();
  qdd_.setZero();
  v_.setZero();
}

// ---- the script port ----

bool Plant::Execute(const ur_io::script::Command& cmd, std::string* why) {
  bool stop_cmd = cmd.kind == ur_io::script::CommandKind::kStopj ||
                  cmd.kind == ur_io::script::CommandKind::kStopl;
  if (!stop_cmd && robot_mode_ != RobotMode::kRunning) {
    return Fail(why, "robot is not running (robot_mode " +
                         std::string(ur_io::rtde::ToString(robot_mode_)) + ")");
  }
  if (!stop_cmd && !MotionAllowed()) {
    return Fail(why, "safety mode " + std::string(ur_io::rtde::ToString(safety_mode_)) +
                         ": motion refused");
  }
  return Apply(cmd, why);
}

bool Plant::Apply(const ur_io::script::Command& cmd, std::string* why) {
  if (cmd.kind != ur_io::script::CommandKind::kSpeedj) pending_.clear();  // superseded
  switch (cmd.kind) {
    case ur_io::script::CommandKind::kSpeedj:
      return ApplySpeedj(cmd, why);
    case ur_io::script::CommandKind::kStopj:
      if (motion_ != Motion::kProtectiveStop) {
        motion_ = Motion::kStopj;
        accel_ = cmd.a;
      }
      return true;
    case ur_io::script::CommandKind::kServoj:
      motion_ = Motion::kServoj;
      target_q_ = ToVec(cmd.vec);
      remaining_t_ = cmd.t;
      return true;
    case ur_io::script::CommandKind::kSpeedl:
      if (motion_ != Motion::kSpeedl) twist_ = TcpTwist();
      motion_ = Motion::kSpeedl;
      target_twist_ = ToVec(cmd.vec);
      accel_ = cmd.a;
      accel_rot_ = cmd.a_rot > 0.0 ? cmd.a_rot : cmd.a;
      has_t_ = cmd.has_t;
      remaining_t_ = cmd.t;
      return true;
    case ur_io::script::CommandKind::kStopl:
      if (motion_ != Motion::kProtectiveStop) {
        if (motion_ != Motion::kSpeedl && motion_ != Motion::kStopl) twist_ = TcpTwist();
        motion_ = Motion::kStopl;
        target_twist_.setZero();
        accel_ = cmd.a;
        accel_rot_ = cmd.a_rot > 0.0 ? cmd.a_rot : cmd.a;
      }
      return true;
  }
  return Fail(why, "unsupported command");
}

bool Plant::ApplySpeedj(const ur_io::script::Command& cmd, std::string* why) {
  Vector6d v = ToVec(cmd.vec);
  const double tolerance = clock_->options().speed_limit_tolerance_rad_s;
  for (int i = 0; i < 6; ++i) {
    if (std::abs(v[i]) > model_.qd_max_rad_s[i] + tolerance) {
      ProtectiveStop("speedj qd[" + std::to_string(i) + "] = " + std::to_string(v[i]) +
                     " rad/s exceeds the joint speed limit " +
                     std::to_string(model_.qd_max_rad_s[i]));
      return Fail(why, "joint speed limit violated: protective stop");
    }
  }
  if (actuator_.latency_periods > 0) {
    // The command acts latency_periods ticks from now (a queue the real controller's servo
    // pipeline stands for); until then the previous one runs.
    pending_.emplace_back(clock_->step() + actuator_.latency_periods, cmd);
    return true;
  }
  StartSpeedj(cmd);
  return true;
}

void Plant::StartSpeedj(const ur_io::script::Command& cmd) {
  motion_ = Motion::kSpeedj;
  target_qd_ = ToVec(cmd.vec);
  accel_ = cmd.a;
  has_t_ = cmd.has_t;
  remaining_t_ = cmd.t;
}

void Plant::StartDueSpeedj() {
  while (!pending_.empty() && pending_.front().first <= clock_->step()) {
    // A stop, a protective stop or a mode change in between cancelled the motion.
    if (MotionAllowed() && robot_mode_ == RobotMode::kRunning && motion_ != Motion::kStopj &&
        motion_ != Motion::kStopl && motion_ != Motion::kProtectiveStop) {
      StartSpeedj(pending_.front().second);
    }
    pending_.pop_front();
  }
}

Vector6d Plant::TcpTwist() {
  ur::ComputeKinematics(model_, q_, &data_);
  return data_.J_geometric * qd_;
}

// ---- the dashboard ----

void Plant::PowerOn() {
  if (robot_mode_ == RobotMode::kPowerOff) robot_mode_ = RobotMode::kIdle;
}

void Plant::PowerOff() {
  robot_mode_ = RobotMode::kPowerOff;
  motion_ = safety_mode_ == SafetyMode::kProtectiveStop ? Motion::kProtectiveStop : Motion::kIdle;
  qd_.setZero();  // brakes engage
  qdd_.setZero();
}

void Plant::BrakeRelease() {
  if (robot_mode_ == RobotMode::kIdle) robot_mode_ = RobotMode::kRunning;
}

bool Plant::UnlockProtectiveStop() {
  if (safety_mode_ == SafetyMode::kProtectiveStop) {
    if (clock_->timestamp_s() - protective_stop_time_ < clock_->options().unlock_delay_s) {
      return false;
    }
    safety_mode_ = SafetyMode::kNormal;
    reduced_scaling_ = 1.0;
    motion_ = Motion::kIdle;
    clock_->Log("event protective stop released");
  }
  return true;
}

void Plant::RestartSafety() {
  safety_mode_ = SafetyMode::kNormal;
  reduced_scaling_ = 1.0;
  robot_mode_ = RobotMode::kPowerOff;
  motion_ = Motion::kIdle;
  qd_.setZero();
  qdd_.setZero();
}

void Plant::StopProgram() {
  pending_.clear();
  if (ProgramRunning()) {
    motion_ = Motion::kStopj;
    accel_ = 4.0;  // URCL's STOPJ_ACCELERATION
  }
}

bool Plant::PauseProgram() {
  if (!ProgramRunning()) return false;
  StopProgram();
  return true;
}

bool Plant::ProgramRunning() const {
  return motion_ == Motion::kSpeedj || motion_ == Motion::kServoj || motion_ == Motion::kSpeedl;
}

// ---- RTDE inputs and faults ----

bool Plant::MotionAllowed() const {
  return safety_mode_ == SafetyMode::kNormal || safety_mode_ == SafetyMode::kReduced;
}

void Plant::EnterReducedMode(double scaling) {
  if (safety_mode_ != SafetyMode::kNormal) return;  // a stop outranks it
  safety_mode_ = SafetyMode::kReduced;
  reduced_scaling_ = scaling;
}

void Plant::ProtectiveStop(const std::string& reason) {
  pending_.clear();
  if (safety_mode_ == SafetyMode::kProtectiveStop) return;
  safety_mode_ = SafetyMode::kProtectiveStop;
  motion_ = Motion::kProtectiveStop;
  protective_stop_time_ = clock_->timestamp_s();
  clock_->Log("event protective stop: " + reason);
  if (on_protective_stop_) on_protective_stop_(reason);
  clock_->Locked([](Record& r) { ++r.stats.protective_stops; });
}

// ---- the control tick ----

void Plant::Integrate() {
  StartDueSpeedj();
  Vector6d end, disp;
  switch (motion_) {
    case Motion::kIdle:
      end.setZero();
      disp.setZero();
      break;
    case Motion::kSpeedj:
      IntegrateSpeedj(&end, &disp);
      break;
    case Motion::kStopj:
    case Motion::kProtectiveStop:
      IntegrateStop(&end, &disp);
      break;
    case Motion::kServoj:
      IntegrateServoj(&end, &disp);
      break;
    case Motion::kSpeedl:
    case Motion::kStopl:
      if (!IntegrateSpeedl(&end, &disp)) return Integrate();
      break;
  }
  if (!WithinSpeedLimits(end)) return Integrate();
  Step(&end, disp);
}

void Plant::IntegrateSpeedj(Vector6d* end, Vector6d* disp) {
  const double dt = clock_->dt();
  if (has_t_ && remaining_t_ < dt) {
    // t expires inside this tick without a new command: speedj for the rest of t,
    // then decelerate at a for the remainder of the tick (and later ticks).
    double t1 = std::max(remaining_t_, 0.0);
    Vector6d mid, d1, d2;
    Ramp(qd_, target_qd_ * SpeedScaling(), accel_, t1, &mid, &d1);
    Ramp(mid, Vector6d::Zero(), accel_, dt - t1, end, &d2);
    *disp = d1 + d2;
    remaining_t_ = 0.0;
    motion_ = end->isZero(0.0) ? Motion::kIdle : Motion::kStopj;
  } else if (actuator_.time_constant_s > 0.0 || actuator_.jitter_fraction > 0.0) {
    // The actuator model: this period lasts dt (1 ± jitter), and the actual speed v follows
    // the ramped command at its time constant.
    double h = dt;
    if (actuator_.jitter_fraction > 0.0) {
      h *=
          1.0 + actuator_.jitter_fraction * std::uniform_real_distribution<double>(-1.0, 1.0)(rng_);
    }
    Vector6d c1, v1;
    ur::IntegrateActuatorPeriod(accel_, actuator_.time_constant_s, qd_, v_,
                                target_qd_ * SpeedScaling(), h, &c1, &v1, disp);
    *end = c1;
    v_next_ = v1;
    has_v_next_ = true;
    remaining_t_ -= dt;
  } else {
    Ramp(qd_, target_qd_ * SpeedScaling(), accel_, dt, end, disp);
    remaining_t_ -= dt;
  }
}

void Plant::IntegrateStop(Vector6d* end, Vector6d* disp) {
  double a = motion_ == Motion::kStopj ? accel_ : clock_->options().protective_stop_decel_rad_s2;
  Ramp(qd_, Vector6d::Zero(), a, clock_->dt(), end, disp);
  if (motion_ == Motion::kStopj && end->isZero(0.0)) motion_ = Motion::kIdle;
}

void Plant::IntegrateServoj(Vector6d* end, Vector6d* disp) {
  const double dt = clock_->dt();
  // Reach the target at the end of t (gain and look-ahead are not modelled).
  double span = std::max(remaining_t_, dt);
  *end = (target_q_ - q_) / span;
  *disp = *end * dt;
  remaining_t_ -= dt;
  if (remaining_t_ <= 1e-12) motion_ = Motion::kIdle;
}

bool Plant::IntegrateSpeedl(Vector6d* end, Vector6d* disp) {
  const double dt = clock_->dt();
  if (motion_ == Motion::kSpeedl && has_t_ && remaining_t_ <= 1e-12) {
    motion_ = Motion::kStopl;
    target_twist_.setZero();
  }
  // Ramp the twist: linear part at accel [m/s^2], angular part at accel_rot.
  Vector6d goal =
      motion_ == Motion::kSpeedl ? Vector6d(target_twist_ * SpeedScaling()) : Vector6d::Zero();
  for (int part = 0; part < 2; ++part) {
    Vector3d d = goal.segment<3>(3 * part) - twist_.segment<3>(3 * part);
    double a = part == 0 ? accel_ : accel_rot_;
    double n = d.norm();
    if (n > a * dt) d *= a * dt / n;
    twist_.segment<3>(3 * part) += d;
  }
  remaining_t_ -= dt;
  ur::ComputeKinematics(model_, q_, &data_);
  Eigen::JacobiSVD<Matrix6d> svd(data_.J_geometric, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()(5) < 1e-3) {
    ProtectiveStop("speedl near a singularity");
    return false;
  }
  *end = svd.solve(twist_);
  *disp = 0.5 * (qd_ + *end) * dt;
  if (motion_ == Motion::kStopl && twist_.isZero(0.0)) motion_ = Motion::kIdle;
  return true;
}

bool Plant::WithinSpeedLimits(const Vector6d& end) {
  for (int i = 0; i < 6; ++i) {
    if (std::abs(end[i]) > model_.qd_max_rad_s[i] + clock_->options().speed_limit_tolerance_rad_s &&
        motion_ != Motion::kProtectiveStop) {
      ProtectiveStop("joint " + std::to_string(i) + " speed " + std::to_string(end[i]) +
                     " rad/s exceeds the limit " + std::to_string(model_.qd_max_rad_s[i]));
      return false;
    }
  }
  return true;
}

void Plant::Step(Vector6d* end, const Vector6d& disp) {
  Vector6d q_next = q_ + disp;
  if (actuator_.noise_rad > 0.0 && motion_ == Motion::kSpeedj) {
    std::uniform_real_distribution<double> noise(-actuator_.noise_rad, actuator_.noise_rad);
    for (int i = 0; i < 6; ++i) q_next[i] += noise(rng_);
  }
  for (int i = 0; i < 6; ++i) {
    if (q_next[i] < model_.q_min_rad[i] || q_next[i] > model_.q_max_rad[i]) {
      q_next[i] = std::clamp(q_next[i], model_.q_min_rad[i], model_.q_max_rad[i]);
      end->setZero();
      ProtectiveStop("joint " + std::to_string(i) + " position limit reached");
    }
  }
  qdd_ = (*end - qd_) / clock_->dt();
  // Logged at the start of the tick whose end state is at rest (robot time t + dt).
  if (end->isZero(0.0) && !qd_.isZero(0.0)) clock_->Log("event at rest (every joint speed zero)");
  qd_ = *end;
  // The actual speed: the tracking's, for a speedj period with a time constant; else the
  // commanded one.
  v_ = has_v_next_ && !end->isZero(0.0) ? v_next_ : qd_;
  has_v_next_ = false;
  q_ = q_next;
}

SimState Plant::Snapshot() const {
  SimState s;
  s.timestamp_s = clock_->timestamp_s();
  s.control_step = clock_->step();
  s.q = ToArr(q_);
  s.qd = ToArr(v_);
  s.target_qd = ToArr(qd_);
  s.qdd = ToArr(qdd_);
  s.robot_mode = robot_mode_;
  s.safety_mode = safety_mode_;
  s.runtime_state = ProgramRunning() ? RuntimeState::kPlaying : RuntimeState::kStopped;
  s.speed_fraction = speed_fraction_;
  s.speed_scaling = SpeedScaling();
  return s;
}

void Plant::TcpPoseAndSpeed(const SimState& s, std::array<double, 6>* pose,
                            std::array<double, 6>* tcp_speed) {
  Vector6d qv = ToVec(s.q);
  ur::ComputeKinematics(model_, qv, &data_);
  Eigen::AngleAxisd aa(data_.R_BE);
  Vector3d rv = aa.angle() * aa.axis();
  *pose = {data_.p_BE[0], data_.p_BE[1], data_.p_BE[2], rv[0], rv[1], rv[2]};
  Vector6d tw = data_.J_geometric * ToVec(s.qd);
  *tcp_speed = ToArr(tw);
}

}  // namespace lyapac::ur_sim::detail
