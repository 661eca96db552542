#pragma once
// Internal to ur_sim (not public API): the RTDE output fields the simulator models.

#include <array>
#include <optional>
#include <string_view>

#include "ur_io/rtde/codec.h"
#include "ur_sim/ur_sim.h"

namespace lyapac::ur_sim::detail {

// Output fields the simulator models (the list in ur_sim.h).
enum class OutField {
  kTimestamp,
  kTargetQ,
  kTargetQd,
  kTargetQdd,
  kActualQ,
  kActualQd,
  kActualTcpPose,
  kTargetTcpPose,
  kActualTcpSpeed,
  kTargetTcpSpeed,
  kRobotMode,
  kSafetyMode,
  kSafetyStatus,
  kRuntimeState,
  kRobotStatusBits,
  kSafetyStatusBits,
  kSpeedScaling,
  kTargetSpeedFraction,
  kControlStep,
};

// The modelled field of an RTDE output name; nullopt for a field the simulator does not serve.
std::optional<OutField> ServedField(std::string_view name);

// The value of a field in state s, whose tool pose and twist (base frame) are given.
ur_io::rtde::Value FieldValue(OutField f, const SimState& s, const std::array<double, 6>& pose,
                              const std::array<double, 6>& tcp_speed);

}  // namespace lyapac::ur_sim::detail
