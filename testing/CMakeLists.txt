# lyapac::testing: GoogleTest matchers over the verification layer for users' own suites
# (testing/matchers.h; README "Bound-checking suites"). Installed and exported.
lyapac_add_library(testing SOURCES counterexample.cc decrease.cc uub.cc kkt.cc gap.cc
  scenario_setup.cc)
target_link_libraries(lyapac_testing PUBLIC lyapac::solvers lyapac::scenarios lyapac::controller
  lyapac::ur GTest::gmock GTest::gtest nlohmann_json::nlohmann_json Eigen3::Eigen)
