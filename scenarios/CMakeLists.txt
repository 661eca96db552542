# The installed scenario directory, compiled into the scenario loader (a relative path that does
# not exist is looked for there; cmake/LyapacInstall.cmake installs the files).
include(GNUInstallDirs)
set(LYAPAC_INSTALL_SCENARIO_DIR "${CMAKE_INSTALL_FULL_DATADIR}/lyapac/scenarios")
configure_file(data_dir.h.in ${PROJECT_BINARY_DIR}/generated/lyapac_data_dir.h @ONLY)
lyapac_add_library(scenarios SOURCES scenario.cc calibration_file.cc weights_file.cc)
target_link_libraries(lyapac_scenarios PUBLIC lyapac::lyapunov lyapac::controller PRIVATE yaml-cpp nlohmann_json::nlohmann_json)
