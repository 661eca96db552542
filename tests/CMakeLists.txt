include(GoogleTest)

add_library(lyapac_test_util INTERFACE)
target_include_directories(lyapac_test_util INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(lyapac_test_util INTERFACE Eigen3::Eigen GTest::gtest)

add_subdirectory(ur10)
add_subdirectory(controller)
add_subdirectory(scenarios)
add_subdirectory(cli)
add_subdirectory(reports)
add_subdirectory(verify)
