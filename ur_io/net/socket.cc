#include "ur_io/net/socket.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

namespace lyapac::ur_io::net {

namespace {

using Clock = std::chrono::steady_clock;

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

int RemainingMs(Clock::time_point deadline) {
  auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
  if (left.count() <= 0) return 0;
  return static_cast<int>((left.count() + 999) / 1000);
}

Clock::time_point Deadline(double timeout_s) {
  if (!(timeout_s > 0.0)) return Clock::now();
  return Clock::now() + std::chrono::microseconds(static_cast<long long>(timeout_s * 1e6));
}

// poll for `events` until deadline; 1 ready, 0 timeout, -1 error.
int WaitFor(int fd, short events, Clock::time_point deadline) {
  while (true) {
    pollfd p{fd, events, 0};
    int r = ::poll(&p, 1, RemainingMs(deadline));
    if (r < 0 && errno == EINTR) {
      if (Clock::now() >= deadline) return 0;
      continue;
    }
    if (r < 0) return -1;
    if (r == 0) return 0;
    return 1;
  }
}

bool Resolve(const std::string& host, std::uint16_t port, sockaddr_in* addr, std::string* why) {
  std::memset(addr, 0, sizeof(*addr));
  addr->sin_family = AF_INET;
  addr->sin_port = htons(port);
  if (::inet_pton(AF_INET, host.c_str(), &addr->sin_addr) == 1) return true;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  int rc = ::getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || !res) {
    return Fail(why, "resolve '" + host + "': " + ::gai_strerror(rc));
  }
  addr->sin_addr = reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr;
  ::freeaddrinfo(res);
  return true;
}

void SetNoDelay(int fd) {
  int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
}

}  // namespace

Socket& Socket::operator=(Socket&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

void Socket::Close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

const char* ToString(IoStatus status) {
  switch (status) {
    case IoStatus::kOk:
      return "ok";
    case IoStatus::kTimeout:
      return "timeout";
    case IoStatus::kClosed:
      return "closed";
    case IoStatus::kError:
      return "error";
  }
  return "unknown";
}

bool SetNonBlocking(int fd) {
  int flags = ::fcntl(fd, F_GETFL, 0);
  return flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
}

bool ConnectTcp(const std::string& host, std::uint16_t port, double timeout_s, Socket* out,
                std::string* why) {
  const std::string where = host + ":" + std::to_string(port);
  sockaddr_in addr;
  if (!Resolve(host, port, &addr, why)) return false;
  Socket s(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!s.valid()) return Fail(why, Errno("socket"));
  if (!SetNonBlocking(s.fd())) return Fail(why, Errno("fcntl"));
  int rc = ::connect(s.fd(), reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  if (rc != 0 && errno != EINPROGRESS) return Fail(why, Errno("connect to " + where));
  if (rc != 0) {
    int w = WaitFor(s.fd(), POLLOUT, Deadline(timeout_s));
    if (w == 0)
      return Fail(why,
                  "connect to " + where + ": timed out after " + std::to_string(timeout_s) + " s");
    if (w < 0) return Fail(why, Errno("connect to " + where));
    int err = 0;
    socklen_t len = sizeof(err);
    ::getsockopt(s.fd(), SOL_SOCKET, SO_ERROR, &err, &len);
    if (err != 0) {
      errno = err;
      return Fail(why, Errno("connect to " + where));
    }
  }
  SetNoDelay(s.fd());
  *out = std::move(s);
  return true;
}

bool ListenTcp(const std::string& bind_address, std::uint16_t port, Socket* out,
               std::uint16_t* bound_port, std::string* why) {
  const std::string where = bind_address + ":" + std::to_string(port);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  if (::inet_pton(AF_INET, bind_address.c_str(), &addr.sin_addr) != 1) {
    return Fail(why, "bind address: expected a dotted IPv4 address, got '" + bind_address + "'");
  }
  Socket s(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!s.valid()) return Fail(why, Errno("socket"));
  int one = 1;
  ::setsockopt(s.fd(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (::bind(s.fd(), reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    return Fail(why, Errno("bind " + where));
  }
  if (::listen(s.fd(), 16) != 0) return Fail(why, Errno("listen " + where));
  if (!SetNonBlocking(s.fd())) return Fail(why, Errno("fcntl"));
  if (bound_port) {
    sockaddr_in got{};
    socklen_t len = sizeof(got);
    ::getsockname(s.fd(), reinterpret_cast<sockaddr*>(&got), &len);
    *bound_port = ntohs(got.sin_port);
  }
  *out = std::move(s);
  return true;
}

bool Accept(const Socket& listener, Socket* out, std::string* peer) {
  sockaddr_in addr{};
  socklen_t len = sizeof(addr);
  int fd = ::accept4(listener.fd(), reinterpret_cast<sockaddr*>(&addr), &len,
                     SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (fd < 0) return false;
  SetNoDelay(fd);
  if (peer) {
    char buf[INET_ADDRSTRLEN] = {};
    ::inet_ntop(AF_INET, &addr.sin_addr, buf, sizeof(buf));
    *peer = std::string(buf) + ":" + std::to_string(ntohs(addr.sin_port));
  }
  *out = Socket(fd);
  return true;
}

IoStatus SendAll(const Socket& socket, std::span<const std::uint8_t> data, double timeout_s,
                 std::string* why) {
  if (!socket.valid()) {
    Fail(why, "send: socket not connected");
    return IoStatus::kClosed;
  }
  Clock::time_point deadline = Deadline(timeout_s);
  std::size_t sent = 0;
  while (sent < data.size()) {
    ssize_t n =
        ::send(socket.fd(), data.data() + sent, data.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      int w = WaitFor(socket.fd(), POLLOUT, deadline);
      if (w == 0) {
        Fail(why, "send: timed out with " + std::to_string(data.size() - sent) + " bytes unsent");
        return IoStatus::kTimeout;
      }
      if (w < 0) {
        Fail(why, Errno("send"));
        return IoStatus::kError;
      }
      continue;
    }
    if (n < 0 && (errno == EPIPE || errno == ECONNRESET)) {
      Fail(why, Errno("send"));
      return IoStatus::kClosed;
    }
    Fail(why, Errno("send"));
    return IoStatus::kError;
  }
  return IoStatus::kOk;
}

IoStatus SendAll(const Socket& socket, std::string_view data, double timeout_s, std::string* why) {
  return SendAll(socket,
                 std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(data.data()),
                                               data.size()),
                 timeout_s, why);
}

IoStatus RecvSome(const Socket& socket, std::span<std::uint8_t> buf, double timeout_s,
                  std::size_t* got, std::string* why) {
  *got = 0;
  if (!socket.valid()) {
    Fail(why, "recv: socket not connected");
    return IoStatus::kClosed;
  }
  Clock::time_point deadline = Deadline(timeout_s);
  while (true) {
    ssize_t n = ::recv(socket.fd(), buf.data(), buf.size(), MSG_DONTWAIT);
    if (n > 0) {
      *got = static_cast<std::size_t>(n);
      return IoStatus::kOk;
    }
    if (n == 0) {
      Fail(why, "recv: connection closed by peer");
      return IoStatus::kClosed;
    }
    if (errno == EINTR) continue;
    if (errno == ECONNRESET) {
      Fail(why, Errno("recv"));
      return IoStatus::kClosed;
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      Fail(why, Errno("recv"));
      return IoStatus::kError;
    }
    int w = WaitFor(socket.fd(), POLLIN, deadline);
    if (w == 0) {
      Fail(why, "recv: no data within " + std::to_string(timeout_s) + " s");
      return IoStatus::kTimeout;
    }
    if (w < 0) {
      Fail(why, Errno("recv"));
      return IoStatus::kError;
    }
  }
}

IoStatus Drain(const Socket& socket, std::string* why) {
  std::array<std::uint8_t, 4096> scratch;
  while (true) {
    ssize_t n = ::recv(socket.fd(), scratch.data(), scratch.size(), MSG_DONTWAIT);
    if (n > 0) continue;
    if (n == 0) {
      Fail(why, "connection closed by peer");
      return IoStatus::kClosed;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return IoStatus::kOk;
    Fail(why, Errno("recv"));
    return errno == ECONNRESET ? IoStatus::kClosed : IoStatus::kError;
  }
}

}  // namespace lyapac::ur_io::net
