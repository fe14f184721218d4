// meshsal/prior.h: a viewing prior mixed into a finished saliency map (off unless asked for).
//
// On the eye-tracking data of ../shared/data/gaze, where people looked depends on where a vertex
// sits on the object as much as on its shape: the height of a vertex alone (its coordinate along
// the up axis) scores a mean LCC of 0.107 and AUC of 0.598 over the 14 meshes, above every
// geometric map measured (docs/evaluation.md). Image saliency models carry the analogous centre
// bias for the same reason. This step makes that prior an explicit, separate option, so that it
// can be given to every method alike (meshsal and both baselines) and its share measured:
//
//     s'(v) = (1 − w) · minmax(s)(v) + w · h(v),   h(v) = (⟨p_v, up⟩ − min) / (max − min),
//
// min and max over the vertices that belong to a face, minmax(s) the map min-max normalised over
// the same vertices (all 0 when constant), w ∈ [0,1] the weight. Vertices without a face get
// h = 0 and s' = (1 − w) · minmax(s) clamped to [0,1] (0 when they had no saliency). A mesh flat
// along the up axis has h = 0 everywhere. The prior is, on purpose, not rotation invariant: it
// assumes the file's up axis is the viewer's (the gaze meshes: +y, the OBJ convention).
//
// Reads and rewrites `meshsal.saliency` and stores `meshsal.run.prior`; the stages that write a
// new map (smooth, the baselines) remove that record, so it is present exactly when the stored
// map has the prior in it. Deterministic; no threads. (The saliency stage can take the same prior
// inside the chain instead: saliency.h's BackgroundPrior::Lowest and height_weight.)
#pragma once

#include <meshsal/geometry.h>  // UpAxis, height_map
#include <meshsal/mesh.h>

namespace meshsal {

struct HeightPriorOptions {
  double weight = 0.5;        ///< w: 0 leaves the (normalised) map, 1 gives the height alone
  UpAxis up = UpAxis::PosY;   ///< the viewer's up direction in the file's coordinates
};

struct HeightPriorResult {
  double min_height = 0.0, max_height = 0.0;  ///< ⟨p, up⟩ over the vertices with a face
  double min_value = 0.0, max_value = 0.0;    ///< the map's range before it was mixed
};

/// Mixes the prior into `meshsal.saliency` (MissingPropertyError naming the smooth stage when the
/// map is absent; InputError when it holds a non-finite value or already has a prior in it, i.e.
/// `meshsal.run.prior` is present; OptionError unless 0 ≤ w ≤ 1).
/// Stores `meshsal.run.prior`; keeps every other property.
HeightPriorResult height_prior(Mesh& mesh, const HeightPriorOptions& options = {});

}  // namespace meshsal
