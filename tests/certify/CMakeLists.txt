# The certificate (certify/certify.h): interval arithmetic against MPFR, interval kinematics
# against the float FK and KDL, the branch and bound, the proof and its MPFI re-check.
lyapac_add_test(certify_interval_test SOURCES interval_test.cc
  LIBS lyapac::certify ${LYAPAC_MPFR_LIBRARY} ${LYAPAC_GMP_LIBRARY})
if(TARGET lyapac_kdl_reference)
  lyapac_add_test(certify_interval_kinematics_test SOURCES interval_kinematics_test.cc
    LIBS lyapac::certify lyapac::kdl_reference)
endif()
# The barrier's h-jets (issue 27 S3).
lyapac_add_test(certify_interval_barrier_test SOURCES interval_barrier_test.cc LIBS lyapac::certify)
lyapac_add_test(certify_test SOURCES certify_test.cc LIBS lyapac::certify)
lyapac_add_test(certify_check_test SOURCES certify_check_test.cc LIBS lyapac::certify)
# (P1) with the barrier: the whole box proved or below it (issue 27 S4).
lyapac_add_test(certify_barrier_region_test SOURCES barrier_region_test.cc LIBS lyapac::certify)
