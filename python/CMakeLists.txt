# python/: the Python package `vorbench` (pybind11): the run directory's readers, the engine's
# Network, the stepped run (experiment/stepped_run.h) as Experiment, and the figures of
# results/plot_*.py as functions. Built into build/python/vorbench/ (PYTHONPATH=build/python);
# python/install.py points Debian's interpreter at it. The root CMakeLists adds this folder when
# pybind11 and Python's development files with NumPy are found, and not in sanitizer builds.
# NO_EXTRAS: no link-time optimisation (the libraries it links are not LTO objects).
pybind11_add_module(vorbench_python_core MODULE NO_EXTRAS vorbench_module.cpp)
set_target_properties(vorbench_python_core PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/vorbench")
target_include_directories(vorbench_python_core PRIVATE "${CMAKE_SOURCE_DIR}")
set(VORBENCH_PYTHON_BACKENDS "")
if(TARGET vorbench_sim)
  list(APPEND VORBENCH_PYTHON_BACKENDS vorbench_sim)
  target_compile_definitions(vorbench_python_core PRIVATE VORBENCH_WITH_SIM=1)
endif()
target_link_libraries(vorbench_python_core PRIVATE vorbench_experiment vorbench_engine
                      vorbench_common ${VORBENCH_PYTHON_BACKENDS})

# The package's Python files next to the extension, copied at every build; _paths.py tells the
# package where the source tree is (scenarios/, results/plot_*.py).
file(GLOB VORBENCH_PYTHON_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/vorbench/*.py")
set(VORBENCH_PYTHON_COPIES "")
foreach(file ${VORBENCH_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  set(copy "${CMAKE_CURRENT_BINARY_DIR}/vorbench/${name}")
  add_custom_command(OUTPUT ${copy} COMMAND ${CMAKE_COMMAND} -E copy ${file} ${copy}
                     DEPENDS ${file} VERBATIM)
  list(APPEND VORBENCH_PYTHON_COPIES ${copy})
endforeach()
# BUILD_PYTHON: the interpreter the build found numpy for (the package names it when another one
# lacks numpy; python/install.py checks an interpreter's ABI against _core's).
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/vorbench/_paths.py.in"
     "SOURCE_DIR = \"@CMAKE_SOURCE_DIR@\"\nBUILD_PYTHON = \"@Python_EXECUTABLE@\"\n")
configure_file("${CMAKE_CURRENT_BINARY_DIR}/vorbench/_paths.py.in"
               "${CMAKE_CURRENT_BINARY_DIR}/vorbench/_paths.py" @ONLY)
add_custom_target(vorbench_python ALL DEPENDS ${VORBENCH_PYTHON_COPIES} vorbench_python_core)

# The package's tests (pytest, Debian's interpreter, which has numpy): the CLI's bytes from a
# Python run, every reader on every file the CLI writes, bad files, the interpreter lock released,
# the examples. The cases are unittest classes; pytest collects them and fails on any failure.
add_test(NAME python_package
         COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider -rs
                 ${CMAKE_CURRENT_SOURCE_DIR}/tests)
set_tests_properties(python_package PROPERTIES LABELS unit TIMEOUT 900
  ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};VORBENCH_PROGRAM=$<TARGET_FILE:vorbench>;VORBENCH_TEST_DIR=${CMAKE_BINARY_DIR}/test_artefacts/python")

# The acceptance line with the python3 first on PATH (which may be another interpreter than the
# build's, without numpy): set up with python/install.py into a scratch site folder, then
# `python3 -c "import vorbench; print(vorbench.Run(DIR).summary['last']['gain'])"` on a run the
# program makes, its printed gain against summary.json read with json.
add_test(NAME python_path_interpreter
         COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/path_interpreter_check.py)
set_tests_properties(python_path_interpreter PROPERTIES LABELS unit TIMEOUT 300
  SKIP_RETURN_CODE 77
  ENVIRONMENT "VORBENCH_PROGRAM=$<TARGET_FILE:vorbench>;VORBENCH_BUILD_PYTHON=${Python_EXECUTABLE};VORBENCH_PYTHON_DIR=${CMAKE_CURRENT_BINARY_DIR};VORBENCH_TEST_DIR=${CMAKE_BINARY_DIR}/test_artefacts/python_path")
