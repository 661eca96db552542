# The online ΔL_c evaluator of the light core, against verify's LyapunovEvaluator (the offline
# definition it must reproduce).
lyapac_add_test(lyapunov_online_lyapunov_test SOURCES online_lyapunov_test.cc LIBS lyapac::verify)
# The certificate as data (JSON, CheckCompatible); the certificates it reads come from certify.
lyapac_add_test(lyapunov_certificate_test SOURCES certificate_test.cc LIBS lyapac::lyapunov
  lyapac::certify)
