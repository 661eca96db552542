# The Python tests (pytest, one ctest per file) and the example notebook, run with Debian's
# interpreter against the module in the build tree. Label python: the Release leg runs them; the
# sanitizer trees do not build the module (top-level CMakeLists.txt).
set(lyapac_python_env
  "PYTHONPATH=$<TARGET_FILE_DIR:lyapac_python>"
  "LYAPAC_CLI=$<TARGET_FILE:lyapac>"
  "LYAPAC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "MPLBACKEND=Agg"
  "PATH=/usr/bin:/bin"
  "PYTHONDONTWRITEBYTECODE=1")
file(GLOB lyapac_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(file IN LISTS lyapac_python_tests)
  get_filename_component(name ${file} NAME_WE)
  add_test(NAME python.${name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${file}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.${name} PROPERTIES LABELS python TIMEOUT 600
    ENVIRONMENT "${lyapac_python_env}")
endforeach()

# The notebook, executed headless into the build tree (the source copy keeps no outputs).
set(lyapac_nb_dir ${PROJECT_BINARY_DIR}/notebooks)
add_test(NAME python.notebook_paper_sim
  COMMAND ${Python3_EXECUTABLE} -m nbconvert --to notebook --execute
          --ExecutePreprocessor.timeout=300 --output-dir ${lyapac_nb_dir}
          --output paper-sim.ipynb ${PROJECT_SOURCE_DIR}/examples/notebooks/paper-sim.ipynb
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(python.notebook_paper_sim PROPERTIES LABELS python TIMEOUT 600
  ENVIRONMENT "${lyapac_python_env};JUPYTER_RUNTIME_DIR=${lyapac_nb_dir}/runtime;LYAPAC_NOTEBOOK_OUT=${lyapac_nb_dir}")
