#pragma once
/// Dashboard server protocol (port 29999, ur-interface.md §2.6): line-based ASCII, one
/// request line -> one reply line, a banner on connect. The request parser is shared by the
/// loopback simulator; the client is what hosts use to query and recover the arm.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "ur_io/net/socket.h"

namespace lyapac::ur_io::dashboard {

/// The banner the server sends on connect.
inline constexpr std::string_view kBanner = "Connected: Universal Robots Dashboard Server";

/// The commands of the common subset (§2.6).
enum class Request {
  kPowerOn,
  kPowerOff,
  kBrakeRelease,
  kUnlockProtectiveStop,
  kCloseSafetyPopup,
  kRestartSafety,
  kPlay,
  kStop,
  kPause,
  kLoad,  ///< takes an argument: the program file
  kRobotMode,
  kSafetyMode,
  kSafetyStatus,
  kProgramState,
  kRunning,
  kPolyscopeVersion,
  kGetRobotModel,
  kGetSerialNumber,
  kIsInRemoteControl,
  kQuit,
  kShutdown,
};
/// The command text, e.g. "unlock protective stop", "robotmode", "load".
std::string_view ToString(Request request);

/// A parsed request line.
struct ParsedRequest {
  Request request = Request::kRobotMode;
  std::string argument;  ///< kLoad: the file name; empty otherwise
};

/// Parses one request line (trailing "\n" / "\r\n" allowed, surrounding spaces ignored,
/// matching is exact as the server does it, except "programState"/"PolyscopeVersion" are
/// matched case-insensitively). nullopt for an unknown command.
std::optional<ParsedRequest> ParseRequest(std::string_view line);

/// A dashboard connection.
class DashboardClient {
 public:
  /// Connects and reads the banner; false with *why (also when the banner is not the
  /// dashboard's).
  bool Connect(const std::string& host, std::uint16_t port, double timeout_s, std::string* why);
  /// Sends one command and reads one reply line (without the newline). The command must be a
  /// single line of printable ASCII; anything else is refused before it is sent.
  bool Send(std::string_view command, double timeout_s, std::string* reply, std::string* why);
  void Close() { socket_.Close(); }
  bool connected() const { return socket_.valid(); }

 private:
  bool ReadLine(double timeout_s, std::string* line, std::string* why);

  net::Socket socket_;
  std::string buffer_;
};

}  // namespace lyapac::ur_io::dashboard
