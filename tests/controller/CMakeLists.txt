lyapac_add_test(controller_critic_law_test SOURCES critic_law_test.cc LIBS lyapac::controller)
lyapac_add_test(controller_test SOURCES controller_test.cc LIBS lyapac::controller)
lyapac_add_test(controller_linalg_test SOURCES linalg_test.cc LIBS lyapac::controller)
lyapac_add_test(controller_registry_test SOURCES registry_test.cc LIBS lyapac::controller)
# The controller added as its own files and one registry row, end to end (scenario, gap).
lyapac_add_test(controller_jacobian_transpose_test SOURCES jacobian_transpose_test.cc
  LIBS lyapac::controller lyapac::verify)
# The filter's dense reference solve is NLopt's SLSQP.
if(TARGET NLopt::nlopt_cxx)
  set(LYAPAC_TEST_NLOPT NLopt::nlopt_cxx)
else()
  set(LYAPAC_TEST_NLOPT NLopt::nlopt)
endif()
lyapac_add_test(controller_lyapunov_filter_test SOURCES lyapunov_filter_test.cc
  LIBS lyapac::controller ${LYAPAC_TEST_NLOPT})
# The filter's singularity barrier (issue 27, item 3).
lyapac_add_test(controller_barrier_filter_test SOURCES barrier_filter_test.cc
  LIBS lyapac::controller)
# The filter's command through the URScript formatter and parser (ur_io/script).
# 10⁶ states each (about 14 s in Release); 10⁵ in a sanitizer tree, where a state costs ~10×.
if(LYAPAC_SANITIZE)
  set(lyapac_wire_samples 100000)
else()
  set(lyapac_wire_samples 1000000)
endif()
lyapac_add_test(controller_filter_wire_test SOURCES filter_wire_test.cc
  LIBS lyapac::controller lyapac::ur_io
  PROPERTIES ENVIRONMENT LYAPAC_WIRE_SAMPLES=${lyapac_wire_samples})

# Allocation test of the control step: the library targets (built with EIGEN_RUNTIME_NO_MALLOC
# in Debug, LYAPAC_EIGEN_MALLOC_CHECKS) and malloc/calloc/realloc wrapped to count every call
# from the objects linked into the test.
lyapac_add_test(controller_alloc_test SOURCES alloc_test.cc
  ${PROJECT_SOURCE_DIR}/tests/util/alloc_guard.cc
  LIBS lyapac::controller LABELS alloc)
target_link_options(controller_alloc_test PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
file(WRITE ${PROJECT_BINARY_DIR}/alloc_test_targets.txt "controller_alloc_test\n")
lyapac_add_test(controller_trained_correction_test SOURCES trained_correction_test.cc
  LIBS lyapac::controller)
