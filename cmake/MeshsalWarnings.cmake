# meshsal_set_warnings(<target>): the project's warning flags, errors when MESHSAL_WERROR is on.
function(meshsal_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wno-unknown-pragmas)
  # GCC 12 reports false positives inside OpenMesh's and Eigen's templates at -O2.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(MESHSAL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
