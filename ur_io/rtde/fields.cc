#include "ur_io/rtde/fields.h"

#include <array>
#include <charconv>
#include <string>
#include <utility>

namespace lyapac::ur_io::rtde {

namespace {

struct Field {
  std::string_view name;
  DataType type;
};

constexpr std::array kOutputs = {
    Field{"timestamp", DataType::kDouble},
    Field{"target_q", DataType::kVector6d},
    Field{"target_qd", DataType::kVector6d},
    Field{"target_qdd", DataType::kVector6d},
    Field{"target_current", DataType::kVector6d},
    Field{"target_moment", DataType::kVector6d},
    Field{"actual_q", DataType::kVector6d},
    Field{"actual_qd", DataType::kVector6d},
    Field{"actual_current", DataType::kVector6d},
    Field{"joint_control_output", DataType::kVector6d},
    Field{"actual_TCP_pose", DataType::kVector6d},
    Field{"actual_TCP_speed", DataType::kVector6d},
    Field{"actual_TCP_force", DataType::kVector6d},
    Field{"target_TCP_pose", DataType::kVector6d},
    Field{"target_TCP_speed", DataType::kVector6d},
    Field{"actual_digital_input_bits", DataType::kUint64},
    Field{"joint_temperatures", DataType::kVector6d},
    Field{"actual_execution_time", DataType::kDouble},
    Field{"robot_mode", DataType::kInt32},
    Field{"joint_mode", DataType::kVector6Int32},
    Field{"safety_mode", DataType::kInt32},
    Field{"safety_status", DataType::kInt32},
    Field{"actual_tool_accelerometer", DataType::kVector3d},
    Field{"speed_scaling", DataType::kDouble},
    Field{"target_speed_fraction", DataType::kDouble},
    Field{"actual_momentum", DataType::kDouble},
    Field{"actual_main_voltage", DataType::kDouble},
    Field{"actual_robot_voltage", DataType::kDouble},
    Field{"actual_robot_current", DataType::kDouble},
    Field{"actual_joint_voltage", DataType::kVector6d},
    Field{"actual_digital_output_bits", DataType::kUint64},
    Field{"runtime_state", DataType::kUint32},
    Field{"elbow_position", DataType::kVector3d},
    Field{"elbow_velocity", DataType::kVector3d},
    Field{"robot_status_bits", DataType::kUint32},
    Field{"safety_status_bits", DataType::kUint32},
    Field{"output_bit_registers0_to_31", DataType::kUint32},
    Field{"output_bit_registers32_to_63", DataType::kUint32},
    Field{"control_step", DataType::kUint64},
};

constexpr std::array kInputs = {
    Field{"speed_slider_mask", DataType::kUint32},
    Field{"speed_slider_fraction", DataType::kDouble},
    Field{"standard_digital_output_mask", DataType::kUint8},
    Field{"standard_digital_output", DataType::kUint8},
    Field{"configurable_digital_output_mask", DataType::kUint8},
    Field{"configurable_digital_output", DataType::kUint8},
    Field{"tool_digital_output_mask", DataType::kUint8},
    Field{"tool_digital_output", DataType::kUint8},
    Field{"standard_analog_output_mask", DataType::kUint8},
    Field{"standard_analog_output_type", DataType::kUint8},
    Field{"standard_analog_output_0", DataType::kDouble},
    Field{"standard_analog_output_1", DataType::kDouble},
    Field{"external_force_torque", DataType::kVector6d},
    Field{"input_bit_registers0_to_31", DataType::kUint32},
    Field{"input_bit_registers32_to_63", DataType::kUint32},
};

// Parses "<prefix><X>" with X a decimal in [lo, hi]; false for anything else (no leading
// zeros except "0", no sign).
bool RegisterIndex(std::string_view name, std::string_view prefix, int lo, int hi) {
  if (name.substr(0, prefix.size()) != prefix) return false;
  std::string_view digits = name.substr(prefix.size());
  if (digits.empty() || digits.size() > 3 || (digits.size() > 1 && digits[0] == '0')) return false;
  int x = -1;
  auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
  if (ec != std::errc() || p != digits.data() + digits.size()) return false;
  return x >= lo && x <= hi;
}

}  // namespace

std::optional<DataType> OutputFieldType(std::string_view name) {
  for (const Field& f : kOutputs) {
    if (f.name == name) return f.type;
  }
  if (RegisterIndex(name, "output_int_register_", 0, 47)) return DataType::kInt32;
  if (RegisterIndex(name, "output_double_register_", 0, 47)) return DataType::kDouble;
  if (RegisterIndex(name, "output_bit_register_", 64, 127)) return DataType::kBool;
  return std::nullopt;
}

std::optional<DataType> InputFieldType(std::string_view name) {
  for (const Field& f : kInputs) {
    if (f.name == name) return f.type;
  }
  if (RegisterIndex(name, "input_int_register_", 0, 47)) return DataType::kInt32;
  if (RegisterIndex(name, "input_double_register_", 0, 47)) return DataType::kDouble;
  if (RegisterIndex(name, "input_bit_register_", 64, 127)) return DataType::kBool;
  return std::nullopt;
}

std::string_view ToString(RobotMode mode) {
  switch (mode) {
    case RobotMode::kNoController:
      return "NO_CONTROLLER";
    case RobotMode::kDisconnected:
      return "DISCONNECTED";
    case RobotMode::kConfirmSafety:
      return "CONFIRM_SAFETY";
    case RobotMode::kBooting:
      return "BOOTING";
    case RobotMode::kPowerOff:
      return "POWER_OFF";
    case RobotMode::kPowerOn:
      return "POWER_ON";
    case RobotMode::kIdle:
      return "IDLE";
    case RobotMode::kBackdrive:
      return "BACKDRIVE";
    case RobotMode::kRunning:
      return "RUNNING";
    case RobotMode::kUpdatingFirmware:
      return "UPDATING_FIRMWARE";
  }
  return "UNKNOWN";
}

std::string_view ToString(SafetyMode mode) {
  switch (mode) {
    case SafetyMode::kNormal:
      return "NORMAL";
    case SafetyMode::kReduced:
      return "REDUCED";
    case SafetyMode::kProtectiveStop:
      return "PROTECTIVE_STOP";
    case SafetyMode::kRecovery:
      return "RECOVERY";
    case SafetyMode::kSafeguardStop:
      return "SAFEGUARD_STOP";
    case SafetyMode::kSystemEmergencyStop:
      return "SYSTEM_EMERGENCY_STOP";
    case SafetyMode::kRobotEmergencyStop:
      return "ROBOT_EMERGENCY_STOP";
    case SafetyMode::kViolation:
      return "VIOLATION";
    case SafetyMode::kFault:
      return "FAULT";
  }
  return "UNKNOWN";
}

std::string_view ToString(RuntimeState state) {
  switch (state) {
    case RuntimeState::kStopping:
      return "STOPPING";
    case RuntimeState::kStopped:
      return "STOPPED";
    case RuntimeState::kPlaying:
      return "PLAYING";
    case RuntimeState::kPausing:
      return "PAUSING";
    case RuntimeState::kPaused:
      return "PAUSED";
    case RuntimeState::kResuming:
      return "RESUMING";
  }
  return "UNKNOWN";
}

}  // namespace lyapac::ur_io::rtde
