# Benchmark programs (each prints its figures; see README "Benchmarks").
add_executable(make_meshes make_meshes.cpp)
target_link_libraries(make_meshes PRIVATE OpenMeshCore OpenMeshTools)
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE meshsal_render OpenMeshTools OpenMP::OpenMP_CXX)
