add_executable(lyapac main.cc cmd_simulate.cc cmd_kinematics.cc cmd_report.cc cmd_ur.cc cmd_gap.cc
  cmd_verify.cc cmd_certify.cc cmd_train.cc expectations.cc)
lyapac_target_defaults(lyapac)
target_include_directories(lyapac PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lyapac PRIVATE lyapac::reports lyapac::verify lyapac::certify lyapac::solvers lyapac::scenarios
  lyapac::controller lyapac::ur lyapac::robot lyapac::ur_sim
  CLI11::CLI11 nlohmann_json::nlohmann_json)
