# The Python package `meshsal` (docs/python.md): the pybind11 extension module _meshsal and
# __init__.py, assembled in <build>/python/meshsal/ so that PYTHONPATH=<build>/python imports it,
# and installed into <prefix>/${MESHSAL_PYTHON_INSTALL_DIR}/meshsal. It targets one interpreter,
# Python3_EXECUTABLE (default Debian's /usr/bin/python3, whose NumPy the tests use).
set(MESHSAL_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where `cmake --install` puts the Python package, relative to the prefix")

add_library(meshsal_python_module MODULE src/module.cpp)
target_link_libraries(meshsal_python_module PRIVATE pybind11::module meshsal_job meshsal_export meshsal_eval
                                                    OpenMP::OpenMP_CXX)
target_include_directories(meshsal_python_module PRIVATE ${PROJECT_SOURCE_DIR}/apps)
meshsal_set_warnings(meshsal_python_module)
pybind11_extension(meshsal_python_module)
set_target_properties(meshsal_python_module PROPERTIES
  OUTPUT_NAME _meshsal
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/meshsal)
add_custom_command(TARGET meshsal_python_module POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/meshsal/__init__.py
          ${PROJECT_BINARY_DIR}/python/meshsal/__init__.py)
# the package is part of the default build, with the executables its tests compare against
add_custom_target(meshsal_python ALL DEPENDS meshsal_python_module)

install(TARGETS meshsal_python_module LIBRARY DESTINATION ${MESHSAL_PYTHON_INSTALL_DIR}/meshsal)
install(FILES meshsal/__init__.py DESTINATION ${MESHSAL_PYTHON_INSTALL_DIR}/meshsal)

if(MESHSAL_BUILD_TESTS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/python ${PROJECT_BINARY_DIR}/tests/python)
endif()
