cmake_minimum_required(VERSION 3.22)
project(lyapac VERSION 0.1.0 LANGUAGES C CXX)

# lyapac: verification toolkit for Lyapunov-based actor-critic kinematic control (see
# README.md and docs/design.md). One top-level folder = one target = one namespace.

option(LYAPAC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(LYAPAC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(LYAPAC_BUILD_CLI "Build the lyapac command-line tool (needs CLI11)" ON)
option(LYAPAC_BUILD_TESTING_LIBRARY
  "Build and install lyapac::testing, GoogleTest matchers for users' suites (needs GoogleTest)" ON)
option(LYAPAC_HARDWARE_TESTS "Build tests that need a real UR arm (address given at run time)" OFF)
option(LYAPAC_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(LYAPAC_PYTHON "Build the Python module lyapac (pybind11) when /usr/bin/python3, numpy and pybind11 are found" ON)
option(LYAPAC_NATIVE_ARCH "Compile the benchmark programs (and their own copy of ur/controller) with -march=native" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Eigen checks allocations at run time only with assertions on, so the check is on by default in
# Debug, where the allocation tests (label alloc) run against the library targets.
if(CMAKE_BUILD_TYPE STREQUAL "Debug")
  set(lyapac_malloc_checks_default ON)
else()
  set(lyapac_malloc_checks_default OFF)
endif()
option(LYAPAC_EIGEN_MALLOC_CHECKS "Compile lyapac with EIGEN_RUNTIME_NO_MALLOC (allocation tests)"
       ${lyapac_malloc_checks_default})
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Sanitizer builds (scripts/sanitize.sh): every target, with -fno-sanitize-recover so that the
# first report fails the test that made it.
set(LYAPAC_SANITIZE "" CACHE STRING "Sanitizers for every target: '' | address,undefined | thread")
if(LYAPAC_SANITIZE)
  if(NOT LYAPAC_SANITIZE MATCHES "^(address,undefined|undefined,address|address|undefined|thread)$")
    message(FATAL_ERROR "LYAPAC_SANITIZE: expected address,undefined or thread, got '${LYAPAC_SANITIZE}'")
  endif()
  add_compile_options(-fsanitize=${LYAPAC_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${LYAPAC_SANITIZE})
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(LyapacDependencies)
include(LyapacHelpers)

if(LYAPAC_BUILD_TESTS)
  if(NOT LYAPAC_BUILD_CLI)
    message(FATAL_ERROR "lyapac: the tests run the CLI: LYAPAC_BUILD_TESTS=ON needs LYAPAC_BUILD_CLI=ON")
  endif()
  if(NOT LYAPAC_BUILD_TESTING_LIBRARY)
    message(FATAL_ERROR "lyapac: the tests include tests/testing: LYAPAC_BUILD_TESTS=ON needs LYAPAC_BUILD_TESTING_LIBRARY=ON")
  endif()
  enable_testing()
endif()

# The layers, lowest first (docs/design.md "Architecture"; scripts/check-layers.sh, run by ctest
# as conventions.layers, checks every include and link against this order):
#   ur   <- ur_io <- ur_sim             arm models and kinematics; UR protocols; simulator
#   ur   <- controller <- lyapunov      plant, networks, laws; light Lyapunov core
#   ur_io, controller, lyapunov <- robot   the real-time control loop (no NLP/ODE solver)
#   controller <- scenarios, solvers <- verify <- reports <- cli
#   scenarios, solvers <- testing      GoogleTest matchers for users' suites (lyapac::testing)
add_subdirectory(common)
add_subdirectory(ur)
add_subdirectory(ur_io)
add_subdirectory(ur_sim)
add_subdirectory(controller)
add_subdirectory(lyapunov)
add_subdirectory(robot)
add_subdirectory(scenarios)
add_subdirectory(solvers)
add_subdirectory(certify)
add_subdirectory(verify)
add_subdirectory(reports)
if(LYAPAC_BUILD_TESTING_LIBRARY)
  add_subdirectory(testing)
endif()
if(LYAPAC_BUILD_CLI)
  add_subdirectory(cli)
endif()
# The Python module: not in the sanitizer trees, whose instrumented extension an uninstrumented
# python3 cannot load (scripts/sanitize.sh).
if(LYAPAC_PYTHON AND NOT LYAPAC_SANITIZE)
  add_subdirectory(python)
endif()
if(orocos_kdl_FOUND)
  add_subdirectory(kdl_reference)
endif()
if(LYAPAC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(LYAPAC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

include(LyapacInstall)
