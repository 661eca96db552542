#include "ur_sim/detail/line_server.h"

#include <sys/socket.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "ur_io/script/script.h"

namespace lyapac::ur_sim::detail {

void LineServer::ServeConnection(LineConnection* c, short /*revents*/) {
  std::array<char, 4096> buf;
  while (!c->closing) {
    ssize_t n = ::recv(c->sock.fd(), buf.data(), buf.size(), MSG_DONTWAIT);
    if (n == 0) {
      // Lines without a final newline still count.
      if (!c->rx.empty()) OnUnterminatedLine(c, c->rx, c->discarding);
      c->rx.clear();
      return Close(c, "peer closed");
    }
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      if (errno == EINTR) continue;
      return Close(c, std::string("recv: ") + std::strerror(errno));
    }
    c->rx.append(buf.data(), static_cast<std::size_t>(n));
    SplitLines(c);
  }
}

void LineServer::SplitLines(LineConnection* c) {
  std::size_t start = 0;
  while (!c->closing) {
    std::size_t nl = c->rx.find('\n', start);
    if (nl == std::string::npos) break;
    std::string_view line(c->rx.data() + start, nl - start);
    OnLine(c, line, c->discarding);
    c->discarding = false;
    start = nl + 1;
  }
  if (c->closing) return;
  c->rx.erase(0, start);
  if (c->rx.size() > ur_io::script::kMaxLineLength + 2) {
    // Keep only a prefix for the log; the line is rejected when its newline arrives.
    c->rx.resize(64);
    c->discarding = true;
  }
}

}  // namespace lyapac::ur_sim::detail
