#pragma once
/// URScript for joint-velocity streaming: formatting of the commands the host sends (numbers
/// only, fixed precision, no text from outside ever reaches a line) and a strict parser of
/// the one-command-per-line subset the loopback simulator accepts (ur-interface.md §2.3):
///   speedj([qd0..qd5], a[, t])      joint speeds [rad/s], leading-axis acceleration [rad/s^2]
///   stopj(a)                        decelerate joints to rest [rad/s^2]
///   servoj([q0..q5][, a, v[, t[, lookahead_time[, gain]]]])   joint position target [rad]
///   speedl([x, y, z, rx, ry, rz], a[, t[, aRot]])   tool speed [m/s, rad/s], a [m/s^2]
///   stopl(a[, aRot])                decelerate the tool to rest [m/s^2]
/// Arguments are positional decimal numbers; named arguments, variables, expressions and
/// every other statement are rejected with a reason.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include "common/enum_names.h"

namespace lyapac::ur_io::script {

/// The commands of the subset.
enum class CommandKind { kSpeedj, kStopj, kServoj, kSpeedl, kStopl };
/// The names of CommandKind values (common/enum_names.h).
inline constexpr common::EnumName<CommandKind> kCommandKindNames[] = {
    {CommandKind::kSpeedj, "speedj"}, {CommandKind::kStopj, "stopj"},
    {CommandKind::kServoj, "servoj"}, {CommandKind::kSpeedl, "speedl"},
    {CommandKind::kStopl, "stopl"},
};
std::string_view ToString(CommandKind kind);
/// Inverse of ToString; throws std::invalid_argument naming the value.
CommandKind CommandKindFromString(std::string_view name);

/// One parsed command.
struct Command {
  CommandKind kind = CommandKind::kStopj;
  /// speedj: qd [rad/s]; servoj: q [rad]; speedl: tool speed [m/s, m/s, m/s, rad/s x3].
  std::array<double, 6> vec{};
  double a = 0.0;  ///< acceleration [rad/s^2] (joint) or [m/s^2] (tool)
  double v = 0.0;  ///< servoj's (unused) speed
  double t = 0.0;  ///< duration [s]; meaningful when has_t
  bool has_t = false;
  double a_rot = 0.0;             ///< speedl/stopl rotational acceleration [rad/s^2]; 0 = same as a
  double lookahead_time_s = 0.1;  ///< servoj
  double gain = 300.0;            ///< servoj
};

/// Longest line the parser accepts, without the newline [bytes].
inline constexpr std::size_t kMaxLineLength = 1024;

/// Parses one line (without or with a trailing "\n" / "\r\n"). Returns false with *why
/// naming the problem (unknown command, wrong argument count, bad number, range) otherwise.
/// Never reads outside `line`.
bool ParseLine(std::string_view line, Command* cmd, std::string* why);

/// Digits after the decimal point in formatted numbers: 1e-6 rad/s, 1e-6 s.
inline constexpr int kDecimals = 6;
/// Largest magnitude a formatted number may have.
inline constexpr double kMaxMagnitude = 1e6;

/// A formatted line in fixed storage (formatting never allocates).
struct Line {
  std::array<char, 256> data{};
  std::size_t size = 0;
  std::string_view view() const { return {data.data(), size}; }
};

/// Formats `speedj([qd], a, t)\n`. Each number is written with kDecimals digits, rounded
/// toward zero, so a formatted joint speed never exceeds the value given. With qd_max set,
/// any |qd_i| > qd_max_i is refused. Returns false with *why (non-finite value, magnitude
/// over kMaxMagnitude, speed over the limit, a <= 0, t <= 0) and leaves *out empty.
bool FormatSpeedj(const std::array<double, 6>& qd, double a, double t,
                  const std::array<double, 6>* qd_max, Line* out, std::string* why);
/// Formats `stopj(a)\n`; false for a non-finite or non-positive a.
bool FormatStopj(double a, Line* out, std::string* why);
/// Formats `servoj([q], 0, 0, t, lookahead_time, gain)\n`.
bool FormatServoj(const std::array<double, 6>& q, double t, double lookahead_time_s, double gain,
                  Line* out, std::string* why);
/// Formats `speedl([xd], a, t)\n`.
bool FormatSpeedl(const std::array<double, 6>& xd, double a, double t, Line* out, std::string* why);
/// Formats `stopl(a)\n`.
bool FormatStopl(double a, Line* out, std::string* why);

}  // namespace lyapac::ur_io::script
