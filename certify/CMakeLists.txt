# The interval proof of the verified controller's one-step decrease (certify/certify.h) and its
# independent MPFI re-check (certify/certify_check.h).
# MPFI (interval arithmetic over MPFR, GMP) for the re-check. Debian's libmpfi-dev ships no
# pkg-config file: plain find_library.
find_path(LYAPAC_MPFI_INCLUDE_DIR mpfi.h REQUIRED)
find_library(LYAPAC_MPFI_LIBRARY mpfi REQUIRED)
find_library(LYAPAC_MPFR_LIBRARY mpfr REQUIRED)
find_library(LYAPAC_GMP_LIBRARY gmp REQUIRED)
lyapac_add_library(certify SOURCES
  interval.cc interval_kinematics.cc interval_barrier.cc branch_and_bound.cc certify.cc certify_run.cc
  certify_conclude.cc certify_problem.cc region_check.cc
  # The re-check (certify_check.h): its own files, none of which includes the prover's headers.
  certify_check.cc check_boxes.cc check_bounds.cc check_decrease.cc check_kinematics.cc)
# The interval arithmetic widens round-to-nearest results by one ulp (certify/interval.h): no
# multiply-add may be fused behind its back.
target_compile_options(lyapac_certify PRIVATE -ffp-contract=off)
target_include_directories(lyapac_certify PRIVATE ${LYAPAC_MPFI_INCLUDE_DIR})
target_link_libraries(lyapac_certify PRIVATE ${LYAPAC_MPFI_LIBRARY} ${LYAPAC_MPFR_LIBRARY}
  ${LYAPAC_GMP_LIBRARY})
target_link_libraries(lyapac_certify
  PUBLIC lyapac::lyapunov lyapac::controller lyapac::ur Eigen3::Eigen
         nlohmann_json::nlohmann_json Threads::Threads)
