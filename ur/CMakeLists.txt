# UR arm models (DH tables, limits, tool frame) and kinematics: Eigen only.
lyapac_add_library(ur SOURCES model.cc kinematics.cc calibration.cc actuator.cc)
target_link_libraries(lyapac_ur PUBLIC lyapac::common Eigen3::Eigen)
