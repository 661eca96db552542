lyapac_add_test(reports_test SOURCES report_test.cc LIBS lyapac::reports nlohmann_json::nlohmann_json)
add_dependencies(reports_test lyapac)
