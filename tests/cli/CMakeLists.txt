# End-to-end tests of the lyapac executable (LYAPAC_CLI_PATH is set by lyapac_add_test).
lyapac_add_test(cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_test lyapac)
lyapac_add_test(cli_gap_test SOURCES gap_cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_gap_test lyapac)
# gap --shard i/M and gap-merge against the unsharded gap.json, and the merge's refusals.
lyapac_add_test(cli_gap_merge_test SOURCES gap_merge_cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_gap_merge_test lyapac)
lyapac_add_test(cli_certify_test SOURCES certify_cli_test.cc LIBS lyapac::reports lyapac::certify)
add_dependencies(cli_certify_test lyapac)
if(TARGET lyapac_kdl_reference)  # the KDL cross-checks need orocos-kdl
  lyapac_add_test(cli_kinematics_test SOURCES kinematics_cli_test.cc
    LIBS nlohmann_json::nlohmann_json lyapac::scenarios lyapac::ur lyapac::kdl_reference)
  add_dependencies(cli_kinematics_test lyapac)
endif()
lyapac_add_test(cli_expect_test SOURCES expect_cli_test.cc)
add_dependencies(cli_expect_test lyapac)
# cli/expectations.cc on its own (the CLI is an executable, so its source is compiled in).
lyapac_add_test(cli_expectations_test SOURCES expectations_test.cc
  ${PROJECT_SOURCE_DIR}/cli/expectations.cc
  LIBS lyapac::reports lyapac::verify CLI11::CLI11 nlohmann_json::nlohmann_json)
# run-ur with a calibrated arm against ur-sim --calibration (--lockstep), from a file and from
# the robot's primary interface, and the refusals.
lyapac_add_test(cli_run_ur_calibration_test SOURCES run_ur_calibration_test.cc
                LIBS nlohmann_json::nlohmann_json LABELS loopback)
add_dependencies(cli_run_ur_calibration_test lyapac)
# What run-ur --calibration-from-robot accepts (robot/preflight.h), without a robot.
lyapac_add_test(cli_robot_calibration_test SOURCES robot_calibration_test.cc LIBS lyapac::robot)
# SIGKILL at random moments: a run directory is the old run or the new one (issue 15).
lyapac_add_test(cli_kill_test SOURCES kill_cli_test.cc LABELS "unit;kill")
add_dependencies(cli_kill_test lyapac)
# ac-certified's singularity barrier through the scenario keys (issue 27, item 3).
lyapac_add_test(cli_barrier_test SOURCES barrier_cli_test.cc LIBS lyapac::ur)
add_dependencies(cli_barrier_test lyapac)
# lyapac train and --weights (issue 29).
lyapac_add_test(cli_train_test SOURCES train_cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_train_test lyapac)
