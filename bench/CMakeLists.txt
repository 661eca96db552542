# Google Benchmark programs (docs/design.md "Architecture"; CONVENTIONS.md "Benchmarks"). Each program checks
# its results after the timed loop and exits non-zero when a check fails; ctest smoke-runs each
# one briefly (label bench-smoke). Timings are never asserted. bench/run runs them all and renders
# bench.md with bench_report.

string(TOUPPER "${CMAKE_BUILD_TYPE}" lyapac_bench_build_type)
set(lyapac_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${lyapac_bench_build_type}}")

# The code under measurement. With LYAPAC_NATIVE_ARCH the benchmarks get their own copy of the
# ur and controller sources compiled with -march=native: mixing translation units built with
# and without AVX would change the alignment (and so the layout) of fixed-size Eigen members
# such as Matrix4d, an ODR violation. The installed libraries are never built with it.
if(LYAPAC_NATIVE_ARCH)
  get_target_property(ur_src lyapac_ur SOURCES)
  get_target_property(ctl_src lyapac_controller SOURCES)
  list(TRANSFORM ur_src PREPEND ${PROJECT_SOURCE_DIR}/ur/)
  list(TRANSFORM ctl_src PREPEND ${PROJECT_SOURCE_DIR}/controller/)
  add_library(lyapac_bench_core STATIC ${ur_src} ${ctl_src})
  lyapac_target_defaults(lyapac_bench_core)
  target_include_directories(lyapac_bench_core PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(lyapac_bench_core PUBLIC Eigen3::Eigen)
  # GCC 12 reports -Wmaybe-uninitialized inside its own AVX-512 intrinsic headers (the
  # `__m256d __Y = __Y;` idiom of avxintrin.h) once Eigen uses AVX-512: a false positive.
  target_compile_options(lyapac_bench_core PUBLIC -march=native
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  set(lyapac_bench_flags "${lyapac_bench_flags} -march=native")
else()
  add_library(lyapac_bench_core INTERFACE)
  target_link_libraries(lyapac_bench_core INTERFACE lyapac::controller lyapac::ur)
endif()
string(STRIP "${lyapac_bench_flags}" lyapac_bench_flags)
string(REGEX REPLACE " +" " " lyapac_bench_flags "${lyapac_bench_flags}")

# Shared main (exit status reflects the correctness checks) and helpers.
add_library(lyapac_bench_main STATIC bench_util.cc)
lyapac_target_defaults(lyapac_bench_main)
target_include_directories(lyapac_bench_main PUBLIC ${PROJECT_SOURCE_DIR}
  ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(lyapac_bench_main PUBLIC lyapac_bench_core benchmark::benchmark)
target_compile_definitions(lyapac_bench_main PRIVATE
  LYAPAC_BENCH_CXX_FLAGS="${lyapac_bench_flags}"
  LYAPAC_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  LYAPAC_BENCH_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
add_dependencies(lyapac_bench_main lyapac_git_revision)

set(lyapac_bench_list "")
# lyapac_add_benchmark(name SOURCES ... [LIBS ...] SMOKE_FILTER regex): one benchmark program,
# smoke-run by ctest with a short minimum time and the given filter.
function(lyapac_add_benchmark name)
  cmake_parse_arguments(ARG "" "SMOKE_FILTER" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  lyapac_target_defaults(${name})
  target_link_libraries(${name} PRIVATE lyapac_bench_main ${ARG_LIBS})
  if(LYAPAC_BUILD_TESTS)
    add_test(NAME bench_smoke.${name}
      COMMAND ${name} --benchmark_min_time=0.01 "--benchmark_filter=${ARG_SMOKE_FILTER}")
    set_tests_properties(bench_smoke.${name} PROPERTIES LABELS bench-smoke TIMEOUT 60)
  endif()
  set(lyapac_bench_list ${lyapac_bench_list} ${name} PARENT_SCOPE)
endfunction()

lyapac_add_benchmark(critic_law_benchmark SOURCES critic_law_benchmark.cc
  SMOKE_FILTER "/(6|15)$")
lyapac_add_benchmark(controller_benchmark SOURCES controller_benchmark.cc dynamic_control_step.cc
  SMOKE_FILTER ".")
# The allocation counter of controller_benchmark wraps malloc for the objects linked into it
# (the benchmark's own code and the static lyapac libraries), like tests/controller/alloc_test.
target_link_options(controller_benchmark PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
if(TARGET lyapac_kdl_reference)  # lyapac vs KDL needs orocos-kdl
  lyapac_add_benchmark(kinematics_benchmark SOURCES kinematics_benchmark.cc LIBS lyapac::kdl_reference
    SMOKE_FILTER ".")
endif()

# Renders bench.md from the JSON files of one run.
add_executable(bench_report bench_report.cc)
lyapac_target_defaults(bench_report)
target_link_libraries(bench_report PRIVATE nlohmann_json::nlohmann_json)
if(LYAPAC_BUILD_TESTS)
  # The renderer on the JSON the smoke runs would produce: run one program, render, check.
  add_test(NAME bench_smoke.report
    COMMAND ${CMAKE_COMMAND} -E env
      "LYAPAC_BENCH_BIN_DIR=${CMAKE_CURRENT_BINARY_DIR}"
      bash ${CMAKE_CURRENT_SOURCE_DIR}/run --smoke --no-build
      --out ${CMAKE_CURRENT_BINARY_DIR}/smoke-run)
  set_tests_properties(bench_smoke.report PROPERTIES LABELS bench-smoke TIMEOUT 120)
endif()

file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/benchmarks.txt "")
foreach(b ${lyapac_bench_list})
  file(APPEND ${CMAKE_CURRENT_BINARY_DIR}/benchmarks.txt "${b}\n")
endforeach()

# Ground-truth solver scaling (issue 3): Ipopt and Ceres solve time vs horizon.
add_executable(solvers_benchmark solvers_benchmark.cc)
lyapac_target_defaults(solvers_benchmark)
target_compile_definitions(solvers_benchmark PRIVATE LYAPAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(solvers_benchmark PRIVATE lyapac::solvers lyapac::scenarios
  benchmark::benchmark)
# bench/run runs it too (its rows feed bench.md's ground-truth solver section).
file(APPEND ${CMAKE_CURRENT_BINARY_DIR}/benchmarks.txt "solvers_benchmark\n")
if(LYAPAC_BUILD_TESTS)
  add_test(NAME bench_smoke.solvers_benchmark COMMAND solvers_benchmark --smoke)
  set_tests_properties(bench_smoke.solvers_benchmark PROPERTIES LABELS bench-smoke TIMEOUT 120)
endif()

# Verification throughput (issue 4).
if(TARGET benchmark::benchmark)
  add_executable(verify_benchmark verify_benchmark.cc)
  lyapac_target_defaults(verify_benchmark)
  target_compile_definitions(verify_benchmark PRIVATE LYAPAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(verify_benchmark PRIVATE lyapac::verify lyapac::scenarios benchmark::benchmark)
  if(LYAPAC_BUILD_TESTS)
    add_test(NAME bench_smoke.verify_benchmark
      COMMAND verify_benchmark --benchmark_min_time=0.01 "--benchmark_filter=threads:1|horizon:25")
    set_tests_properties(bench_smoke.verify_benchmark PROPERTIES LABELS bench-smoke TIMEOUT 120)
  endif()
endif()

# Certificate throughput: (P1) boxes/s and the MPFI re-check's leaves/s.
add_executable(certify_benchmark certify_benchmark.cc)
lyapac_target_defaults(certify_benchmark)
target_link_libraries(certify_benchmark PRIVATE lyapac::certify benchmark::benchmark)
if(LYAPAC_BUILD_TESTS)
  add_test(NAME bench_smoke.certify_benchmark
    COMMAND certify_benchmark --benchmark_min_time=0.01 "--benchmark_filter=/2")
  set_tests_properties(bench_smoke.certify_benchmark PROPERTIES LABELS bench-smoke TIMEOUT 120)
endif()
