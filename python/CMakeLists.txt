# The Python module `lyapac` (pybind11): built when Debian's python3 (/usr/bin/python3, with its
# headers and numpy) and pybind11 are found, installed into the prefix's Debian python path.
# Not in the sanitizer trees (top-level CMakeLists.txt): an ASan/TSan-instrumented extension
# cannot be loaded into an uninstrumented interpreter.

if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's interpreter: the python3 first on PATH may be another one (pyenv, conda) that does
  # not see Debian's python3-numpy, python3-pytest, python3-matplotlib.
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the lyapac module")
endif()
find_package(Python3 QUIET COMPONENTS Interpreter Development.Module NumPy)
if(Python3_FOUND)
  find_package(pybind11 2.6 QUIET CONFIG)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(WARNING "lyapac: the Python module is not built: it needs ${Python3_EXECUTABLE} with "
                  "its headers and numpy, and pybind11 (Debian packages python3-dev, "
                  "python3-numpy, pybind11-dev; scripts/install-deps.sh installs them)")
  return()
endif()
message(STATUS "lyapac: Python module for ${Python3_EXECUTABLE} ${Python3_VERSION}, pybind11 "
               "${pybind11_VERSION}, numpy ${Python3_NumPy_VERSION}")

# The CLI target is called lyapac: the module's target is lyapac_python, its file lyapac.<abi>.so.
# NO_EXTRAS: no LTO (a serial LTRANS link of the static libraries took minutes on 2 cores).
pybind11_add_module(lyapac_python MODULE NO_EXTRAS
  src/module.cc src/json_convert.cc src/bind_ur.cc src/bind_scenario.cc src/bind_controller.cc
  src/bind_solvers.cc src/bind_runs.cc src/bind_ur_sim.cc
  # The verdict expectations of verify/certify (--expect), the same code as the CLI's.
  ${PROJECT_SOURCE_DIR}/cli/expectations.cc)
set_target_properties(lyapac_python PROPERTIES OUTPUT_NAME lyapac)
lyapac_target_defaults(lyapac_python)
target_include_directories(lyapac_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lyapac_python PRIVATE lyapac::reports lyapac::verify lyapac::certify
  lyapac::solvers lyapac::scenarios lyapac::controller lyapac::ur lyapac::ur_sim
  CLI11::CLI11 nlohmann_json::nlohmann_json)
# The type stub sits beside the module, in the build tree (PYTHONPATH of the tests) and installed.
add_custom_command(TARGET lyapac_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/lyapac.pyi
          $<TARGET_FILE_DIR:lyapac_python>/lyapac.pyi)

# Debian's layout: /usr/lib/python3/dist-packages for the system prefix, else
# <prefix>/lib/python3.X/dist-packages (both on Debian's sys.path for /usr and /usr/local).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(lyapac_python_dir_default lib/python3/dist-packages)
else()
  set(lyapac_python_dir_default
      lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(LYAPAC_PYTHON_INSTALL_DIR "${lyapac_python_dir_default}" CACHE STRING
    "Where the Python module is installed, relative to the prefix")
install(TARGETS lyapac_python LIBRARY DESTINATION ${LYAPAC_PYTHON_INSTALL_DIR})
install(FILES lyapac.pyi DESTINATION ${LYAPAC_PYTHON_INSTALL_DIR})

if(LYAPAC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
