# A project outside lyapac's tree that uses an installed lyapac with find_package, as a user's
# would. Also compiles each installed header alone (every public header is self-contained and
# includes only installed headers).
cmake_minimum_required(VERSION 3.22)
project(lyapac_consumer LANGUAGES CXX)
find_package(lyapac 0.1 REQUIRED)

add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE lyapac::controller)

set(LYAPAC_HEADER_ROOT "" CACHE PATH "include/lyapac of the installed lyapac")
file(GLOB_RECURSE headers RELATIVE ${LYAPAC_HEADER_ROOT} ${LYAPAC_HEADER_ROOT}/*.h)
set(tus "")
foreach(h ${headers})
  string(MAKE_C_IDENTIFIER "${h}" id)
  set(tu ${CMAKE_CURRENT_BINARY_DIR}/headers/${id}.cc)
  file(WRITE ${tu} "#include \"${h}\"\n#include \"${h}\"  // include guard\n")
  list(APPEND tus ${tu})
endforeach()
list(LENGTH headers n)
message(STATUS "consumer: ${n} installed headers")
add_library(header_check OBJECT ${tus})
get_property(lyapac_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
list(FILTER lyapac_targets INCLUDE REGEX "^lyapac::")
target_link_libraries(header_check PRIVATE ${lyapac_targets})
