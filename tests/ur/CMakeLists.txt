if(TARGET lyapac_kdl_reference)  # the KDL cross-checks need orocos-kdl
  lyapac_add_test(ur_kinematics_test SOURCES kinematics_test.cc LIBS lyapac::ur lyapac::kdl_reference)
  lyapac_add_test(ur_calibration_test SOURCES calibration_test.cc LIBS lyapac::ur lyapac::kdl_reference)
  # The inverse kinematics against KDL's numerical IK (the KDL part of ik_test.cc).
  lyapac_add_test(ur_ik_kdl_test SOURCES ik_test.cc LIBS lyapac::ur lyapac::kdl_reference)
  target_compile_definitions(ur_ik_kdl_test PRIVATE LYAPAC_IK_KDL_TESTS)
endif()
lyapac_add_test(ur_ik_test SOURCES ik_test.cc LIBS lyapac::ur)
lyapac_add_test(ur_model_test SOURCES model_test.cc LIBS lyapac::ur)
lyapac_add_test(ur_actuator_test SOURCES actuator_test.cc LIBS lyapac::ur)
lyapac_add_test(ur_fk_hessian_test SOURCES fk_hessian_test.cc LIBS lyapac::ur)

# Allocation test of forward kinematics, Jacobians and inverse kinematics, nominal and calibrated
# (the pattern of tests/controller/alloc_test: EIGEN_RUNTIME_NO_MALLOC in Debug plus wrapped
# malloc counting).
lyapac_add_test(ur_alloc_test SOURCES alloc_test.cc
  ${PROJECT_SOURCE_DIR}/tests/util/alloc_guard.cc
  LIBS lyapac::ur LABELS alloc)
target_link_options(ur_alloc_test PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
# The barrier measure h = 1/tr((J Jᵀ)⁻¹) and the position's third derivatives (issue 27, item 3).
lyapac_add_test(ur_barrier_measure_test SOURCES barrier_measure_test.cc LIBS lyapac::ur)
