#pragma once
/// Helpers for tests that talk to the loopback simulator over TCP: start a simulator on free
/// ports, connect an RTDE client through a handshake, send script lines, wait (bounded) for
/// a condition on the data stream.

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "ur10/net/socket.h"
#include "ur10/rtde/client.h"
#include "ur10/sim/ur_sim.h"

namespace lyapac::ur10::testing {

/// A simulator on free loopback ports, stopped on destruction.
inline std::unique_ptr<sim::UrSim> StartSim(sim::UrSim::Options o = {}) {
  o.rtde_port = 0;
  o.script_port = 0;
  o.dashboard_port = 0;
  if (o.max_runtime_s == 0.0) o.max_runtime_s = 60.0;  // a hung test still ends
  // Keeps a loaded CI host from delaying the simulated controller's ticks (refused without
  // privileges: the simulator then logs a warning and runs unprivileged).
  if (o.realtime_priority == 0) o.realtime_priority = 50;
  auto s = std::make_unique<sim::UrSim>(o);
  std::string why;
  EXPECT_TRUE(s->Start(&why)) << why;
  return s;
}

/// The state fields most tests read.
inline const std::vector<std::string>& StateFields() {
  static const std::vector<std::string> f = {"timestamp",     "actual_q",     "actual_qd",
                                             "robot_mode",    "safety_mode",  "safety_status_bits",
                                             "runtime_state", "speed_scaling"};
  return f;
}

/// Connects and runs the PY-style handshake with StateFields() at the simulator's rate.
inline bool Handshake(const sim::UrSim& s, rtde::RtdeClient* c, rtde::Recipe* out,
                      std::string* why) {
  return c->Connect("127.0.0.1", s.rtde_port(), why) && c->NegotiateProtocol(why) &&
         c->SetupOutputs(StateFields(), s.options().rate_hz, out, why) && c->Start(why);
}

inline double Get(const rtde::DataPackage& p, const rtde::Recipe& r, const char* name) {
  return std::get<double>(p.values[r.IndexOf(name)]);
}
inline std::array<double, 6> GetVec(const rtde::DataPackage& p, const rtde::Recipe& r,
                                    const char* name) {
  return std::get<std::array<double, 6>>(p.values[r.IndexOf(name)]);
}
inline std::int32_t GetInt(const rtde::DataPackage& p, const rtde::Recipe& r, const char* name) {
  return std::get<std::int32_t>(p.values[r.IndexOf(name)]);
}

/// Receives until pred(package) holds or timeout_s passes; false on timeout or error.
inline bool ReceiveUntil(rtde::RtdeClient* c, double timeout_s,
                         const std::function<bool(const rtde::DataPackage&)>& pred,
                         rtde::DataPackage* last = nullptr) {
  auto deadline = std::chrono::steady_clock::now() +
                  std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  rtde::DataPackage p;
  while (std::chrono::steady_clock::now() < deadline) {
    int skipped = 0;
    std::string why;
    auto st = c->ReceiveLatest(0.5, &p, &skipped, &why);
    if (st == rtde::RtdeClient::Receive::kTimeout) continue;
    if (st != rtde::RtdeClient::Receive::kData) return false;
    if (pred(p)) {
      if (last) *last = p;
      return true;
    }
  }
  return false;
}

/// A script-port connection.
class ScriptConnection {
 public:
  bool Connect(std::uint16_t port, std::string* why) {
    return net::ConnectTcp("127.0.0.1", port, 1.0, &sock_, why);
  }
  bool Send(const std::string& line) {
    std::string why;
    return net::SendAll(sock_, line, 1.0, &why) == net::IoStatus::kOk;
  }
  net::Socket& socket() { return sock_; }

 private:
  net::Socket sock_;
};

/// Waits (bounded) until the simulator's script log holds n entries.
inline bool WaitForLog(const sim::UrSim& s, std::size_t n, double timeout_s = 2.0) {
  auto deadline = std::chrono::steady_clock::now() +
                  std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  while (std::chrono::steady_clock::now() < deadline) {
    if (s.script_log().size() >= n) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

}  // namespace lyapac::ur10::testing
