// fuzz/fuzz_om_stages.cpp: .om bytes -> read_mesh, then validate_stage_inputs for every stage that
// reads an .om (segment, saliency, smooth): a file that reads must either pass a stage's checks
// or be refused with meshsal::Error, never crash the check itself. Until <meshsal/validate.h>
// exists this target is fuzz_om with the connectivity check only.
#include "fuzz_common.h"

#if __has_include(<meshsal/validate.h>)
#include <meshsal/validate.h>
#define MESHSAL_FUZZ_HAVE_VALIDATE 1
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  meshsal::Mesh mesh;
  if (!meshsal::fuzz::read(data, size, "om", mesh)) return 0;
  meshsal::fuzz::check_mesh(mesh);
#ifdef MESHSAL_FUZZ_HAVE_VALIDATE
  for (const char* stage : {"segment", "saliency", "smooth"}) {
    try {
      meshsal::validate_stage_inputs(mesh, stage);
    } catch (const meshsal::Error&) {
    }
  }
#endif
  return 0;
}
