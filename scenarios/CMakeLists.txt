lyapac_add_library(scenarios SOURCES scenario.cc)
target_link_libraries(lyapac_scenarios PUBLIC lyapac::controller PRIVATE yaml-cpp)
