include(GoogleTest)

add_library(lyapac_test_util INTERFACE)
target_include_directories(lyapac_test_util INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(lyapac_test_util INTERFACE lyapac::scenarios Eigen3::Eigen GTest::gtest)

add_subdirectory(layers)
add_subdirectory(install)
add_subdirectory(ur)
add_subdirectory(ur_io)
add_subdirectory(ur_sim)
add_subdirectory(fuzz)
add_subdirectory(controller)
add_subdirectory(solvers)
add_subdirectory(scenarios)
add_subdirectory(certify)
add_subdirectory(verify)
add_subdirectory(cli)
add_subdirectory(reports)
add_subdirectory(lyapunov)
add_subdirectory(robot)
add_subdirectory(soak)
add_subdirectory(testing)
if(LYAPAC_HARDWARE_TESTS)
  add_subdirectory(ur_hw)
endif()

# The TSan leg builds only what it runs (scripts/sanitize.sh tsan): the loopback tests, the soak,
# and the tests of the threaded verification sweep, its shards and the parallel certificate.
get_property(tsan_targets GLOBAL PROPERTY LYAPAC_LOOPBACK_TEST_TARGETS)
list(APPEND tsan_targets ur_sim_soak_timing_test verify_sweep_test verify_cli_test
  verify_ground_truth_cost_to_go_test verify_multi_start_test certify_test certify_check_test
  verify_certified_test cli_certify_test cli_expect_test cli_expectations_test)
foreach(t IN LISTS tsan_targets)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "tests/CMakeLists.txt: the TSan target list names '${t}', which is no target")
  endif()
endforeach()
list(JOIN tsan_targets "\n" tsan_lines)
file(WRITE ${PROJECT_BINARY_DIR}/tsan_test_targets.txt "${tsan_lines}\n")

# Repository conventions, checked on the source tree (no build products involved).
add_test(NAME conventions.eq_refs
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-eq-refs.sh
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(conventions.eq_refs PROPERTIES LABELS unit)

# No function of the libraries or the CLI over 80 lines (universal-ctags' extents).
add_test(NAME conventions.function_length
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/function-lengths.sh --max 80
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(conventions.function_length PROPERTIES LABELS unit)

# The re-check of a certificate includes no prover header and calls no prover symbol (its
# object files against the prover's, so it runs on the build tree).
add_test(NAME conventions.recheck_independence
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-recheck-independence.sh ${PROJECT_BINARY_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(conventions.recheck_independence PROPERTIES LABELS unit)
