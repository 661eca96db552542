if(TARGET lyapac_kdl_reference)  # the KDL cross-checks need orocos-kdl
  lyapac_add_test(ur10_kinematics_test SOURCES kinematics_test.cc LIBS lyapac::ur10 lyapac::kdl_reference)
endif()
lyapac_add_test(ur10_model_test SOURCES model_test.cc LIBS lyapac::ur10)
