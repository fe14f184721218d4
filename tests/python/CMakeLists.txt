# The Python package's tests (pytest from Debian's python3-pytest, for the interpreter the
# package was built for). They import the package from <build>/python and compare it with the
# executables in <build>/apps (MESHSAL_APPS_DIR). One pytest process for all but the Open3D
# example, so that the maps several tests compare are computed once (conftest.py); Open3D's is
# its own entry, reported SKIPPED without python3-open3d. (Names: add_test refuses ':' and spaces
# under CMake 3.18's policies.)
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pytest" RESULT_VARIABLE _meshsal_pytest_missing
                OUTPUT_QUIET ERROR_QUIET)
if(_meshsal_pytest_missing)
  message(STATUS "meshsal: Python tests skipped (${Python3_EXECUTABLE} lacks NumPy or pytest: "
                 "python3-numpy python3-pytest)")
  return()
endif()
set(_meshsal_pytest_env
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
    "MESHSAL_APPS_DIR=${PROJECT_BINARY_DIR}/apps"
    "MESHSAL_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "PYTHONDONTWRITEBYTECODE=1")
set(_meshsal_pytest ${Python3_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider)
add_test(NAME python.package
         COMMAND ${_meshsal_pytest} ${CMAKE_CURRENT_SOURCE_DIR}
                 --ignore=${CMAKE_CURRENT_SOURCE_DIR}/test_open3d.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME python.open3d
         COMMAND ${_meshsal_pytest} ${CMAKE_CURRENT_SOURCE_DIR}/test_open3d.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(python.package python.open3d PROPERTIES ENVIRONMENT "${_meshsal_pytest_env}"
                     LABELS python)
set_tests_properties(python.open3d PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED")
