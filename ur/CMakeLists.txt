# UR arm models (DH tables, limits, tool frame), forward and inverse kinematics: Eigen only.
lyapac_add_library(ur SOURCES model.cc kinematics.cc calibration.cc actuator.cc ik.cc fk_hessian.cc
  barrier_measure.cc)
target_link_libraries(lyapac_ur PUBLIC lyapac::common Eigen3::Eigen)
