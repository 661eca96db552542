lyapac_add_test(verify_optimality_gap_test SOURCES optimality_gap_test.cc
  LIBS lyapac::verify lyapac::solvers lyapac::scenarios)
lyapac_add_test(verify_lyapunov_test SOURCES lyapunov_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_constants_test SOURCES constants_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_sweep_test SOURCES sweep_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_discretization_test SOURCES discretization_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_verdicts_test SOURCES verdicts_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_checks_test SOURCES checks_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_claims_test SOURCES claims_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_cli_test SOURCES cli_verify_test.cc LIBS lyapac::verify)
add_dependencies(verify_cli_test lyapac)
lyapac_add_test(verify_ground_truth_cost_to_go_test SOURCES ground_truth_cost_to_go_test.cc
  LIBS lyapac::verify lyapac::solvers)
lyapac_add_test(verify_certified_test SOURCES certified_test.cc LIBS lyapac::verify lyapac::certify)
lyapac_add_test(verify_multi_start_test SOURCES multi_start_test.cc
  LIBS lyapac::verify lyapac::solvers lyapac::scenarios)
lyapac_add_test(verify_multi_start_coverage_test SOURCES multi_start_coverage_test.cc
  LIBS lyapac::verify lyapac::solvers lyapac::scenarios)
lyapac_add_test(verify_gap_shard_test SOURCES gap_shard_test.cc
  LIBS lyapac::verify lyapac::solvers lyapac::scenarios)
lyapac_add_test(verify_train_test SOURCES train_test.cc LIBS lyapac::verify lyapac::scenarios)
