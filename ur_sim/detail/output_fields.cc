#include "ur_sim/detail/output_fields.h"

#include <cstdint>
#include <map>

#include "ur_io/rtde/fields.h"

namespace lyapac::ur_sim::detail {

using ur_io::rtde::RobotMode;
using ur_io::rtde::RuntimeState;
using ur_io::rtde::SafetyMode;

std::optional<OutField> ServedField(std::string_view name) {
  static const std::map<std::string_view, OutField> kServed = {
      {"timestamp", OutField::kTimestamp},
      {"target_q", OutField::kTargetQ},
      {"target_qd", OutField::kTargetQd},
      {"target_qdd", OutField::kTargetQdd},
      {"actual_q", OutField::kActualQ},
      {"actual_qd", OutField::kActualQd},
      {"actual_TCP_pose", OutField::kActualTcpPose},
      {"target_TCP_pose", OutField::kTargetTcpPose},
      {"actual_TCP_speed", OutField::kActualTcpSpeed},
      {"target_TCP_speed", OutField::kTargetTcpSpeed},
      {"robot_mode", OutField::kRobotMode},
      {"safety_mode", OutField::kSafetyMode},
      {"safety_status", OutField::kSafetyStatus},
      {"runtime_state", OutField::kRuntimeState},
      {"robot_status_bits", OutField::kRobotStatusBits},
      {"safety_status_bits", OutField::kSafetyStatusBits},
      {"speed_scaling", OutField::kSpeedScaling},
      {"target_speed_fraction", OutField::kTargetSpeedFraction},
      {"control_step", OutField::kControlStep},
  };
  auto it = kServed.find(name);
  if (it == kServed.end()) return std::nullopt;
  return it->second;
}

ur_io::rtde::Value FieldValue(OutField f, const SimState& s, const std::array<double, 6>& pose,
                              const std::array<double, 6>& tcp_speed) {
  switch (f) {
    case OutField::kTimestamp:
      return s.timestamp_s;
    case OutField::kTargetQ:
    case OutField::kActualQ:
      return s.q;
    case OutField::kTargetQd:
    case OutField::kActualQd:
      return s.qd;
    case OutField::kTargetQdd:
      return s.qdd;
    case OutField::kActualTcpPose:
    case OutField::kTargetTcpPose:
      return pose;
    case OutField::kActualTcpSpeed:
    case OutField::kTargetTcpSpeed:
      return tcp_speed;
    case OutField::kRobotMode:
      return static_cast<std::int32_t>(s.robot_mode);
    case OutField::kSafetyMode:
    case OutField::kSafetyStatus:
      return static_cast<std::int32_t>(s.safety_mode);
    case OutField::kRuntimeState:
      return static_cast<std::uint32_t>(s.runtime_state);
    case OutField::kRobotStatusBits: {
      std::uint32_t bits = 0;
      if (s.robot_mode == RobotMode::kIdle || s.robot_mode == RobotMode::kRunning ||
          s.robot_mode == RobotMode::kPowerOn) {
        bits |= 1u << ur_io::rtde::kRobotBitPowerOn;
      }
      if (s.runtime_state == RuntimeState::kPlaying)
        bits |= 1u << ur_io::rtde::kRobotBitProgramRunning;
      return bits;
    }
    case OutField::kSafetyStatusBits: {
      std::uint32_t bits = 0;
      if (s.safety_mode == SafetyMode::kNormal) bits |= 1u << ur_io::rtde::kSafetyBitNormal;
      if (s.safety_mode == SafetyMode::kProtectiveStop) {
        bits |= (1u << ur_io::rtde::kSafetyBitProtectiveStopped) |
                (1u << ur_io::rtde::kSafetyBitStoppedDueToSafety);
      }
      return bits;
    }
    case OutField::kSpeedScaling:
    case OutField::kTargetSpeedFraction:
      return s.speed_fraction;
    case OutField::kControlStep:
      return static_cast<std::uint64_t>(s.control_step);
  }
  return 0.0;
}

}  // namespace lyapac::ur_sim::detail
