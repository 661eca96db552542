set(solver_libs lyapac::solvers lyapac::ur)
lyapac_add_test(solvers_task_map_test SOURCES task_map_test.cc LIBS ${solver_libs})
lyapac_add_test(solvers_tracking_problem_test SOURCES tracking_problem_test.cc LIBS ${solver_libs})
lyapac_add_test(solvers_ipopt_solver_test SOURCES ipopt_solver_test.cc LIBS ${solver_libs})
lyapac_add_test(solvers_backend_contract_test SOURCES backend_contract_test.cc LIBS ${solver_libs})
lyapac_add_test(solvers_summary_test SOURCES summary_test.cc LIBS ${solver_libs})
lyapac_add_test(solvers_ground_truth_test SOURCES ground_truth_test.cc LIBS ${solver_libs})
lyapac_add_test(solvers_riccati_solver_test SOURCES riccati_solver_test.cc
  LIBS ${solver_libs} lyapac::scenarios)
target_compile_definitions(solvers_riccati_solver_test PRIVATE
  LYAPAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Allocation test of the Riccati iterations (the guard wraps the C allocators of the objects
# linked in, like tests/controller's alloc test).
lyapac_add_test(solvers_riccati_alloc_test SOURCES riccati_alloc_test.cc
  ${PROJECT_SOURCE_DIR}/tests/util/alloc_guard.cc
  LIBS ${solver_libs} LABELS alloc)
target_link_options(solvers_riccati_alloc_test PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
file(APPEND ${PROJECT_BINARY_DIR}/alloc_test_targets.txt "solvers_riccati_alloc_test\n")
