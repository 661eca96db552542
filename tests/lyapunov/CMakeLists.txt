# The online ΔL_c evaluator of the light core, against verify's LyapunovEvaluator (the offline
# definition it must reproduce).
lyapac_add_test(lyapunov_online_lyapunov_test SOURCES online_lyapunov_test.cc LIBS lyapac::verify)
