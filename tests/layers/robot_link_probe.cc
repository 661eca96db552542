// Links the robot loop and nothing else, so that tests/layers/check_robot_links.sh can read what
// the real-time loop's link really pulls in (ldd: shared libraries; nm: symbols).
#include <cstdio>

#include "robot/control_loop.h"
#include "robot/monitor.h"

int main() {
  // Take the addresses of the loop's entry points so the linker keeps them and their callees.
  // ControlLoop::Run reaches the monitor, the online Lyapunov evaluator and the RTDE client.
  auto run = &lyapac::robot::ControlLoop::Run;
  lyapac::robot::RuntimeMonitor::Options o;
  lyapac::robot::SetMonitorTrips("none", &o);
  std::printf("robot link probe: %d %s\n", run != nullptr,
              lyapac::robot::MonitorTripsToString(o).c_str());
  return 0;
}
