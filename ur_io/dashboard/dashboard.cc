#include "ur_io/dashboard/dashboard.h"

#include <array>
#include <cctype>
#include <chrono>

namespace lyapac::ur_io::dashboard {

namespace {

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

struct Entry {
  Request request;
  std::string_view text;
};

constexpr std::array kTable = {
    Entry{Request::kPowerOn, "power on"},
    Entry{Request::kPowerOff, "power off"},
    Entry{Request::kBrakeRelease, "brake release"},
    Entry{Request::kUnlockProtectiveStop, "unlock protective stop"},
    Entry{Request::kCloseSafetyPopup, "close safety popup"},
    Entry{Request::kRestartSafety, "restart safety"},
    Entry{Request::kPlay, "play"},
    Entry{Request::kStop, "stop"},
    Entry{Request::kPause, "pause"},
    Entry{Request::kLoad, "load"},
    Entry{Request::kRobotMode, "robotmode"},
    Entry{Request::kSafetyMode, "safetymode"},
    Entry{Request::kSafetyStatus, "safetystatus"},
    Entry{Request::kProgramState, "programState"},
    Entry{Request::kRunning, "running"},
    Entry{Request::kPolyscopeVersion, "PolyscopeVersion"},
    Entry{Request::kGetRobotModel, "get robot model"},
    Entry{Request::kGetSerialNumber, "get serial number"},
    Entry{Request::kIsInRemoteControl, "is in remote control"},
    Entry{Request::kQuit, "quit"},
    Entry{Request::kShutdown, "shutdown"},
};

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' '))
    s.remove_suffix(1);
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  return s;
}

bool EqualsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

}  // namespace

std::string_view ToString(Request request) {
  for (const Entry& e : kTable) {
    if (e.request == request) return e.text;
  }
  return "unknown";
}

std::optional<ParsedRequest> ParseRequest(std::string_view line) {
  line = Trim(line);
  if (line.substr(0, 5) == "load ") {
    std::string_view arg = Trim(line.substr(5));
    if (arg.empty()) return std::nullopt;
    return ParsedRequest{Request::kLoad, std::string(arg)};
  }
  for (const Entry& e : kTable) {
    if (e.request == Request::kLoad) continue;
    bool match = (e.request == Request::kProgramState || e.request == Request::kPolyscopeVersion)
                     ? EqualsNoCase(line, e.text)
                     : line == e.text;
    if (match) return ParsedRequest{e.request, {}};
  }
  return std::nullopt;
}

bool DashboardClient::ReadLine(double timeout_s, std::string* line, std::string* why) {
  auto deadline = std::chrono::steady_clock::now() +
                  std::chrono::microseconds(static_cast<long long>(timeout_s * 1e6));
  while (true) {
    std::size_t nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      *line = buffer_.substr(0, nl);
      if (!line->empty() && line->back() == '\r') line->pop_back();
      buffer_.erase(0, nl + 1);
      return true;
    }
    if (buffer_.size() > 4096) return Fail(why, "dashboard: reply line longer than 4096 bytes");
    double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0.0)
      return Fail(why, "dashboard: no reply within " + std::to_string(timeout_s) + " s");
    std::array<std::uint8_t, 512> chunk;
    std::size_t got = 0;
    net::IoStatus st = net::RecvSome(socket_, chunk, left, &got, why);
    if (st == net::IoStatus::kTimeout) continue;
    if (st != net::IoStatus::kOk) {
      if (why) *why = "dashboard: " + *why;
      return false;
    }
    buffer_.append(reinterpret_cast<const char*>(chunk.data()), got);
  }
}

bool DashboardClient::Connect(const std::string& host, std::uint16_t port, double timeout_s,
                              std::string* why) {
  buffer_.clear();
  if (!net::ConnectTcp(host, port, timeout_s, &socket_, why)) return false;
  std::string banner;
  if (!ReadLine(timeout_s, &banner, why)) return false;
  if (banner.rfind("Connected: Universal Robots Dashboard Server", 0) != 0) {
    socket_.Close();
    return Fail(why, "dashboard: unexpected banner '" + banner + "'");
  }
  return true;
}

bool DashboardClient::Send(std::string_view command, double timeout_s, std::string* reply,
                           std::string* why) {
  if (command.empty() || command.size() > 1024) {
    return Fail(why, "dashboard command: expected 1..1024 characters");
  }
  for (char c : command) {
    unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7f) {
      return Fail(why, "dashboard command: expected one line of printable ASCII");
    }
  }
  std::string line(command);
  line += '\n';
  if (net::SendAll(socket_, line, timeout_s, why) != net::IoStatus::kOk) {
    if (why) *why = "dashboard: " + *why;
    return false;
  }
  return ReadLine(timeout_s, reply, why);
}

}  // namespace lyapac::ur_io::dashboard
