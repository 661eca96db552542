lyapac_add_test(reports_test SOURCES report_test.cc LIBS lyapac::reports nlohmann_json::nlohmann_json)
add_dependencies(reports_test lyapac)
lyapac_add_test(run_directory_test SOURCES run_directory_test.cc LIBS lyapac::reports)

# The end-to-end report: one `lyapac report --quick`, written by the fixture test
# reports.quick_report and read by every QuickReport case (each case is its own process; seven
# reports would cost seven times the run: 4.8 s in Release, 31 s under clang's ASan, measured).
set(quick_report_dir ${CMAKE_CURRENT_BINARY_DIR}/quick_report)
add_test(NAME reports.quick_report
  COMMAND lyapac report ${PROJECT_SOURCE_DIR}/scenarios/paper-sim.yaml --quick --out ${quick_report_dir}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(reports.quick_report PROPERTIES LABELS unit FIXTURES_SETUP quick_report)
lyapac_add_test(reports_quick_test SOURCES quick_report_test.cc LIBS nlohmann_json::nlohmann_json
  PROPERTIES FIXTURES_REQUIRED quick_report ENVIRONMENT "LYAPAC_QUICK_REPORT_DIR=${quick_report_dir}")
add_dependencies(reports_quick_test lyapac)
