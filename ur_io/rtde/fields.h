#pragma once
/// The RTDE field dictionary: name -> type of the controller's output and input fields
/// (ur-interface.md §1.6, §1.7). Used by servers to answer setup requests and by clients to
/// check a setup reply against what they asked for.

#include <optional>
#include <string_view>

#include "ur_io/rtde/codec.h"

namespace lyapac::ur_io::rtde {

/// Type of an output field (controller -> client), or nullopt when the name is not an RTDE
/// output of the supported software versions.
std::optional<DataType> OutputFieldType(std::string_view name);
/// Type of an input field (client -> controller), or nullopt.
std::optional<DataType> InputFieldType(std::string_view name);

/// robot_mode values (§1.6).
enum class RobotMode : int {
  kNoController = -1,
  kDisconnected = 0,
  kConfirmSafety = 1,
  kBooting = 2,
  kPowerOff = 3,
  kPowerOn = 4,
  kIdle = 5,
  kBackdrive = 6,
  kRunning = 7,
  kUpdatingFirmware = 8,
};
/// "NO_CONTROLLER", ..., "RUNNING" (the dashboard's spelling).
std::string_view ToString(RobotMode mode);

/// safety_mode values (§1.6).
enum class SafetyMode : int {
  kNormal = 1,
  kReduced = 2,
  kProtectiveStop = 3,
  kRecovery = 4,
  kSafeguardStop = 5,
  kSystemEmergencyStop = 6,
  kRobotEmergencyStop = 7,
  kViolation = 8,
  kFault = 9,
};
/// "NORMAL", "REDUCED", "PROTECTIVE_STOP", ...
std::string_view ToString(SafetyMode mode);

/// runtime_state values (§1.6).
enum class RuntimeState : unsigned {
  kStopping = 0,
  kStopped = 1,
  kPlaying = 2,
  kPausing = 3,
  kPaused = 4,
  kResuming = 5,
};
/// "STOPPING", "STOPPED", "PLAYING", ...
std::string_view ToString(RuntimeState state);

/// safety_status_bits bit numbers (§1.6).
inline constexpr unsigned kSafetyBitNormal = 0;
inline constexpr unsigned kSafetyBitReduced = 1;
inline constexpr unsigned kSafetyBitProtectiveStopped = 2;
inline constexpr unsigned kSafetyBitStoppedDueToSafety = 10;
/// robot_status_bits bit numbers (§1.6).
inline constexpr unsigned kRobotBitPowerOn = 0;
inline constexpr unsigned kRobotBitProgramRunning = 1;

}  // namespace lyapac::ur_io::rtde
