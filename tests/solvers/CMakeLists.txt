set(solver_libs lyapac::solvers lyapac::ur10)
lyapac_add_test(solvers_fk_hessian_test SOURCES fk_hessian_test.cc LIBS ${solver_libs})
lyapac_add_test(solvers_tracking_problem_test SOURCES tracking_problem_test.cc LIBS ${solver_libs})
