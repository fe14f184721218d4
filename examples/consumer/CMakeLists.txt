# A program that uses an installed meshsal, as the README's "Using the library" shows:
#   cmake --install build --prefix PREFIX
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build-consumer && build-consumer/app data/bunny.obj     # "8000 values"
# It also compiles each installed header under PREFIX/include/meshsal as the only include of a
# translation unit (target meshsal_header_check, built by default), so that a header that leans on
# an include it does not make itself fails here.
cmake_minimum_required(VERSION 3.18)
project(meshsal_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(meshsal REQUIRED)

add_executable(app main.cpp)
target_link_libraries(app PRIVATE meshsal::meshsal)

# One translation unit per installed header, holding nothing but `#include <meshsal/NAME.h>`.
get_target_property(_meshsal_includes meshsal::core INTERFACE_INCLUDE_DIRECTORIES)
set(_tus "")
foreach(dir IN LISTS _meshsal_includes)
  file(GLOB _headers RELATIVE "${dir}" "${dir}/meshsal/*.h")
  foreach(h IN LISTS _headers)
    string(MAKE_C_IDENTIFIER "${h}" id)
    set(tu "${CMAKE_CURRENT_BINARY_DIR}/header_check/${id}.cpp")
    file(CONFIGURE OUTPUT "${tu}" CONTENT "#include <${h}>\n")
    list(APPEND _tus "${tu}")
  endforeach()
endforeach()
list(LENGTH _tus _n)
if(_n EQUAL 0)
  message(FATAL_ERROR "no installed header found under ${_meshsal_includes}")
endif()
message(STATUS "meshsal: checking that ${_n} installed headers compile on their own")
add_library(meshsal_header_check OBJECT ${_tus})
target_link_libraries(meshsal_header_check PRIVATE meshsal::meshsal)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(meshsal_header_check PRIVATE -Wall -Wextra -Werror)
endif()
add_dependencies(app meshsal_header_check)
