lyapac_add_test(ur_rtde_codec_test SOURCES rtde_codec_test.cc LIBS lyapac::ur_io)
lyapac_add_test(ur_rtde_fields_test SOURCES rtde_fields_test.cc LIBS lyapac::ur_io)
lyapac_add_test(ur_script_test SOURCES script_test.cc LIBS lyapac::ur_io)
lyapac_add_test(ur_dashboard_test SOURCES dashboard_test.cc LIBS lyapac::ur_io)
