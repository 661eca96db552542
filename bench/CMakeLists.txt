# Google Benchmark programs (bench/<module>_benchmark.cc).
if(TARGET benchmark::benchmark)
  add_executable(verify_benchmark verify_benchmark.cc)
  lyapac_target_defaults(verify_benchmark)
  target_compile_definitions(verify_benchmark PRIVATE LYAPAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(verify_benchmark PRIVATE lyapac::verify benchmark::benchmark)
endif()
