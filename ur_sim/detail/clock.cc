#include "ur_sim/detail/clock.h"

#include <cstdio>
#include <ostream>

namespace lyapac::ur_sim::detail {
namespace {

// The "t=<timestamp> " that starts every log line.
std::string LogHead(double t) {
  char head[48];
  std::snprintf(head, sizeof(head), "t=%.6f ", t);
  return head;
}

}  // namespace

SimClock::SimClock(const UrSim::Options& options)
    : options_(options), dt_(1.0 / options.rate_hz), version_(SimControllerVersion(options)) {
  if (options_.log) log_writer_ = std::thread([this] { WriteLog(); });
}

SimClock::~SimClock() {
  if (!log_writer_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(log_mu_);
    log_stop_ = true;
  }
  log_cv_.notify_all();
  log_writer_.join();
}

void SimClock::Advance() {
  ++step_;
  timestamp_ = static_cast<double>(step_) * dt_;
}

void SimClock::MarkStreamStart() {
  if (stream_start_) return;
  stream_start_ = SteadyClock::now();
  stream_start_robot_s_ = timestamp_;
}

double SimClock::FaultTime() const {
  if (!stream_start_) return -1.0;
  // On the simulated clock, robot time (so a fault lands on the same tick on any host).
  if (options_.lockstep) return timestamp_ - stream_start_robot_s_;
  return std::chrono::duration<double>(SteadyClock::now() - *stream_start_).count();
}

void SimClock::Log(const std::string& line) const {
  if (!options_.log) return;
  const std::string head = LogHead(timestamp_);
  {
    std::lock_guard<std::mutex> lock(log_mu_);
    if (log_pending_.size() >= kMaxLogBacklog) {
      // Counted as queued: the batch being filled is written later and covers it.
      ++log_dropped_;
      ++log_queued_;
      log_drop_time_ = timestamp_;
      return;
    }
    log_pending_.append(head).append(line).push_back('\n');
    ++log_queued_;
  }
  log_cv_.notify_all();
}

void SimClock::FlushLog() const {
  if (!options_.log) return;
  std::unique_lock<std::mutex> lock(log_mu_);
  const std::uint64_t target = log_queued_;
  log_cv_.wait(lock, [&] { return log_written_ >= target || log_stop_; });
}

void SimClock::WriteLog() {
  std::unique_lock<std::mutex> lock(log_mu_);
  std::string batch;
  std::uint64_t reported_drops = 0;
  for (;;) {
    log_cv_.wait(lock, [&] { return !log_pending_.empty() || log_stop_; });
    if (log_pending_.empty() && log_stop_) break;
    batch.swap(log_pending_);
    const std::uint64_t upto = log_queued_;
    const std::uint64_t drops = log_dropped_ - reported_drops;
    const double drop_time = log_drop_time_;
    reported_drops = log_dropped_;
    lock.unlock();
    *options_.log << batch;
    if (drops > 0) {
      *options_.log << LogHead(drop_time) << "event log: " << drops
                    << " lines dropped (the log's writer fell " << kMaxLogBacklog
                    << " bytes behind)\n";
    }
    *options_.log << std::flush;
    batch.clear();
    lock.lock();
    log_written_ = upto;
    log_cv_.notify_all();
  }
}

std::string Escape(std::string_view s, std::size_t max_len) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < max_len; ++i) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", c);
      out += buf;
    }
  }
  if (s.size() > max_len) out += "...";
  return out;
}

}  // namespace lyapac::ur_sim::detail
