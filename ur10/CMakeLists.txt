lyapac_add_library(ur10 SOURCES model.cc kinematics.cc)
target_link_libraries(lyapac_ur10 PUBLIC Eigen3::Eigen)

# The UR controller's host-facing protocols: RTDE codec and client, URScript formatting and
# parsing, dashboard, TCP helpers. POSIX sockets only; the kinematics target stays Eigen-only.
lyapac_add_library(ur_io SOURCES
  net/socket.cc
  rtde/codec.cc
  rtde/fields.cc
  rtde/client.cc
  script/script.cc
  dashboard/dashboard.cc)
target_link_libraries(lyapac_ur_io PUBLIC Threads::Threads)

# Loopback simulator of the UR controller (RTDE, URScript port, dashboard, faults).
lyapac_add_library(ur_sim SOURCES sim/fault.cc sim/ur_sim.cc)
target_link_libraries(lyapac_ur_sim PUBLIC lyapac::ur_io lyapac::ur10 Threads::Threads)

# The robot control loop (RTDE-paced, speedj streaming, watchdog, guards, runtime monitor).
# The monitor evaluates the verification layer's exact Lyapunov check online
# (verify/online_lyapunov), hence the link to lyapac::verify: the one place where the robot
# loop sits above the verify layer.
lyapac_add_library(ur_loop SOURCES loop/monitor.cc loop/control_loop.cc loop/realtime.cc)
target_link_libraries(lyapac_ur_loop PUBLIC lyapac::ur_io lyapac::controller lyapac::verify Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json)
