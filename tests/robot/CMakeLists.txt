lyapac_add_test(robot_package_clock_test SOURCES package_clock_test.cc LIBS lyapac::robot)
lyapac_add_test(robot_monitor_test SOURCES monitor_test.cc LIBS lyapac::robot)
# The loop tests compute design constants with verify/ (tests sit above every layer).
lyapac_add_test(robot_control_loop_test SOURCES control_loop_test.cc
  LIBS lyapac::robot lyapac::ur_sim lyapac::verify lyapac::certify LABELS loopback)
lyapac_add_test(robot_cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json LABELS loopback)
add_dependencies(robot_cli_test lyapac)
lyapac_add_test(robot_loop_alloc_test SOURCES loop_alloc_test.cc
  LIBS lyapac::robot lyapac::ur_sim lyapac::verify lyapac::certify LABELS loopback)

# Allocation test of the monitor's per-cycle path with the exact Lyapunov check: the library
# targets (EIGEN_RUNTIME_NO_MALLOC in Debug) and malloc/calloc/realloc wrapped to count calls
# (the pattern of tests/controller/alloc_test). verify/ computes the design constants in the
# set-up, outside the measured path.
lyapac_add_test(robot_monitor_alloc_test SOURCES monitor_alloc_test.cc
  ${PROJECT_SOURCE_DIR}/tests/util/alloc_guard.cc
  LIBS lyapac::robot lyapac::verify lyapac::certify
  LABELS alloc)
target_link_options(robot_monitor_alloc_test PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
file(APPEND ${PROJECT_BINARY_DIR}/alloc_test_targets.txt "robot_monitor_alloc_test\n")
# ac-certified with a certificate against ur-sim (both paper scenarios, 125 and 500 Hz), the
# refusals of a certificate made for another set-up, and the region trip.
lyapac_add_test(robot_certified_cli_test SOURCES certified_cli_test.cc
  LIBS nlohmann_json::nlohmann_json LABELS loopback)
add_dependencies(robot_certified_cli_test lyapac)
lyapac_add_test(robot_preflight_test SOURCES preflight_test.cc LIBS lyapac::robot lyapac::ur_sim
                LABELS loopback)
lyapac_add_test(robot_preflight_cli_test SOURCES preflight_cli_test.cc
                LIBS nlohmann_json::nlohmann_json LABELS loopback)
add_dependencies(robot_preflight_cli_test lyapac)
