if(TARGET lyapac_kdl_reference)  # the KDL cross-checks need orocos-kdl
  lyapac_add_test(ur_kinematics_test SOURCES kinematics_test.cc LIBS lyapac::ur lyapac::kdl_reference)
  lyapac_add_test(ur_calibration_test SOURCES calibration_test.cc LIBS lyapac::ur lyapac::kdl_reference)
endif()
lyapac_add_test(ur_model_test SOURCES model_test.cc LIBS lyapac::ur)
lyapac_add_test(ur_actuator_test SOURCES actuator_test.cc LIBS lyapac::ur)

# Allocation test of forward kinematics and Jacobians, nominal and calibrated (the pattern of
# tests/controller/alloc_test: EIGEN_RUNTIME_NO_MALLOC in Debug plus wrapped malloc counting).
lyapac_add_test(ur_alloc_test SOURCES alloc_test.cc
  ${PROJECT_SOURCE_DIR}/tests/util/alloc_guard.cc
  LIBS lyapac::ur LABELS alloc)
target_link_options(ur_alloc_test PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
