add_library(meshsal_cli STATIC cli.cpp)
target_link_libraries(meshsal_cli PUBLIC meshsal_core CLI11::CLI11
                                  PRIVATE OpenMP::OpenMP_CXX)
set_target_properties(meshsal_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)  # python/ links it too
meshsal_set_warnings(meshsal_cli)

# the whole job of `meshsal` (job.h), shared with the Python binding
add_library(meshsal_job STATIC job.cpp)
target_link_libraries(meshsal_job PUBLIC meshsal_cli meshsal_describe meshsal_segment meshsal_saliency
                                         meshsal_smooth meshsal_baselines meshsal_prior meshsal_render
                                         meshsal_fusion
                                  PRIVATE OpenMP::OpenMP_CXX)  # the thread count (job.cpp)
set_target_properties(meshsal_job PROPERTIES POSITION_INDEPENDENT_CODE ON)
meshsal_set_warnings(meshsal_job)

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
meshsal_add_app(meshsal-segment segment export)
meshsal_add_app(meshsal-inspect core)
meshsal_add_app(meshsal-render render)
meshsal_add_app(meshsal-saliency saliency)
meshsal_add_app(meshsal-smooth smooth prior export fusion)
meshsal_add_app(meshsal-eval evaluation eval baselines describe segment saliency smooth prior export)
# the all-in-one `meshsal` (the target name `meshsal` is the library's)
meshsal_add_app(meshsal-all job export)
set_target_properties(meshsal-all PROPERTIES OUTPUT_NAME meshsal)
# the best view of a map (issue 15); the whole job computes the map when the input lacks it
meshsal_add_app(meshsal-viewpoint job viewpoint)
# saliency-guided simplification; computes the map with the whole job when the input lacks it
meshsal_add_app(meshsal-simplify simplify job export)
