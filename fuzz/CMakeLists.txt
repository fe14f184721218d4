# libFuzzer targets of meshsal's readers: every input must read or throw meshsal::Error, never
# crash, hang or exhaust memory (docs/robustness.md). Built with -DMESHSAL_BUILD_FUZZERS=ON and
# Clang; `cmake --build DIR --target fuzzers` builds them and the one library module they link
# (meshsal_core), nothing else. scripts/fuzz.sh configures, builds, makes the corpora and runs them.
#
#   fuzz_obj fuzz_off fuzz_ply fuzz_stl fuzz_om   bytes -> read_mesh(istream, format)
#   fuzz_om_stages                                 .om bytes -> read_mesh, then
#                                                  validate_stage_inputs for each stage that reads one
#
# The library modules the targets link get -fsanitize=fuzzer-no-link (coverage feedback), the
# targets -fsanitize=fuzzer (libFuzzer's main). Sanitizers come from MESHSAL_SANITIZE, as for any
# build (scripts/fuzz.sh: address,undefined). A fuzz build is for the fuzzers: other executables of
# the same build folder link the instrumented core and need a sanitizer runtime (ASan/UBSan
# provide the coverage hooks) to link.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MESHSAL_BUILD_FUZZERS needs Clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}: "
                      "configure with CXX=clang++-14 (scripts/fuzz.sh does)")
endif()

set(MESHSAL_FUZZ_MODULES core)   # what the targets link, instrumented for coverage
foreach(m IN LISTS MESHSAL_FUZZ_MODULES)
  target_compile_options(meshsal_${m} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()

function(meshsal_add_fuzzer name source)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(m IN LISTS MESHSAL_FUZZ_MODULES)
    target_link_libraries(${name} PRIVATE meshsal_${m})
  endforeach()
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  meshsal_set_warnings(${name})
  set(MESHSAL_FUZZERS ${MESHSAL_FUZZERS} ${name} PARENT_SCOPE)
endfunction()

set(MESHSAL_FUZZERS "")
foreach(fmt obj off ply stl om)
  meshsal_add_fuzzer(fuzz_${fmt} fuzz_read.cpp)
  target_compile_definitions(fuzz_${fmt} PRIVATE MESHSAL_FUZZ_FORMAT="${fmt}")
endforeach()
meshsal_add_fuzzer(fuzz_om_stages fuzz_om_stages.cpp)

add_custom_target(fuzzers DEPENDS ${MESHSAL_FUZZERS})
