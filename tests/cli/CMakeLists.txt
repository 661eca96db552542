lyapac_add_test(cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_test lyapac)
