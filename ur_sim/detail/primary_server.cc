#include "ur_sim/detail/primary_server.h"

#include <sys/socket.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "ur/model.h"
#include "ur_io/rtde/fields.h"

namespace lyapac::ur_sim::detail {

namespace {

constexpr double kPublishPeriodS = 0.1;  // 10 Hz (ur-interface.md §2.1)

// KinematicsInfo: the arm's DH table, calibrated when the simulator has a calibration (the
// controller sends the calibrated values, not deltas: primary.h). checksum and
// calibration_status: UR documents neither's meaning; ur-sim sends 0 (clients such as
// ur_calibration use only the DH values and hash those).
ur_io::primary::KinematicsInfo ServedKinematics(const UrSim::Options& o) {
  std::array<ur::DhJoint, 6> dh;
  std::string why;
  if (!CalibrationDh(SimModel(o), &dh, &why)) throw std::invalid_argument(why);  // IsValid
  ur_io::primary::KinematicsInfo k;
  for (int i = 0; i < 6; ++i) {
    k.dh_theta[i] = dh[i].theta_offset_rad;
    k.dh_a[i] = dh[i].a_m;
    k.dh_d[i] = dh[i].d_m;
    k.dh_alpha[i] = dh[i].alpha_rad;
  }
  return k;
}

// The robot type number of ConfigurationData (primary.h, URCL RobotType).
std::int32_t RobotTypeOf(ur::ModelType t) {
  using ur::ModelType;
  switch (t) {
    case ModelType::kUr3:
    case ModelType::kUr3e:
      return ur_io::primary::kRobotTypeUr3;
    case ModelType::kUr5:
    case ModelType::kUr5e:
      return ur_io::primary::kRobotTypeUr5;
    case ModelType::kUr10:
    case ModelType::kUr10e:
      return ur_io::primary::kRobotTypeUr10;
    case ModelType::kUr16e:
      return ur_io::primary::kRobotTypeUr16;
    case ModelType::kUr20:
      return ur_io::primary::kRobotTypeUr20;
    case ModelType::kUr30:
      return ur_io::primary::kRobotTypeUr30;
  }
  return 0;
}

// ConfigurationData: the model's joint ranges and speed limits, the served DH table and the
// robot type; what ur-sim does not model are constants: joint acceleration limit 40 rad/s^2
// (ur-sim has none; run-ur's speedj default), URScript's movej/movel defaults v = 1.05 rad/s,
// a = 1.4 rad/s^2, v = 0.25 m/s, a = 1.2 m/s^2 (URScript manual), eq_radius 0, masterboard
// version and controller box type 0, robot sub type 0; e-Series adds the two reserved int16.
ur_io::primary::ConfigurationData ServedConfiguration(const UrSim::Options& o,
                                                      const ur_io::primary::KinematicsInfo& k,
                                                      bool e_series) {
  const ur::UrModel m = ur::MakeModel(o.model);
  ur_io::primary::ConfigurationData c;
  for (int i = 0; i < 6; ++i) {
    c.joint_min_rad[i] = m.q_min_rad[i];
    c.joint_max_rad[i] = m.q_max_rad[i];
    c.joint_max_speed_rad_s[i] = m.qd_max_rad_s[i];
    c.joint_max_accel_rad_s2[i] = 40.0;
  }
  c.v_joint_default = 1.05;
  c.a_joint_default = 1.4;
  c.v_tool_default = 0.25;
  c.a_tool_default = 1.2;
  c.dh_a = k.dh_a;
  c.dh_d = k.dh_d;
  c.dh_alpha = k.dh_alpha;
  c.dh_theta = k.dh_theta;
  c.robot_type = RobotTypeOf(o.model);
  if (e_series) c.reserved = std::array<std::int16_t, 2>{0, 0};
  return c;
}

std::uint8_t JointMode(ur_io::rtde::RobotMode m) {
  using ur_io::rtde::RobotMode;
  if (m == RobotMode::kRunning || m == RobotMode::kBackdrive) return 253;
  if (m == RobotMode::kIdle || m == RobotMode::kPowerOn) return 255;
  return 239;
}

}  // namespace

std::array<ur_io::primary::JointState, 6> PrimaryJoints(const SimState& s) {
  std::array<ur_io::primary::JointState, 6> j{};
  bool powered = JointMode(s.robot_mode) != 239;
  for (int i = 0; i < 6; ++i) {
    j[i].q_actual = s.q[i];
    j[i].q_target = s.q[i];
    j[i].qd_actual = s.qd[i];
    j[i].current_a = 0.0f;                    // massless plant (README, actual_current)
    j[i].voltage_v = powered ? 48.0f : 0.0f;  // as actual_joint_voltage
    j[i].motor_temperature_c = 35.0f;         // as joint_temperatures
    j[i].micro_temperature_c = 35.0f;
    j[i].joint_mode = JointMode(s.robot_mode);
  }
  return j;
}

ur_io::primary::RobotModeData PrimaryRobotMode(const SimState& s, bool e_series) {
  using ur_io::rtde::SafetyMode;
  ur_io::primary::RobotModeData m;
  m.timestamp = static_cast<std::uint64_t>(std::llround(s.timestamp_s * 1e6));
  m.real_robot_connected = true;  // ur-sim stands in for a controller with its arm
  m.real_robot_enabled = true;
  m.robot_power_on = JointMode(s.robot_mode) != 239;
  m.emergency_stopped = s.safety_mode == SafetyMode::kSystemEmergencyStop ||
                        s.safety_mode == SafetyMode::kRobotEmergencyStop;
  m.protective_stopped = s.safety_mode == SafetyMode::kProtectiveStop;
  m.program_running = s.runtime_state == ur_io::rtde::RuntimeState::kPlaying;
  m.program_paused = s.runtime_state == ur_io::rtde::RuntimeState::kPaused;
  m.robot_mode = static_cast<std::uint8_t>(static_cast<int>(s.robot_mode));
  m.control_mode = 0;  // position control
  m.target_speed_fraction = s.speed_fraction;
  m.speed_scaling = s.speed_scaling;  // as RTDE speed_scaling
  m.target_speed_fraction_limit = 1.0;
  if (e_series) m.reserved.assign(1, '\0');
  return m;
}

PrimaryServer::PrimaryServer(SimClock* clock)
    : PortServer<PrimaryConnection>(clock, "primary"),
      e_series_(clock->version().major >= 5),
      kinematics_(ServedKinematics(clock->options())),
      configuration_(ServedConfiguration(clock->options(), kinematics_, e_series_)) {}

std::vector<std::uint8_t> PrimaryServer::Greeting(const SimState& s) const {
  const ur_io::rtde::ControllerVersion& v = clock_->version();
  ur_io::primary::VersionMessage msg;
  msg.timestamp = static_cast<std::uint64_t>(std::llround(s.timestamp_s * 1e6));
  msg.source = 254;  // -2 as int8 (unconfirmed)
  msg.major = static_cast<std::uint8_t>(v.major);
  msg.minor = static_cast<std::uint8_t>(v.minor);
  msg.bugfix = static_cast<std::int32_t>(v.bugfix);
  msg.build = static_cast<std::int32_t>(v.build);
  msg.build_date = "ur-sim";
  std::vector<std::uint8_t> out;
  ur_io::primary::EncodeVersionMessage(msg, &out);
  ur_io::primary::RobotState state;
  state.robot_mode = PrimaryRobotMode(s, e_series_);
  state.joints = PrimaryJoints(s);
  state.kinematics = kinematics_;
  state.configuration = configuration_;
  ur_io::primary::EncodeRobotState(state, &out);
  return out;
}

void PrimaryServer::OnAccepted(PrimaryConnection* c) { Send(c, Greeting(last_)); }

void PrimaryServer::ServeConnection(PrimaryConnection* c, short revents) {
  if (!(revents & (POLLIN | POLLHUP | POLLERR))) return;
  std::array<std::uint8_t, 4096> buf;
  while (!c->closing) {
    ssize_t n = ::recv(c->sock.fd(), buf.data(), buf.size(), MSG_DONTWAIT);
    if (n == 0) return Close(c, "peer closed");
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return;
      if (errno == EINTR) continue;
      return Close(c, std::string("recv: ") + std::strerror(errno));
    }
    Log(*c, "ignored " + std::to_string(n) + " bytes (URScript on the primary port is not run)");
  }
}

void PrimaryServer::Publish(const SimState& s) {
  last_ = s;
  if (s.timestamp_s + 1e-9 < next_publish_s_) return;
  next_publish_s_ = s.timestamp_s + kPublishPeriodS;
  ur_io::primary::RobotState state;
  state.robot_mode = PrimaryRobotMode(s, e_series_);
  state.joints = PrimaryJoints(s);
  scratch_.clear();
  ur_io::primary::EncodeRobotState(state, &scratch_);
  for (auto& c : conns_) {
    if (!c->closing) Send(c.get(), scratch_);
  }
}

}  // namespace lyapac::ur_sim::detail
