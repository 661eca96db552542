#include "robot/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

namespace lyapac::robot {

std::string RealtimeStatus::Report() const {
  std::string s;
  s += memory_locked ? "mlockall: ok (" + memory_detail + ")\n"
                     : "warning: mlockall: " + memory_detail + "\n";
  s += sched_fifo ? "SCHED_FIFO: ok, priority " + std::to_string(priority) + "\n"
                  : "warning: SCHED_FIFO: " + sched_detail + "\n";
  s += std::string("PREEMPT_RT kernel: ") + (preempt_rt_kernel ? "yes" : "no") + "\n";
  return s;
}

RealtimeStatus ConfigureRealtime(bool lock_memory, int priority) {
  RealtimeStatus st;
  std::ifstream rt("/sys/kernel/realtime");
  int flag = 0;
  st.preempt_rt_kernel = rt && (rt >> flag) && flag == 1;
  if (lock_memory) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      st.memory_locked = true;
      st.memory_detail = "current and future pages";
    } else {
      st.memory_detail = std::string(std::strerror(errno)) +
                         " (raise RLIMIT_MEMLOCK, e.g. 'memlock' in /etc/security/limits.conf); "
                         "continuing with pageable memory";
    }
  } else {
    st.memory_detail = "not requested";
  }
  if (priority < 0) {
    st.sched_detail = "not requested";
    return st;
  }
  int max = ::sched_get_priority_max(SCHED_FIFO);
  int p = priority == 0 ? std::min(90, max) : std::min(priority, max);
  sched_param sp{};
  sp.sched_priority = p;
  int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
  if (rc == 0) {
    st.sched_fifo = true;
    st.priority = p;
  } else {
    st.sched_detail = std::string(std::strerror(rc)) +
                      " (needs CAP_SYS_NICE or an rtprio limit; a lowlatency or PREEMPT_RT kernel "
                      "is recommended); continuing with the default scheduler";
  }
  return st;
}

}  // namespace lyapac::robot
