lyapac_add_library(controller SOURCES
  network.cc critic_law.cc critic_law_literal.cc trajectory.cc feedforward.cc controller.cc
  actor_critic.cc baselines.cc lyapunov_filter.cc certified.cc registry.cc simulation.cc spec.cc
  jacobian_transpose.cc trained_correction.cc)
target_link_libraries(lyapac_controller PUBLIC lyapac::ur Eigen3::Eigen)
