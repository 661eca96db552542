lyapac_add_library(scenarios SOURCES scenario.cc calibration_file.cc)
target_link_libraries(lyapac_scenarios PUBLIC lyapac::lyapunov lyapac::controller PRIVATE yaml-cpp)
