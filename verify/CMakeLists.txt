lyapac_add_library(verify SOURCES optimality_gap.cc)
target_link_libraries(lyapac_verify PUBLIC lyapac::solvers lyapac::scenarios lyapac::controller)
