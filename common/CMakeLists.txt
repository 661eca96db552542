# Header-only pieces every layer shares (the enum name table).
add_library(lyapac_common INTERFACE)
add_library(lyapac::common ALIAS lyapac_common)
target_include_directories(lyapac_common INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/lyapac>)
target_compile_features(lyapac_common INTERFACE cxx_std_20)
set_target_properties(lyapac_common PROPERTIES EXPORT_NAME common)
set_property(GLOBAL APPEND PROPERTY LYAPAC_LIBRARIES lyapac_common)
