include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

get_property(lyapac_libs GLOBAL PROPERTY LYAPAC_LIBRARIES)
install(TARGETS ${lyapac_libs} EXPORT lyapacTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(TARGET lyapac)
  install(TARGETS lyapac RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
set(lyapac_header_dirs common ur ur_io ur_sim controller lyapunov robot scenarios solvers certify verify reports)
if(TARGET lyapac_testing)
  list(APPEND lyapac_header_dirs testing)
endif()
foreach(dir ${lyapac_header_dirs})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION include/lyapac/${dir}
    # Public API only: internal headers live in detail/ folders (namespace ...::detail).
    FILES_MATCHING PATTERN "*.h" PATTERN "detail" EXCLUDE)
endforeach()
install(DIRECTORY ${PROJECT_BINARY_DIR}/generated/ DESTINATION include/lyapac FILES_MATCHING PATTERN "*.h")
# The bundled scenarios, where the scenario loader looks for a relative path that does not exist
# (scenarios/CMakeLists.txt compiles this directory in as LYAPAC_INSTALL_SCENARIO_DIR).
file(GLOB lyapac_scenario_files ${PROJECT_SOURCE_DIR}/scenarios/*.yaml)
install(FILES ${lyapac_scenario_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/lyapac/scenarios)
install(EXPORT lyapacTargets NAMESPACE lyapac:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lyapac)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lyapacConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
# lyapac::testing links GTest::gmock and GTest::gtest: a consumer needs GoogleTest to use it.
set(lyapac_config_gtest "")
if(TARGET lyapac_testing)
  set(lyapac_config_gtest "# lyapac::testing (GoogleTest matchers) links GTest::gmock.
find_dependency(GTest)
")
endif()
file(WRITE ${PROJECT_BINARY_DIR}/lyapacConfig.cmake
"include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
find_dependency(yaml-cpp)
find_dependency(nlohmann_json)
# lyapac::solvers links its backends PRIVATE; a static lyapac_solvers still needs them at link time.
find_dependency(Ceres)
find_dependency(NLopt)
find_dependency(PkgConfig)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_dependency(Threads)
find_dependency(SUNDIALS CONFIG)
${lyapac_config_gtest}include(\"\${CMAKE_CURRENT_LIST_DIR}/lyapacTargets.cmake\")
")
install(FILES ${PROJECT_BINARY_DIR}/lyapacConfig.cmake ${PROJECT_BINARY_DIR}/lyapacConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lyapac)
