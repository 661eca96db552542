# Downstream smoke test: cmake --install to a temporary prefix, then a separate project finds
# lyapac with find_package, links lyapac::controller, runs a CLIK simulation, and compiles every
# installed header on its own.
add_test(NAME install.find_package_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.find_package_consumer PROPERTIES LABELS install TIMEOUT 900
  ENVIRONMENT "CXX=${CMAKE_CXX_COMPILER}")
