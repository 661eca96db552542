# Loopback simulator of the UR controller (RTDE, URScript port, dashboard, faults).
lyapac_add_library(ur_sim SOURCES fault.cc ur_sim.cc)
target_link_libraries(lyapac_ur_sim PUBLIC lyapac::ur_io lyapac::ur10 Threads::Threads)
