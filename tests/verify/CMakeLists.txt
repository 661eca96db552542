lyapac_add_test(verify_optimality_gap_test SOURCES optimality_gap_test.cc
  LIBS lyapac::verify lyapac::solvers lyapac::scenarios)
