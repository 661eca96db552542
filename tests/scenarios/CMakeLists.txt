lyapac_add_test(scenarios_test SOURCES scenario_test.cc LIBS lyapac::scenarios)
