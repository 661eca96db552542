# Finite-horizon optimal tracking (the ground truth) and its backends. The solver libraries
# are linked PRIVATE: users of lyapac::solvers see only Eigen and lyapac headers.
lyapac_add_library(solvers SOURCES
  task_map.cc
  tracking_problem.cc
  summary.cc
  ipopt_solver.cc
  ceres_solver.cc
  nlopt_solver.cc
  riccati_solver.cc
  kkt_check.cc
  ground_truth.cc)
target_link_libraries(lyapac_solvers
  PUBLIC lyapac::controller lyapac::ur Eigen3::Eigen
  PRIVATE PkgConfig::IPOPT Ceres::ceres NLopt::nlopt)  # NLopt 2.7 ships the C++ API in NLopt::nlopt (no nlopt_cxx target)
