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
