# Warnings on every lyapac target, without touching global flags.
function(lyapac_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  # GCC 12 reports a false -Wrestrict inside libstdc++ for `"literal" + std::string` at -O3
  # (GCC bug 105651, fixed in GCC 13); silence only that one, only there.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(LYAPAC_EIGEN_MALLOC_CHECKS)
    # Eigen's run-time allocation check (active with assertions): every lyapac translation unit
    # gets it, so the allocation tests can link the library targets as they are.
    target_compile_definitions(${target} PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  endif()
  if(LYAPAC_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# lyapac_add_library(name SOURCES ...): lyapac_<name> with alias lyapac::<name>.
function(lyapac_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_library(lyapac_${name} ${ARG_SOURCES})
  add_library(lyapac::${name} ALIAS lyapac_${name})
  target_include_directories(lyapac_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:include/lyapac>)
  set_target_properties(lyapac_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  if(LYAPAC_EIGEN_MALLOC_CHECKS)
    # PUBLIC in the build tree: Eigen's inline code must see one definition in every TU.
    target_compile_definitions(lyapac_${name} PUBLIC $<BUILD_INTERFACE:EIGEN_RUNTIME_NO_MALLOC>)
  endif()
  lyapac_target_defaults(lyapac_${name})
  set_property(GLOBAL APPEND PROPERTY LYAPAC_LIBRARIES lyapac_${name})
endfunction()

# lyapac_add_test(name SOURCES ... LIBS ... [LABELS ...] [PROPERTIES ...]): one GoogleTest
# executable, each test case registered with ctest (PROPERTIES: further ctest properties of
# every case, as name value pairs).
function(lyapac_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  lyapac_target_defaults(${name})
  # The tests' own code at -O1 in Release (the libraries they test stay at -O3, what users run):
  # 9-25 % less compile time per test file (measured on four of them), the largest share of CI's
  # build; no floating-point semantics differ between the two levels (no -ffast-math, no FMA).
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O1>)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} lyapac_test_util GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    LYAPAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    LYAPAC_CLI_PATH="$<$<TARGET_EXISTS:lyapac>:$<TARGET_FILE:lyapac>>")
  set(labels ${ARG_LABELS})
  if(NOT labels)
    set(labels unit)
  endif()
  if("loopback" IN_LIST labels)
    set_property(GLOBAL APPEND PROPERTY LYAPAC_LOOPBACK_TEST_TARGETS ${name})
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES LABELS "${labels}" ${ARG_PROPERTIES}
    DISCOVERY_TIMEOUT 60)
endfunction()
