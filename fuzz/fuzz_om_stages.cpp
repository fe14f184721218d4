// fuzz/fuzz_om_stages.cpp: .om bytes -> read_mesh, then validate_stage_inputs for every stage that
// reads an .om (segment, saliency, smooth, fusion, prior): a file that reads must either pass a
// stage's checks or be refused with meshsal::Error, never crash the check itself.
#include "fuzz_common.h"

#include <meshsal/validate.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  meshsal::Mesh mesh;
  if (!meshsal::fuzz::read(data, size, "om", mesh)) return 0;
  meshsal::fuzz::check_mesh(mesh);
  for (const char* stage : {"segment", "saliency", "smooth", "fusion", "prior"}) {
    try {
      meshsal::validate_stage_inputs(mesh, stage);
    } catch (const meshsal::Error&) {
    }
  }
  return 0;
}
