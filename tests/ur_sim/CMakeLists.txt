lyapac_add_test(ur_sim_fault_test SOURCES fault_test.cc LIBS lyapac::ur_sim)
lyapac_add_test(ur_sim_test SOURCES ur_sim_test.cc LIBS lyapac::ur_sim LABELS loopback)
