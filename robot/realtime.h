#pragma once
/// Real-time set-up of the control process: lock memory (mlockall) and ask for SCHED_FIFO,
/// saying what worked and warning where it fell back (ur-interface.md §3.1, §3.2: SDU and URCL
/// set SCHED_FIFO; neither locks memory).

#include <string>

namespace lyapac::robot {

struct RealtimeStatus {
  bool memory_locked = false;
  std::string memory_detail;
  bool sched_fifo = false;
  int priority = 0;
  std::string sched_detail;
  bool preempt_rt_kernel = false;  ///< /sys/kernel/realtime reads 1
  /// Lines for the terminal: "mlockall: ok" / "warning: ...".
  std::string Report() const;
};

/// Locks current and future memory (when lock_memory) and sets SCHED_FIFO on the calling
/// thread at `priority` (0: min(90, max priority), as SDU ur_rtde does; negative: skip).
/// Never fails: what could not be done is described in the result.
RealtimeStatus ConfigureRealtime(bool lock_memory, int priority);

}  // namespace lyapac::robot
