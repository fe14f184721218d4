add_library(meshsal_cli STATIC cli.cpp)
target_link_libraries(meshsal_cli PUBLIC meshsal_core CLI11::CLI11
                                  PRIVATE OpenMP::OpenMP_CXX)
meshsal_set_warnings(meshsal_cli)

# meshsal_add_app(<name> <library modules it needs>...): one executable per stage or tool.
set(MESHSAL_APP_TARGETS "" CACHE INTERNAL "")
function(meshsal_add_app name)
  add_executable(${name} ${name}.cpp)
  foreach(m IN LISTS ARGN)
    target_link_libraries(${name} PRIVATE meshsal_${m})
  endforeach()
  target_link_libraries(${name} PRIVATE meshsal_cli)
  meshsal_set_warnings(${name})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(MESHSAL_APP_TARGETS ${MESHSAL_APP_TARGETS} ${name} CACHE INTERNAL "")
endfunction()

meshsal_add_app(meshsal-describe describe)
meshsal_add_app(meshsal-inspect core)
meshsal_add_app(meshsal-render render)
# the all-in-one `meshsal` (the target name `meshsal` is the library's)
