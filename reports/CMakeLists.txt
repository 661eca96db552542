configure_file(build_info.h.in ${PROJECT_BINARY_DIR}/generated/lyapac_build_info.h @ONLY)
add_custom_target(lyapac_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${PROJECT_BINARY_DIR}/generated/lyapac_git_revision.h
          -P ${PROJECT_SOURCE_DIR}/cmake/GitRevision.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/lyapac_git_revision.h
  COMMENT "Recording the git revision")

lyapac_add_library(reports SOURCES provenance.cc run_directory.cc simulation_report.cc gnuplot.cc
  progress.cc report.cc gap_report.cc gap_merge.cc verify_report.cc verify_run.cc report_sections.cc
  report_run.cc run_ur_report.cc certificate_report.cc
  certified_section.cc weights_report.cc)
add_dependencies(lyapac_reports lyapac_git_revision)
target_link_libraries(lyapac_reports PUBLIC lyapac::scenarios lyapac::verify lyapac::certify lyapac::robot
  nlohmann_json::nlohmann_json)
