# nlopt.hpp is a header-only wrapper of the C library: either imported target serves.
if(TARGET NLopt::nlopt_cxx)
  set(LYAPAC_NLOPT_TARGET NLopt::nlopt_cxx)
else()
  set(LYAPAC_NLOPT_TARGET NLopt::nlopt)
endif()
lyapac_add_library(verify SOURCES
  optimality_gap.cc multi_start.cc gap_shard.cc constants.cc lyapunov.cc sampling.cc sweep.cc trajectory_check.cc falsify.cc
  discretization.cc verdicts.cc checks.cc claims.cc run.cc certified_decrease.cc train.cc)
target_link_libraries(lyapac_verify
  PUBLIC lyapac::lyapunov lyapac::solvers lyapac::controller lyapac::ur Eigen3::Eigen nlohmann_json::nlohmann_json
         Threads::Threads
  PRIVATE ${LYAPAC_NLOPT_TARGET} SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
