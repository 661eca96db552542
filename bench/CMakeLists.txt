# Google Benchmark programs. Each is also smoke-run by ctest with a tiny size (label 'bench') so
# it cannot rot; timings are never asserted.
add_executable(solvers_benchmark solvers_benchmark.cc)
lyapac_target_defaults(solvers_benchmark)
target_compile_definitions(solvers_benchmark PRIVATE LYAPAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(solvers_benchmark PRIVATE lyapac::solvers lyapac::scenarios
  benchmark::benchmark)
if(LYAPAC_BUILD_TESTS)
  add_test(NAME solvers_benchmark_smoke COMMAND solvers_benchmark --smoke)
  set_tests_properties(solvers_benchmark_smoke PROPERTIES LABELS bench TIMEOUT 120)
endif()
