lyapac_add_test(verify_lyapunov_test SOURCES lyapunov_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_constants_test SOURCES constants_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_sweep_test SOURCES sweep_test.cc LIBS lyapac::verify)
lyapac_add_test(verify_discretization_test SOURCES discretization_test.cc LIBS lyapac::verify)
