#pragma once
/// Minimal POSIX TCP helpers for the UR interface: an owning socket, connect with a timeout,
/// listen, and send/receive bounded by a timeout. IPv4 only (the UR controller is IPv4).
/// Outcomes are status values with a reason; nothing here throws or raises SIGPIPE.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace lyapac::ur_io::net {

/// An owning file descriptor; closed on destruction. Move-only.
class Socket {
 public:
  Socket() = default;
  explicit Socket(int fd) : fd_(fd) {}
  ~Socket() { Close(); }
  Socket(Socket&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  Socket& operator=(Socket&& other) noexcept;
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;

  int fd() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  /// Closes the descriptor (idempotent).
  void Close();

 private:
  int fd_ = -1;
};

/// Result of an I/O call.
enum class IoStatus { kOk, kTimeout, kClosed, kError };
/// "ok", "timeout", "closed", "error".
const char* ToString(IoStatus status);

/// Connects to host:port (a dotted IPv4 address or a resolvable name) within timeout_s;
/// sets TCP_NODELAY. False with *why ("connect to 127.0.0.1:30004: Connection refused").
bool ConnectTcp(const std::string& host, std::uint16_t port, double timeout_s, Socket* out,
                std::string* why);

/// Listens on bind_address:port (port 0 picks a free port, written to *bound_port) with
/// SO_REUSEADDR and a non-blocking descriptor.
bool ListenTcp(const std::string& bind_address, std::uint16_t port, Socket* out,
               std::uint16_t* bound_port, std::string* why);

/// Accepts one pending connection from a non-blocking listener; the accepted socket is
/// non-blocking with TCP_NODELAY. False when none is pending or on error.
bool Accept(const Socket& listener, Socket* out, std::string* peer);

/// Sends every byte within timeout_s (poll for writability between partial sends).
IoStatus SendAll(const Socket& socket, std::span<const std::uint8_t> data, double timeout_s,
                 std::string* why);
/// Sends a string within timeout_s.
IoStatus SendAll(const Socket& socket, std::string_view data, double timeout_s, std::string* why);

/// Waits up to timeout_s for data and reads at most buf.size() bytes into buf (*got).
/// kClosed when the peer closed the connection.
IoStatus RecvSome(const Socket& socket, std::span<std::uint8_t> buf, double timeout_s,
                  std::size_t* got, std::string* why);

/// Reads whatever is pending without waiting and discards it (for peers that stream state
/// we do not use). kClosed when the peer closed.
IoStatus Drain(const Socket& socket, std::string* why);

/// Makes a descriptor non-blocking.
bool SetNonBlocking(int fd);

}  // namespace lyapac::ur_io::net
