# The pytest suite of the Python package: one ctest test per test_*.py file, run against the build tree's package.
# Data: $VOXFUSE_DATA_DIR at run time, else the configured VOXFUSE_DATA_DIR (as the C++ tests, test/support).
if(NOT TARGET voxfuse_python)
  return()
endif()
set(_env
  "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
  "VOXFUSE_DEFAULT_DATA_DIR=${VOXFUSE_DATA_DIR}"
  "VOXFUSE_EXAMPLES_DIR=${PROJECT_SOURCE_DIR}/examples/python"
  "OMP_WAIT_POLICY=PASSIVE")
if(TARGET voxfuse)
  list(APPEND _env "VOXFUSE_CLI=$<TARGET_FILE:voxfuse>")
endif()
file(GLOB _pytest_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(file ${_pytest_files})
  get_filename_component(name ${file} NAME_WE)
  add_test(NAME python.${name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${file}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${_env}" LABELS fast TIMEOUT 300)
endforeach()
