#pragma once
/// Fault injection plan of the loopback UR simulator. A spec is a comma-separated list of
/// KIND@TIME[:ARG]; TIME is seconds after the first RTDE START the simulator accepts (so a
/// plan does not depend on how long a client takes to connect), written "2s", "1.5s",
/// "300ms" or a bare number of seconds:
///   disconnect@T          drop every RTDE, script and dashboard connection (listeners stay)
///   stale@T[:DUR]         keep streaming, but repeat the state of time T (DUR, default: to the
///   end) delay@T:D             hold every data package for D, then deliver the backlog at once
///   lose@T:N              drop the next N data packages (N a positive integer)
///   protective-stop@T     enter a protective stop, reported through safety_mode
///   program-stop@T        the operator stops the program (pendant or dashboard)
///   slider@T:F            the speed slider moves to F in [0, 1] (speed_scaling follows)
///   reduced@T[:F]         safety mode REDUCED (a safety input or plane): motion goes on, every
///                         speed scaled by F in (0, 1] (default 0.5, assumed: the real scaling
///                         depends on the reduced limits and the motion), in speed_scaling
/// Examples: "disconnect@2s", "stale@1s", "delay@1s:20ms", "protective-stop@3s".

#include <string>
#include <string_view>
#include <vector>

#include "common/enum_names.h"

namespace lyapac::ur_sim {

/// What a fault does.
/// program-stop: the operator stops the program (pendant or dashboard); slider: the speed slider
/// moves to a fraction (speed_scaling follows it); reduced: safety mode REDUCED with a speed
/// scaling.
enum class FaultKind {
  kDisconnect,
  kStale,
  kDelay,
  kLose,
  kProtectiveStop,
  kProgramStop,
  kSlider,
  kReduced
};
/// The names of FaultKind values (common/enum_names.h).
inline constexpr common::EnumName<FaultKind> kFaultKindNames[] = {
    {FaultKind::kDisconnect, "disconnect"},
    {FaultKind::kStale, "stale"},
    {FaultKind::kDelay, "delay"},
    {FaultKind::kLose, "lose"},
    {FaultKind::kProtectiveStop, "protective-stop"},
    {FaultKind::kProgramStop, "program-stop"},
    {FaultKind::kSlider, "slider"},
    {FaultKind::kReduced, "reduced"},
};
std::string_view ToString(FaultKind kind);
/// Inverse of ToString; throws std::invalid_argument naming the value.
FaultKind FaultKindFromString(std::string_view name);

/// One scheduled fault.
struct Fault {
  FaultKind kind = FaultKind::kDisconnect;
  double at_s = 0.0;        ///< seconds after the first START
  double duration_s = 0.0;  ///< stale: how long (0 = to the end); delay: the hold time
  int count = 0;            ///< lose: packages to drop
  double fraction = 1.0;    ///< slider: the new fraction in [0, 1]; reduced: the scaling
};
/// "delay@1s:20ms"-style text of a fault.
std::string ToString(const Fault& fault);

/// Parses a spec; throws std::invalid_argument("--fault: ...") naming the bad item.
std::vector<Fault> ParseFaults(std::string_view spec);

}  // namespace lyapac::ur_sim
