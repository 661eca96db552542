lyapac_add_test(controller_critic_law_test SOURCES critic_law_test.cc LIBS lyapac::controller)
lyapac_add_test(controller_test SOURCES controller_test.cc LIBS lyapac::controller)
lyapac_add_test(controller_linalg_test SOURCES linalg_test.cc LIBS lyapac::controller)
lyapac_add_test(controller_registry_test SOURCES registry_test.cc LIBS lyapac::controller)

# Allocation test: the ur10 and controller sources compiled into the test with
# EIGEN_RUNTIME_NO_MALLOC, and malloc/calloc/realloc wrapped to count calls from them.
get_target_property(ur10_src lyapac_ur10 SOURCES)
get_target_property(ctl_src lyapac_controller SOURCES)
list(TRANSFORM ur10_src PREPEND ${PROJECT_SOURCE_DIR}/ur10/)
list(TRANSFORM ctl_src PREPEND ${PROJECT_SOURCE_DIR}/controller/)
lyapac_add_test(controller_alloc_test SOURCES alloc_test.cc
  ${PROJECT_SOURCE_DIR}/tests/util/alloc_guard.cc ${ur10_src} ${ctl_src}
  LIBS Eigen3::Eigen LABELS alloc)
target_include_directories(controller_alloc_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(controller_alloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_link_options(controller_alloc_test PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
file(WRITE ${PROJECT_BINARY_DIR}/alloc_test_targets.txt "controller_alloc_test\n")
