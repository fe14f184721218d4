include(Catch)

add_library(meshsal_test_main STATIC main.cpp)
target_link_libraries(meshsal_test_main PUBLIC Catch2::Catch2)
add_library(meshsal_test_helpers STATIC helpers.cpp)
target_link_libraries(meshsal_test_helpers PUBLIC meshsal_core Catch2::Catch2 PRIVATE Eigen3::Eigen)
target_compile_definitions(meshsal_test_helpers PUBLIC
  MESHSAL_SHARED_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data"
  MESHSAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MESHSAL_APPS_DIR="${PROJECT_BINARY_DIR}/apps")

# meshsal_add_test(<module> <library modules>...): tests/test_<module>.cpp as its own executable.
# Tests that need ../shared/data print "SKIPPED:" when it is absent; ctest reports them skipped.
function(meshsal_add_test name)
  add_executable(test_${name} test_${name}.cpp)
  foreach(m IN LISTS ARGN)
    target_link_libraries(test_${name} PRIVATE meshsal_${m})
  endforeach()
  target_link_libraries(test_${name} PRIVATE meshsal_test_helpers meshsal_test_main Eigen3::Eigen
                                             OpenMP::OpenMP_CXX)
  meshsal_set_warnings(test_${name})
  # --warn NoTests: a ctest entry that matches no test case fails (a ';' in a test name splits it
  # into two entries that would otherwise both "pass" without running anything).
  catch_discover_tests(test_${name} TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests
                       PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:" LABELS ${name})
endfunction()

meshsal_add_test(io core export)
meshsal_add_test(om_reader core segment saliency smooth)
meshsal_add_test(readers core)   # includes the internal libsaliency/src/readers.h
meshsal_add_test(describe describe baselines)
meshsal_add_test(segment segment describe)
meshsal_add_test(render render)
meshsal_add_test(saliency saliency)
meshsal_add_test(smooth smooth)
meshsal_add_test(fusion fusion describe segment saliency smooth prior)
meshsal_add_test(metrics eval)
meshsal_add_test(baselines baselines eval)
meshsal_add_test(prior prior baselines smooth eval)
meshsal_add_test(evaluation evaluation baselines export)   # runs meshsal-eval too when built
meshsal_add_test(pipeline describe segment saliency smooth fusion)   # runs the built executables too
meshsal_add_test(cli core export fusion)   # runs the built executables
if(MESHSAL_BUILD_APPS)
  add_dependencies(test_cli ${MESHSAL_APP_TARGETS})
endif()
# every file in tests/fuzz-cases/<format>/ (what ever crashed or hung a reader) in a child process
meshsal_add_test(fuzz_cases core)
meshsal_add_test(viewpoint viewpoint render)   # runs meshsal-viewpoint too when built
meshsal_add_test(simplify simplify export)   # runs meshsal-simplify too when built
add_subdirectory(workflow)
