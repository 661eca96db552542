lyapac_add_test(scenarios_test SOURCES scenario_test.cc LIBS lyapac::scenarios)
lyapac_add_test(scenarios_calibration_file_test SOURCES calibration_file_test.cc
  LIBS lyapac::scenarios lyapac::ur)
lyapac_add_test(scenarios_weights_file_test SOURCES weights_file_test.cc
  LIBS lyapac::scenarios nlohmann_json::nlohmann_json)
