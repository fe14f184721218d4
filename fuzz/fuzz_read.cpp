// fuzz/fuzz_read.cpp: libFuzzer target of read_mesh for one format, MESHSAL_FUZZ_FORMAT ("obj",
// "off", "ply", "stl" or "om"; fuzz/CMakeLists.txt builds one executable per format).
#include "fuzz_common.h"

#ifndef MESHSAL_FUZZ_FORMAT
#error "MESHSAL_FUZZ_FORMAT must name the format (fuzz/CMakeLists.txt sets it)"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  meshsal::Mesh mesh;
  if (meshsal::fuzz::read(data, size, MESHSAL_FUZZ_FORMAT, mesh)) meshsal::fuzz::check_mesh(mesh);
  return 0;
}
