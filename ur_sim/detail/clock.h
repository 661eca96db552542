#pragma once
// Internal to ur_sim (not public API): the clock and state every part of the simulator shares.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "ur_io/rtde/codec.h"
#include "ur_sim/ur_sim.h"

namespace lyapac::ur_sim::detail {

using SteadyClock = std::chrono::steady_clock;

// What the simulator reports to other threads (UrSim::script_log, state, stats).
struct Record {
  std::vector<ScriptLogEntry> script_log;
  SimState published;
  SimStats stats;
};

// The simulated controller's clock (control step and timestamp), its identity (options,
// version), the event log and the record other threads read. One object, shared by the plant,
// the fault injector and the three port servers.
//
// Threads: the control step, timestamp and stream start belong to the event-loop thread
// (written and read there only; Log may also run on the starting thread before the loop
// does). `mu_` guards `record_`, reached only through Locked(); `stop` is atomic (set by
// UrSim::Stop from any thread and by the dashboard's "shutdown"). The log is written by a
// writer thread of its own (started with the clock when options().log is set): Log only
// appends to a buffer under `log_mu_`, so the event loop never waits for the log's file or
// terminal (a write to a file on a busy disk can block for tens of milliseconds, longer than
// the 2 ms period of a 500 Hz simulator).
class SimClock {
 public:
  explicit SimClock(const UrSim::Options& options);
  // Writes what is buffered and ends the writer thread.
  ~SimClock();
  SimClock(const SimClock&) = delete;
  SimClock& operator=(const SimClock&) = delete;

  const UrSim::Options& options() const { return options_; }
  // Control period [s].
  double dt() const { return dt_; }
  const ur_io::rtde::ControllerVersion& version() const { return version_; }
  std::uint64_t step() const { return step_; }
  double timestamp_s() const { return timestamp_; }

  // Moves to the next control step.
  void Advance();

  // Starts the fault clock at the first RTDE START the simulator accepts (idempotent).
  void MarkStreamStart();
  // Seconds since the first accepted START; -1 before it.
  double FaultTime() const;

  // Queues "t=<timestamp> <line>" for options().log, if any. Beyond kMaxLogBacklog bytes not
  // yet written, lines are counted and dropped (the writer reports how many).
  void Log(const std::string& line) const;
  // Returns once every line logged before the call is written to options().log and flushed.
  void FlushLog() const;
  static constexpr std::size_t kMaxLogBacklog = std::size_t{8} << 20;

  // Runs f(Record&) with mu_ held and returns its result.
  template <typename F>
  decltype(auto) Locked(F&& f) {
    std::lock_guard<std::mutex> lock(mu_);
    return f(record_);
  }
  template <typename F>
  decltype(auto) Locked(F&& f) const {
    std::lock_guard<std::mutex> lock(mu_);
    return f(record_);
  }

  // Set to end the event loop.
  std::atomic<bool> stop{false};

 private:
  const UrSim::Options options_;
  const double dt_;
  const ur_io::rtde::ControllerVersion version_;
  std::uint64_t step_ = 0;
  double timestamp_ = 0.0;
  std::optional<SteadyClock::time_point> stream_start_;
  double stream_start_robot_s_ = 0.0;  // timestamp_ at the first START

  mutable std::mutex mu_;
  Record record_;  // guarded by mu_

  void WriteLog();  // the writer thread
  mutable std::mutex log_mu_;
  mutable std::condition_variable log_cv_;
  mutable std::string log_pending_;        // guarded by log_mu_
  mutable std::uint64_t log_queued_ = 0;   // lines queued, guarded by log_mu_
  mutable std::uint64_t log_written_ = 0;  // lines written, guarded by log_mu_
  mutable std::uint64_t log_dropped_ = 0;  // guarded by log_mu_
  mutable double log_drop_time_ = 0.0;     // timestamp of the last drop, guarded by log_mu_
  bool log_stop_ = false;                  // guarded by log_mu_
  std::thread log_writer_;
};

// Printable rendering of a received line for the log (no terminal control sequences).
std::string Escape(std::string_view s, std::size_t max_len = 300);

}  // namespace lyapac::ur_sim::detail
