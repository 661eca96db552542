lyapac_add_test(ur_loop_monitor_test SOURCES monitor_test.cc LIBS lyapac::ur_loop)
lyapac_add_test(ur_loop_test SOURCES control_loop_test.cc
  LIBS lyapac::ur_loop lyapac::ur_sim lyapac::scenarios LABELS loopback)
lyapac_add_test(ur_cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json LABELS loopback)
add_dependencies(ur_cli_test lyapac)
lyapac_add_test(ur_loop_alloc_test SOURCES loop_alloc_test.cc
  LIBS lyapac::ur_loop lyapac::ur_sim lyapac::scenarios LABELS loopback)
# The online ΔL_c evaluator of the verification layer, against LyapunovEvaluator (kept here,
# beside its only user, the runtime monitor).
lyapac_add_test(verify_online_lyapunov_test SOURCES online_lyapunov_test.cc LIBS lyapac::verify)

# Allocation test of the monitor's per-cycle path with the exact Lyapunov check: the monitor
# and the verify sources it runs compiled into the test with EIGEN_RUNTIME_NO_MALLOC, and
# malloc/calloc/realloc wrapped to count calls (the pattern of tests/controller/alloc_test).
if(TARGET NLopt::nlopt_cxx)
  set(lyapac_alloc_nlopt NLopt::nlopt_cxx)
else()
  set(lyapac_alloc_nlopt NLopt::nlopt)
endif()
lyapac_add_test(ur_loop_monitor_alloc_test SOURCES monitor_alloc_test.cc
  ${PROJECT_SOURCE_DIR}/tests/util/alloc_guard.cc
  ${PROJECT_SOURCE_DIR}/ur10/loop/monitor.cc
  ${PROJECT_SOURCE_DIR}/verify/online_lyapunov.cc
  ${PROJECT_SOURCE_DIR}/verify/lyapunov.cc
  ${PROJECT_SOURCE_DIR}/verify/constants.cc
  # lyapunov.cc's ground-truth cost-to-go needs the solvers (not on the path under test).
  LIBS lyapac::scenarios lyapac::solvers lyapac::controller ${lyapac_alloc_nlopt}
       nlohmann_json::nlohmann_json
  LABELS alloc)
target_compile_definitions(ur_loop_monitor_alloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_link_options(ur_loop_monitor_alloc_test PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
file(APPEND ${PROJECT_BINARY_DIR}/alloc_test_targets.txt "ur_loop_monitor_alloc_test\n")
