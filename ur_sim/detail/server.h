#pragma once
// Internal to ur_sim (not public API): what the three port servers (RTDE, script, dashboard)
// share: a listener, the accept loop, the connection list, poll entries and closing.

#include <poll.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "ur_io/net/socket.h"
#include "ur_sim/detail/clock.h"

namespace lyapac::ur_sim::detail {

// One listening port of the simulator, as the event loop drives it.
// Threads: event-loop thread only (Listen runs on the starting thread before the loop).
class Server {
 public:
  virtual ~Server() = default;

  // Binds the listener; *bound receives the port (useful with port 0). False with *why.
  bool Listen(const std::string& address, std::uint16_t port, std::uint16_t* bound,
              std::string* why) {
    return ur_io::net::ListenTcp(address, port, &listener_, bound, why);
  }
  int listener_fd() const { return listener_.fd(); }

  // Accepts every pending connection.
  virtual void AcceptPending() = 0;
  // Appends one poll entry per connection; returns how many.
  virtual std::size_t AppendPollFds(std::vector<pollfd>* fds) const = 0;
  // Serves the connections polled by the last AppendPollFds (fds: their entries, in order).
  virtual void Serve(std::span<const pollfd> fds) = 0;
  // Closes every connection (the listener stays).
  virtual void CloseConnections(const std::string& reason) = 0;
  // Forgets the closed connections.
  virtual void Reap() = 0;

 protected:
  ur_io::net::Socket listener_;
};

// What every connection has.
struct Connection {
  int id = 0;  // 1, 2, ... per port
  ur_io::net::Socket sock;
  std::string peer;
  bool closing = false;
};

// A server of connections of type Conn (derived from Connection); logs "<kind>[<id>] ...".
template <typename Conn>
class PortServer : public Server {
 public:
  PortServer(SimClock* clock, const char* kind) : clock_(clock), kind_(kind) {}

  void AcceptPending() override {
    ur_io::net::Socket s;
    std::string peer;
    while (ur_io::net::Accept(listener_, &s, &peer)) {
      auto c = std::make_unique<Conn>();
      c->id = next_id_++;
      c->sock = std::move(s);
      c->peer = peer;
      Log(*c, "connected from " + peer);
      conns_.push_back(std::move(c));
      OnAccepted(conns_.back().get());
    }
  }

  std::size_t AppendPollFds(std::vector<pollfd>* fds) const override {
    for (const auto& c : conns_) fds->push_back({c->sock.fd(), PollEvents(*c), 0});
    return conns_.size();
  }

  void Serve(std::span<const pollfd> fds) override {
    for (std::size_t i = 0; i < fds.size() && i < conns_.size(); ++i) {
      if (fds[i].revents) ServeConnection(conns_[i].get(), fds[i].revents);
    }
  }

  void CloseConnections(const std::string& reason) override {
    for (auto& c : conns_) Close(c.get(), reason);
  }

  void Reap() override {
    conns_.erase(
        std::remove_if(conns_.begin(), conns_.end(), [](const auto& c) { return c->closing; }),
        conns_.end());
  }

 protected:
  // Closes one connection (idempotent).
  void Close(Conn* c, const std::string& reason) {
    if (c->closing) return;
    c->closing = true;
    OnClosing(c);
    Log(*c, "closed: " + reason);
    c->sock.Close();
  }
  // Logs "<kind>[<id>] <text>".
  void Log(const Conn& c, const std::string& text) const {
    clock_->Log(std::string(kind_) + "[" + std::to_string(c.id) + "] " + text);
  }

  // Hooks: a new connection (already in conns_), one about to close, the poll events of one,
  // and serving one whose poll entry reported revents.
  virtual void OnAccepted(Conn*) {}
  virtual void OnClosing(Conn*) {}
  virtual short PollEvents(const Conn&) const { return POLLIN; }
  virtual void ServeConnection(Conn* c, short revents) = 0;

  SimClock* const clock_;
  const char* const kind_;
  std::vector<std::unique_ptr<Conn>> conns_;

 private:
  int next_id_ = 1;
};

}  // namespace lyapac::ur_sim::detail
