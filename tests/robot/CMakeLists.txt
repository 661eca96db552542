lyapac_add_test(robot_monitor_test SOURCES monitor_test.cc LIBS lyapac::robot)
# The loop tests compute design constants with verify/ (tests sit above every layer).
lyapac_add_test(robot_control_loop_test SOURCES control_loop_test.cc
  LIBS lyapac::robot lyapac::ur_sim lyapac::verify LABELS loopback)
lyapac_add_test(robot_cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json LABELS loopback)
add_dependencies(robot_cli_test lyapac)
lyapac_add_test(robot_loop_alloc_test SOURCES loop_alloc_test.cc
  LIBS lyapac::robot lyapac::ur_sim lyapac::verify LABELS loopback)

# Allocation test of the monitor's per-cycle path with the exact Lyapunov check: the monitor
# and the light Lyapunov core it runs compiled into the test with EIGEN_RUNTIME_NO_MALLOC, and
# malloc/calloc/realloc wrapped to count calls (the pattern of tests/controller/alloc_test).
get_target_property(lyapunov_src lyapac_lyapunov SOURCES)
list(TRANSFORM lyapunov_src PREPEND ${PROJECT_SOURCE_DIR}/lyapunov/)
lyapac_add_test(robot_monitor_alloc_test SOURCES monitor_alloc_test.cc
  ${PROJECT_SOURCE_DIR}/tests/util/alloc_guard.cc
  ${PROJECT_SOURCE_DIR}/robot/monitor.cc
  ${lyapunov_src}
  # verify/ computes the design constants in the set-up, outside the measured path.
  LIBS lyapac::verify nlohmann_json::nlohmann_json
  LABELS alloc)
target_compile_definitions(robot_monitor_alloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_link_options(robot_monitor_alloc_test PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
file(APPEND ${PROJECT_BINARY_DIR}/alloc_test_targets.txt "robot_monitor_alloc_test\n")
