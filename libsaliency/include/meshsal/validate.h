// meshsal/validate.h: the values a stage is handed, checked before it uses them.
//
// Reading a `.om` checks its structure (meshsal/io.h); this checks its meaning, so that a file whose
// properties were edited into nonsense is refused by the stage that needs them, naming the
// property, instead of steering a solver into garbage or an index out of bounds:
//   meshsal.zernike       every vertex the same length (1 to 1024 values), all finite
//   meshsal.segment       ids >= 0, contiguous from 0 (every id in 0..k-1 used), fewer than vertices
//   meshsal.patch         the same, and every patch inside one segment
//   meshsal.saliency_*    finite
// Each stage function (segment, saliency, smooth, fuse, ...) calls this on entry; the apps get it
// through them.
#pragma once

#include <meshsal/mesh.h>

#include <string>

namespace meshsal {

/// Checks the properties `stage` reads ("segment", "saliency", "smooth", "fusion", "prior",
/// "render", "eval"): MissingPropertyError when one is absent or mistyped, InputError naming the
/// property and a vertex when its values are unusable. An unknown stage name is an OptionError.
void validate_stage_inputs(const Mesh& mesh, const std::string& stage);

/// The single checks, for callers that need one property (same errors as above).
void validate_descriptors(const Mesh& mesh, const std::string& stage);
void validate_segments(const Mesh& mesh, const std::string& stage);
void validate_patches(const Mesh& mesh, const std::string& stage);  ///< ids, and nesting in segments when present
void validate_map(const Mesh& mesh, const char* property_name, const std::string& stage);  ///< a float vertex map

}  // namespace meshsal
