# The library is one static library per stage over a shared core, so that a stage builds and is
# tested on its own; `meshsal::meshsal` links them all (what a program that uses meshsal wants).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(MESHSAL_MODULES "" CACHE INTERNAL "")
# meshsal_add_module(<name> SOURCES ... [DEPENDS <module>...] [PRIVATE_LIBS ...])
function(meshsal_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPENDS;PRIVATE_LIBS" ${ARGN})
  set(target meshsal_${name})
  add_library(${target} STATIC ${M_SOURCES})
  add_library(meshsal::${name} ALIAS ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_definitions(${target} PRIVATE MESHSAL_VERSION="${PROJECT_VERSION}")
  target_link_libraries(${target} PUBLIC OpenMeshCore
    PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX ${M_PRIVATE_LIBS})
  foreach(dep IN LISTS M_DEPENDS)
    target_link_libraries(${target} PUBLIC meshsal_${dep})
  endforeach()
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  meshsal_set_warnings(${target})
  set(MESHSAL_MODULES ${MESHSAL_MODULES} ${target} CACHE INTERNAL "")
endfunction()

meshsal_add_module(core SOURCES src/io.cpp src/read_obj.cpp src/read_off.cpp src/read_om.cpp src/read_ply.cpp
                                src/read_stl.cpp
                                src/log.cpp src/properties.cpp src/validate.cpp
                                src/geometry.cpp
                                src/spatial.cpp src/kernels.cpp)
meshsal_add_module(export SOURCES src/colormap.cpp src/export.cpp DEPENDS core)
meshsal_add_module(describe SOURCES src/describe.cpp DEPENDS core)
# The descriptor's hot loops are written to vectorise: -O3 lets GCC do it, and without
# -fno-trapping-math it will not turn float comparisons into selects (values do not change).
# -ffp-contract=off: its loops also have an AVX-512 clone (MESHSAL_WIDE_CLONES, simd.h), which must
# not fuse multiplies and adds, so that every clone gives the baseline's bits.
set_source_files_properties(src/describe.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-trapping-math;-ffp-contract=off")
meshsal_add_module(segment SOURCES src/segment.cpp src/segment_graph.cpp src/segment_ncut.cpp
                            src/segment_patches.cpp
                   DEPENDS core PRIVATE_LIBS CHOLMOD::CHOLMOD Spectra::Spectra)
# the saliency stage uses mean_curvature for its options beyond the paper
meshsal_add_module(baselines SOURCES src/baselines.cpp DEPENDS core)
meshsal_add_module(saliency SOURCES src/markov.cpp src/saliency.cpp DEPENDS core baselines PRIVATE_LIBS CHOLMOD::CHOLMOD)
# The packed graph's weight and product loops (simd.h) vectorise only when sqrt need not set errno
# and comparisons may become selects; neither changes a value.
set_source_files_properties(src/markov.cpp src/saliency.cpp PROPERTIES COMPILE_OPTIONS
                            "-O3;-fno-trapping-math;-fno-math-errno")
meshsal_add_module(smooth SOURCES src/smooth.cpp DEPENDS core PRIVATE_LIBS CHOLMOD::CHOLMOD)
meshsal_add_module(render SOURCES src/render.cpp src/font5x7.cpp DEPENDS core export PRIVATE_LIBS PNG::PNG)
meshsal_add_module(eval SOURCES src/metrics.cpp DEPENDS core)
meshsal_add_module(prior SOURCES src/prior.cpp DEPENDS core)
# the default map: the chain's map fused with curvature and descriptor contrasts (fusion.h)
meshsal_add_module(fusion SOURCES src/fusion.cpp DEPENDS core describe baselines smooth)
# its contrast rows (exp and sqrt, simd.h clones) vectorise only without errno and trapping math
set_source_files_properties(src/fusion.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-trapping-math;-fno-math-errno")
meshsal_add_module(evaluation SOURCES src/evaluation.cpp DEPENDS core describe segment saliency smooth baselines prior eval export fusion)
# saliency-guided simplification on OpenMesh's Decimater (simplify.h)
meshsal_add_module(simplify SOURCES src/simplify.cpp DEPENDS core PRIVATE_LIBS OpenMeshTools)
# best views of a map (issue 15): an id-buffer rasteriser with render's camera conventions
meshsal_add_module(viewpoint SOURCES src/viewpoint.cpp DEPENDS core render)

add_library(meshsal INTERFACE)
add_library(meshsal::meshsal ALIAS meshsal)
target_link_libraries(meshsal INTERFACE ${MESHSAL_MODULES})

install(TARGETS meshsal ${MESHSAL_MODULES} EXPORT meshsalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/meshsal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT meshsalTargets NAMESPACE meshsal:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/meshsal)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/meshsalConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/meshsalConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/meshsal)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/meshsalConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/meshsalConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/meshsalConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/FindCHOLMOD.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/meshsal)
