# Loopback simulator of the UR controller (RTDE, URScript port, dashboard, faults).
# ur_sim.h and fault.h are the public API; the other headers are internal (lyapac::ur_sim::detail).
lyapac_add_library(ur_sim SOURCES
  clock.cc
  dashboard_server.cc
  fault.cc
  fault_injector.cc
  line_server.cc
  output_fields.cc
  plant.cc
  rtde_server.cc
  script_server.cc
  ur_sim.cc)
target_link_libraries(lyapac_ur_sim PUBLIC lyapac::ur_io lyapac::ur10 Threads::Threads)
