# Fuzz targets for the RTDE, URScript, primary-interface and dashboard parsers and the
# scenario loader.
# - Any compiler: each target is linked with a replay driver and runs over its seed corpus
#   in the normal test run (ctest label 'fuzz').
# - Clang (libFuzzer): the real fuzzers, built with ASan/UBSan, run for a bounded number of
#   iterations from ctest. With another compiler, the ctest 'fuzz.libfuzzer' test builds them
#   in a separate clang tree (scripts/fuzz.sh) and runs them there.
set(LYAPAC_FUZZ_RUNS 100000 CACHE STRING "libFuzzer iterations per target in ctest")
# The scenario fuzzer found three loader bugs in its first 6·10⁵ executions (all fixed, all
# corpus entries); a 10⁷-execution open-ended run (scripts/fuzz-explore.sh scenario --fork 2,
# seed 6) found none, so its ctest run mutates like the others' (it replayed the corpus only
# until then).

set(rtde_sources ${PROJECT_SOURCE_DIR}/ur_io/rtde/codec.cc)
set(script_sources ${PROJECT_SOURCE_DIR}/ur_io/script/script.cc)
set(dashboard_sources ${PROJECT_SOURCE_DIR}/ur_io/dashboard/dashboard.cc
                      ${PROJECT_SOURCE_DIR}/ur_io/net/socket.cc)
set(primary_sources ${PROJECT_SOURCE_DIR}/ur_io/primary/primary.cc)
set(scenario_sources ${PROJECT_SOURCE_DIR}/scenarios/scenario.cc
                     ${PROJECT_SOURCE_DIR}/scenarios/calibration_file.cc
                     ${PROJECT_SOURCE_DIR}/scenarios/weights_file.cc)
set(rtde_libs lyapac::ur_io)
set(script_libs lyapac::ur_io)
set(dashboard_libs lyapac::ur_io)
set(primary_libs lyapac::ur_io)
set(scenario_libs lyapac::scenarios)
# The instrumented fuzzers compile their parser into themselves and link the rest.
set(scenario_fuzz_libs lyapac::lyapunov lyapac::controller yaml-cpp nlohmann_json::nlohmann_json)
set(rtde_fuzz_libs "")
set(script_fuzz_libs "")
set(dashboard_fuzz_libs "")
set(primary_fuzz_libs "")
set(lyapac_fuzz_targets rtde script primary dashboard scenario)

foreach(t ${lyapac_fuzz_targets})
  add_executable(${t}_fuzz_replay ${t}_fuzzer.cc replay_main.cc)
  lyapac_target_defaults(${t}_fuzz_replay)
  target_link_libraries(${t}_fuzz_replay PRIVATE ${${t}_libs})
  add_test(NAME fuzz.${t}.replay
           COMMAND ${t}_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(fuzz.${t}.replay PROPERTIES LABELS fuzz TIMEOUT 60)
endforeach()

if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  foreach(t ${lyapac_fuzz_targets})
    # The parser sources are compiled into the fuzzer itself so that they carry coverage
    # instrumentation.
    add_executable(${t}_fuzzer ${t}_fuzzer.cc ${${t}_sources})
    lyapac_target_defaults(${t}_fuzzer)
    target_include_directories(${t}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${t}_fuzzer PRIVATE ${${t}_fuzz_libs})
    target_compile_options(${t}_fuzzer PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
                                               -fno-sanitize-recover=undefined)
    target_link_options(${t}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    # Deterministic: a fixed seed over the committed corpus. libFuzzer writes the inputs it
    # finds into the first corpus directory, so that is a scratch directory emptied before
    # every run (a corpus that grew between runs made each run explore something new, and one
    # failed at random). Open-ended fuzzing that grows the corpus: scripts/fuzz-explore.sh.
    set(scratch ${CMAKE_CURRENT_BINARY_DIR}/scratch_${t})
    add_test(NAME fuzz.${t}.libfuzzer
             COMMAND bash -c "rm -rf \"$1\" && mkdir -p \"$1\" && shift && exec \"$@\""
                     fuzz-run ${scratch} $<TARGET_FILE:${t}_fuzzer> -seed=1
                     -runs=${LYAPAC_FUZZ_RUNS} -timeout=10 -max_len=4100
                     ${scratch} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    # A run count, not a time budget, ends the run (so it is the same run on every machine);
    # the timeout only catches a hang.
    set_tests_properties(fuzz.${t}.libfuzzer PROPERTIES LABELS fuzz TIMEOUT 900)
  endforeach()
else()
  find_program(LYAPAC_CLANGXX NAMES clang++ clang++-14)
  if(LYAPAC_CLANGXX)
    add_test(NAME fuzz.libfuzzer
             COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh ${LYAPAC_FUZZ_RUNS})
    set_tests_properties(fuzz.libfuzzer PROPERTIES LABELS fuzz TIMEOUT 1800)
  else()
    message(WARNING "lyapac: clang++ not found; the libFuzzer targets are not built "
                    "(install the Debian packages clang and libclang-rt-14-dev)")
  endif()
endif()
