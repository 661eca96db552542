#include "ur_sim/detail/output_fields.h"

#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <map>
#include <string>

#include "ur_io/rtde/fields.h"

namespace lyapac::ur_sim::detail {

namespace {

using ur_io::rtde::RobotMode;
using ur_io::rtde::RuntimeState;
using ur_io::rtde::SafetyMode;
using ur_io::rtde::Value;
using Source = OutField::Source;
using V3 = std::array<double, 3>;
using V6 = std::array<double, 6>;

constexpr V6 kZero6{};
constexpr V3 kZero3{};

// One served field: its source, kind, constant (kConstant only) and README note.
struct Entry {
  std::string_view name;
  Source source;
  FieldKind kind;
  Value constant;
  std::string_view note;
};

Entry M(std::string_view n, Source s, std::string_view note) {
  return {n, s, FieldKind::kModelled, Value{0.0}, note};
}
Entry R(std::string_view n, Source s, std::string_view note) {
  return {n, s, FieldKind::kReflected, Value{0.0}, note};
}
Entry C(std::string_view n, Value v, std::string_view note) {
  return {n, Source::kConstant, FieldKind::kConstant, v, note};
}

// Every output of ur_io::rtde's dictionary, registers as one row per range (index filled in
// by ServedField). The notes are the README's table.
const std::vector<Entry> kEntries = {
    M("timestamp", Source::kTimestamp, "simulated controller time [s], one period per tick"),
    M("target_q", Source::kTargetQ, "joint angles [rad]; target = actual (no servo lag)"),
    M("target_qd", Source::kTargetQd,
      "joint speeds of the speedj ramp [rad/s]; actual_qd follows at the actuator's time constant"),
    M("target_qdd", Source::kTargetQdd, "joint accelerations of the speedj ramp [rad/s^2]"),
    C("target_current", kZero6, "0 A: the plant is a massless velocity plant, no motor model"),
    C("target_moment", kZero6, "0 N m: no dynamics model (massless plant)"),
    M("actual_q", Source::kActualQ, "joint angles [rad]"),
    M("actual_qd", Source::kActualQd, "joint speeds [rad/s]"),
    C("actual_current", kZero6, "0 A: no motor model"),
    C("actual_current_window", kZero6, "0 A: no current control to deviate from"),
    C("actual_current_as_torque", kZero6, "0 N m: no motor model (e-Series >= 5.23 only)"),
    C("joint_control_output", kZero6, "0 A: no current control loop"),
    M("actual_TCP_pose", Source::kTcpPose, "FK of actual_q, flange = TCP, base frame [m, rad]"),
    M("actual_TCP_speed", Source::kTcpSpeed, "J(q) qd, base frame [m/s, rad/s]"),
    C("actual_TCP_force", kZero6, "0 N, N m: no contact, no payload"),
    M("target_TCP_pose", Source::kTcpPose, "= actual_TCP_pose (no servo lag)"),
    M("target_TCP_speed", Source::kTcpSpeed, "= actual_TCP_speed"),
    C("tcp_offset", kZero6, "0: ur-sim's TCP is the flange (exact, no TCP set)"),
    C("actual_TCP_acceleration", kZero6, "0: TCP acceleration is not modelled"),
    C("target_TCP_acceleration", kZero6, "0: TCP acceleration is not modelled"),
    C("actual_digital_input_bits", std::uint64_t{0}, "0: nothing wired to the inputs"),
    C("actual_configurable_digital_input_bits", std::uint64_t{0}, "0: nothing wired to the inputs"),
    C("joint_temperatures", V6{35, 35, 35, 35, 35, 35},
      "35 degC: a warm joint in a 20-25 degC room (plausible, not measured)"),
    C("actual_execution_time", 0.5,
      "0.5 ms: a lightly loaded real-time thread (plausible, not measured)"),
    M("target_execution_time", Source::kTargetExecutionTime,
      "the control period [ms]: 8 at 125 Hz, 2 at 500 Hz"),
    M("robot_mode", Source::kRobotMode, "dashboard power/brake state, RUNNING after start"),
    M("joint_mode", Source::kJointMode,
      "253 RUNNING / 255 IDLE / 239 POWER_OFF, following robot_mode"),
    M("safety_mode", Source::kSafetyMode, "NORMAL, PROTECTIVE_STOP after a limit violation"),
    M("safety_status", Source::kSafetyMode, "= safety_mode (same numbering)"),
    M("actual_tool_accelerometer", Source::kToolAccelerometer,
      "gravity in the tool frame, R_BE^T (0, 0, 9.80665) [m/s^2] (motion not included)"),
    M("speed_scaling", Source::kSpeedScaling,
      "speed slider x reduced mode's scaling (no other trajectory limiting in ur-sim)"),
    M("target_speed_fraction", Source::kSpeedFraction,
      "speed slider: --speed-slider, or speed_slider_mask/fraction inputs"),
    C("actual_momentum", 0.0, "0: massless plant"),
    M("actual_main_voltage", Source::kPowerVoltage, "48 V when powered (48 V supply), else 0"),
    M("actual_robot_voltage", Source::kPowerVoltage, "48 V when powered, else 0"),
    M("actual_robot_current", Source::kRobotCurrent,
      "1 A when powered (plausible idle draw, unconfirmed), else 0"),
    M("actual_joint_voltage", Source::kPowerVoltage6, "48 V per joint when powered, else 0"),
    R("actual_digital_output_bits", Source::kDigitalOutputBits,
      "0-7 standard, 8-15 configurable, 16-17 tool outputs, as the inputs set them"),
    R("actual_configurable_digital_output_bits", Source::kConfigurableOutputBits,
      "configurable outputs set by configurable_digital_output(_mask)"),
    M("runtime_state", Source::kRuntimeState, "PLAYING while a motion command runs"),
    M("elbow_position", Source::kElbowPosition, "elbow joint (DH frame 2) origin, base [m]"),
    M("elbow_velocity", Source::kElbowVelocity, "its velocity from joints 1-2 [m/s]"),
    M("robot_status_bits", Source::kRobotStatusBits, "bit 0 power on, bit 1 program running"),
    M("safety_status_bits", Source::kSafetyStatusBits,
      "bit of safety_mode (0 normal, 2 + 10 protective stop, ...)"),
    R("analog_io_types", Source::kAnalogIoTypes,
      "bits 2-3 from standard_analog_output_type; analog inputs current (0)"),
    C("standard_analog_input0", 0.0, "0: nothing connected"),
    C("standard_analog_input1", 0.0, "0: nothing connected"),
    R("standard_analog_output0", Source::kAnalogOutput0,
      "ratio of standard_analog_output_0 in 4-20 mA or 0-10 V (domain conversion assumed)"),
    R("standard_analog_output1", Source::kAnalogOutput1, "as standard_analog_output0"),
    C("io_current", 0.0, "0 A: nothing drawn from the I/O supply"),
    C("euromap67_input_bits", std::uint32_t{0}, "0: no Euromap67 module"),
    C("euromap67_output_bits", std::uint32_t{0}, "0: no Euromap67 module"),
    C("euromap67_24V_voltage", 0.0, "0: no Euromap67 module"),
    C("euromap67_24V_current", 0.0, "0: no Euromap67 module"),
    M("tool_mode", Source::kToolMode, "as joint_mode: the tool follows the arm's power"),
    C("tool_analog_input_types", std::uint32_t{0}, "0: current domain"),
    C("tool_analog_input0", 0.0, "0: nothing connected"),
    C("tool_analog_input1", 0.0, "0: nothing connected"),
    C("tool_output_voltage", std::int32_t{0}, "0 V: tool power off (0, 12 or 24)"),
    C("tool_output_current", 0.0, "0 A: no tool"),
    C("tool_temperature", 30.0, "30 degC: plausible, not measured"),
    C("tool_output_mode", std::uint8_t{0}, "0: digital outputs mode (e-Series only)"),
    C("tool_digital_output0_mode", std::uint8_t{1}, "1: sinking/NPN (e-Series only)"),
    C("tool_digital_output1_mode", std::uint8_t{1}, "1: sinking/NPN (e-Series only)"),
    C("tcp_force_scalar", 0.0, "0 N: no contact"),
    R("output_bit_registers0_to_31", Source::kOutputBitWord,
      "bits 0-31 of write_output_boolean_register lines"),
    R("output_bit_registers32_to_63", Source::kOutputBitWord, "bits 32-63, as above"),
    R("input_bit_registers0_to_31", Source::kInputBitWord, "bits 0-31 as RTDE inputs set them"),
    R("input_bit_registers32_to_63", Source::kInputBitWord, "bits 32-63, as above"),
    C("actual_robot_energy_consumed", 0.0, "0 J (PolyScope X only: not served on 3.x/5.x)"),
    C("actual_robot_braking_energy_dissipated", 0.0,
      "0 J (PolyScope X only: not served on 3.x/5.x)"),
    C("encoder0_raw", std::int32_t{0}, "0: no encoder connected"),
    C("encoder1_raw", std::int32_t{0}, "0: no encoder connected"),
    C("joint_position_deviation_ratio", 0.0, "0: actual = target in the plant (exact)"),
    C("collision_detection_ratio", 0.0, "0: no collision model"),
    C("ft_raw_wrench", kZero6, "0: no contact (e-Series >= 5.9 only)"),
    C("wrench_calc_from_currents", kZero6, "0: no motor model"),
    C("payload", 0.0, "0 kg: no payload set"),
    C("payload_cog", kZero3, "0: no payload set"),
    C("payload_inertia", kZero6, "0: no payload set"),
    C("script_control_line", std::uint32_t{0}, "0: no URScript program line tracking"),
    M("time_scale_source", Source::kTimeScaleSource,
      "0 program not running, 1 speed not scaled, -1 other (slider < 1)"),
    C("target_gravity", V3{0, 0, 9.82},
      "URScript set_gravity's default for a floor-mounted base [m/s^2]"),
    C("target_base_acceleration", kZero6, "0: fixed base"),
    M("control_step", Source::kControlStep, "tick counter since start"),
    C("target_base_wrench", kZero6, "0: no dynamics model"),
    R("output_bit_register_X", Source::kOutputBit,
      "X = 64..127: write_output_boolean_register(X, b) lines"),
    R("output_int_register_X", Source::kOutputInt,
      "X = 0..47: write_output_integer_register(X, v) lines"),
    R("output_double_register_X", Source::kOutputDouble,
      "X = 0..47: write_output_float_register(X, v) lines"),
    R("input_bit_register_X", Source::kInputBit, "X = 64..127: the RTDE input of that name"),
    R("input_int_register_X", Source::kInputInt, "X = 0..47: the RTDE input of that name"),
    R("input_double_register_X", Source::kInputDouble, "X = 0..47: the RTDE input of that name"),
};

const std::vector<Entry>& Entries() { return kEntries; }

const Entry* FindEntry(std::string_view pattern) {
  static const std::map<std::string_view, const Entry*> kByName = [] {
    std::map<std::string_view, const Entry*> m;
    for (const Entry& e : Entries()) m[e.name] = &e;
    return m;
  }();
  auto it = kByName.find(pattern);
  return it == kByName.end() ? nullptr : it->second;
}

// The digits after the last '_' of a register name.
int TrailingIndex(std::string_view name) {
  std::size_t u = name.rfind('_');
  int x = -1;
  std::from_chars(name.data() + u + 1, name.data() + name.size(), x);
  return x;
}

bool Powered(RobotMode m) {
  return m == RobotMode::kIdle || m == RobotMode::kRunning || m == RobotMode::kPowerOn ||
         m == RobotMode::kBackdrive;
}

std::int32_t JointModeOf(RobotMode m) {
  if (m == RobotMode::kRunning || m == RobotMode::kBackdrive) return ur_io::rtde::kJointModeRunning;
  if (m == RobotMode::kIdle || m == RobotMode::kPowerOn) return ur_io::rtde::kJointModeIdle;
  return ur_io::rtde::kJointModePowerOff;
}

std::uint32_t SafetyBits(SafetyMode m) {
  namespace f = ur_io::rtde;
  switch (m) {
    case SafetyMode::kNormal:
      return 1u << f::kSafetyBitNormal;
    case SafetyMode::kReduced:
      return 1u << f::kSafetyBitReduced;
    case SafetyMode::kProtectiveStop:
      return (1u << f::kSafetyBitProtectiveStopped) | (1u << f::kSafetyBitStoppedDueToSafety);
    case SafetyMode::kRecovery:
      return 1u << f::kSafetyBitRecoveryMode;
    case SafetyMode::kSafeguardStop:
      return (1u << f::kSafetyBitSafeguardStopped) | (1u << f::kSafetyBitStoppedDueToSafety);
    case SafetyMode::kSystemEmergencyStop:
      return (1u << f::kSafetyBitSystemEmergencyStopped) | (1u << f::kSafetyBitEmergencyStopped) |
             (1u << f::kSafetyBitStoppedDueToSafety);
    case SafetyMode::kRobotEmergencyStop:
      return (1u << f::kSafetyBitRobotEmergencyStopped) | (1u << f::kSafetyBitEmergencyStopped) |
             (1u << f::kSafetyBitStoppedDueToSafety);
    case SafetyMode::kViolation:
      return (1u << f::kSafetyBitViolation) | (1u << f::kSafetyBitStoppedDueToSafety);
    case SafetyMode::kFault:
      return (1u << f::kSafetyBitFault) | (1u << f::kSafetyBitStoppedDueToSafety);
  }
  return 0;
}

V3 ToolAccelerometer(const V6& pose) {
  Eigen::Vector3d rv(pose[3], pose[4], pose[5]);
  double angle = rv.norm();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (angle > 0.0) R = Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix();
  Eigen::Vector3d a = R.transpose() * Eigen::Vector3d(0.0, 0.0, 9.80665);
  return {a[0], a[1], a[2]};
}

std::int32_t TimeScaleSource(const SimState& s) {
  if (s.runtime_state != RuntimeState::kPlaying) return 0;
  return s.speed_scaling >= 1.0 ? 1 : -1;
}

// The value of the fields that depend on the state only.
Value StateValue(Source src, const SimState& s, const V6& pose, const V6& tcp_speed,
                 double rate_hz) {
  switch (src) {
    case Source::kTimestamp:
      return s.timestamp_s;
    case Source::kTargetQ:
    case Source::kActualQ:
      return s.q;
    case Source::kTargetQd:
      return s.target_qd;
    case Source::kActualQd:
      return s.qd;
    case Source::kTargetQdd:
      return s.qdd;
    case Source::kTcpPose:
      return pose;
    case Source::kTcpSpeed:
      return tcp_speed;
    case Source::kRobotMode:
      return static_cast<std::int32_t>(s.robot_mode);
    case Source::kJointMode: {
      std::int32_t m = JointModeOf(s.robot_mode);
      return std::array<std::int32_t, 6>{m, m, m, m, m, m};
    }
    case Source::kToolMode:
      return static_cast<std::uint32_t>(JointModeOf(s.robot_mode));
    case Source::kSafetyMode:
      return static_cast<std::int32_t>(s.safety_mode);
    case Source::kRuntimeState:
      return static_cast<std::uint32_t>(s.runtime_state);
    case Source::kRobotStatusBits: {
      std::uint32_t bits = 0;
      if (Powered(s.robot_mode)) bits |= 1u << ur_io::rtde::kRobotBitPowerOn;
      if (s.runtime_state == RuntimeState::kPlaying)
        bits |= 1u << ur_io::rtde::kRobotBitProgramRunning;
      return bits;
    }
    case Source::kSafetyStatusBits:
      return SafetyBits(s.safety_mode);
    case Source::kSpeedFraction:
      return s.speed_fraction;
    case Source::kSpeedScaling:
      return s.speed_scaling;
    case Source::kControlStep:
      return static_cast<std::uint64_t>(s.control_step);
    case Source::kToolAccelerometer:
      return ToolAccelerometer(pose);
    case Source::kTargetExecutionTime:
      return 1000.0 / rate_hz;
    case Source::kTimeScaleSource:
      return TimeScaleSource(s);
    case Source::kPowerVoltage:
      return Powered(s.robot_mode) ? 48.0 : 0.0;
    case Source::kPowerVoltage6: {
      double v = Powered(s.robot_mode) ? 48.0 : 0.0;
      return V6{v, v, v, v, v, v};
    }
    case Source::kRobotCurrent:
      return Powered(s.robot_mode) ? 1.0 : 0.0;
    default:
      return 0.0;
  }
}

// The value of the fields reflected from the I/O image.
Value IoValue(Source src, int index, const IoState& io) {
  switch (src) {
    case Source::kDigitalOutputBits:
      return io.DigitalOutputBits();
    case Source::kConfigurableOutputBits:
      return io.ConfigurableDigitalOutputBits();
    case Source::kAnalogIoTypes:
      return io.AnalogIoTypes();
    case Source::kAnalogOutput0:
      return io.StandardAnalogOutput(0);
    case Source::kAnalogOutput1:
      return io.StandardAnalogOutput(1);
    case Source::kOutputBitWord:
      return io.OutputBitWord(index);
    case Source::kInputBitWord:
      return io.InputBitWord(index);
    case Source::kOutputBit:
      return io.output_bit(index);
    case Source::kInputBit:
      return io.input_bit(index);
    case Source::kOutputInt:
      return io.output_int(index);
    case Source::kInputInt:
      return io.input_int(index);
    case Source::kOutputDouble:
      return io.output_double(index);
    case Source::kInputDouble:
      return io.input_double(index);
    default:
      return 0.0;
  }
}

bool IsIoSource(Source s) { return s >= Source::kDigitalOutputBits && s <= Source::kInputDouble; }

}  // namespace

std::string_view ToString(FieldKind kind) {
  switch (kind) {
    case FieldKind::kModelled:
      return "modelled";
    case FieldKind::kReflected:
      return "reflected";
    case FieldKind::kConstant:
      return "constant";
  }
  return "unknown";
}

FieldContext::FieldContext(const IoState* io, ur::ModelType model, double rate_hz)
    : FieldContext(io, ur::MakeModel(model), rate_hz) {}

FieldContext::FieldContext(const IoState* io, const ur::UrModel& model, double rate_hz)
    : io_(io), model_(model), data_(model_), rate_hz_(rate_hz) {}

void FieldContext::Elbow(const SimState& s, std::array<double, 3>* p, std::array<double, 3>* v) {
  if (s.control_step != cached_step_ || s.timestamp_s != cached_time_) {
    Vector6d q = Eigen::Map<const Vector6d>(s.q.data());
    ur::ComputeForwardKinematics(model_, q, &data_);
    // Elbow = origin of DH frame 2, on the elbow joint's axis; joints 1 and 2 move it.
    const Vector3d& pe = data_.p_Bi[2];
    Vector3d ve = Vector3d::Zero();
    for (int j = 0; j < 2; ++j) {
      ve += s.qd[j] * data_.R_Bi[j].col(2).cross(pe - data_.p_Bi[j]);
    }
    elbow_p_ = {pe[0], pe[1], pe[2]};
    elbow_v_ = {ve[0], ve[1], ve[2]};
    cached_step_ = s.control_step;
    cached_time_ = s.timestamp_s;
  }
  *p = elbow_p_;
  *v = elbow_v_;
}

std::optional<OutField> ServedField(std::string_view name, const ur_io::rtde::ControllerVersion& v,
                                    FieldContext* context) {
  std::optional<ur_io::rtde::FieldInfo> info = ur_io::rtde::OutputField(name);
  if (!info || !ur_io::rtde::IsAvailable(info->availability, v)) return std::nullopt;
  const Entry* e = FindEntry(info->name);
  if (!e) return std::nullopt;  // a dictionary output without a row: caught by the tests
  OutField f;
  f.source = e->source;
  f.context = context;
  if (e->kind == FieldKind::kConstant) f.constant = &e->constant;
  if (info->name != name) f.index = TrailingIndex(name);  // a register of a range
  if (name.ends_with("32_to_63")) f.index = 32;
  return f;
}

ur_io::rtde::Value FieldValue(const OutField& f, const SimState& s,
                              const std::array<double, 6>& pose,
                              const std::array<double, 6>& tcp_speed) {
  if (f.source == Source::kConstant) return *f.constant;
  if (IsIoSource(f.source)) return IoValue(f.source, f.index, f.context->io());
  if (f.source == Source::kElbowPosition || f.source == Source::kElbowVelocity) {
    V3 p, v;
    f.context->Elbow(s, &p, &v);
    return f.source == Source::kElbowPosition ? p : v;
  }
  return StateValue(f.source, s, pose, tcp_speed, f.context->rate_hz());
}

const std::vector<FieldDoc>& FieldDocs() {
  static const std::vector<FieldDoc> kDocs = [] {
    std::vector<FieldDoc> d;
    for (const Entry& e : Entries()) d.push_back({e.name, e.kind, e.note});
    return d;
  }();
  return kDocs;
}

}  // namespace lyapac::ur_sim::detail
