// meshsal/simplify.h: saliency-guided simplification (Lee, Varshney and Jacobs 2005, §5), on
// OpenMesh's Decimater (halfedge collapses ordered by Garland-Heckbert quadric error).
//
// The rule. Each vertex v starts with OpenMesh's area-weighted quadric Q_v (ModQuadricT: the sum
// over its faces of area · plane quadric), amplified by its saliency:
//     Q_v ← (1 + W · s_v) · Q_v,   s_v = (S_v − min S) / (max S − min S) ∈ [0, 1]
// (S the map, `property`; s = 0 everywhere when the map is constant). A halfedge collapse v0 → v1
// (v0 removed, v1 kept at its place) costs (Q_v0 + Q_v1)(p_v1), and after it Q_v1 += Q_v0, exactly
// as in ModQuadricT. So a collapse costs (1 + W·s) times more where it moves salient surface, and
// a vertex that has absorbed salient vertices keeps their weight (the amplified quadrics are what
// accumulates, as in Lee 2005, not a per-collapse factor that would forget the history). With
// W = 0 every factor is exactly 1 and the decimation is OpenMesh's plain quadric decimation, face
// for face (a test checks it). Why the vertex quadrics rather than cost × (1 + W·max(s0, s1)):
// initially Q_v1(p_v1) = 0, so the cost is the removed vertex's own weighted error — the
// saliency of the surface that moves — and the weights travel with the accumulated quadrics;
// the max rule would also block collapses that move non-salient vertices into salient ones,
// which keep their place, and would forget, after a collapse, what the merged vertex stands for.
// Lee 2005 amplifies by λ = 100 above the 30th percentile of a non-linearly suppressed map; a
// linear factor with one weight is easier to state and to tune (docs/simplify.md measures W).
//
// Constraints (OpenMesh's): the link condition (is_collapse_ok: no collapse makes the mesh
// non-manifold, none closes a tetrahedron or a boundary triangle), ModNormalFlippingT (no face's
// normal turns by more than `max_normal_deviation` degrees, 90 = never flip; a face that would
// become degenerate has no normal and is refused too), boundary vertices collapse only along the
// boundary, and with `keep_boundary` not at all (locked).
//
// Non-manifold input. meshsal's reader gives a face that cannot join the mesh manifoldly its own
// copies of its vertices (`meshsal.source_vertex`): the input's non-manifold spots are copies of
// one file vertex. Those vertices (every copy and the file vertex itself) are locked, and no
// collapse may bring two of them into one face, so that the spots stay where they are and the
// output, folded back onto file vertices, has the input's non-manifold spots and no others.
//
// The output replaces the mesh: its vertices are the kept vertices (at their input positions:
// halfedge collapses move no vertex), the file's vertices first, in input file order, then the
// copies at non-manifold spots (rebuilt as the reader does, with `meshsal.source_vertex` and
// `meshsal.source_vertex_count` describing the output itself, so that every exporter writes it as
// a file). Isolated vertices are dropped. The float vertex properties (meshsal.saliency,
// meshsal.saliency_chain, ...) follow the kept vertices (a copy takes its file vertex's value);
// the earlier stages' descriptors and ids (meshsal.zernike, segment, patch, seed) are dropped:
// they describe the input's resolution (ids would no longer be contiguous). The mesh's run
// records are kept and `meshsal.run.simplify` is added. `SimplifyResult::kept` maps the output's
// file vertices back to the input's.
#pragma once

#include <meshsal/mesh.h>

#include <string>
#include <vector>

namespace meshsal {

struct SimplifyOptions {
  /// Target face count, [1, the mesh's face count]; 0 = use `ratio`. The result has at most this
  /// many faces: an interior collapse removes two faces, so it may end one below (a closed mesh's
  /// face count is even); it ends above, with a warning, when no legal collapse is left.
  int faces = 0;
  /// Target as a share of the mesh's faces, (0, 1] (used when `faces` is 0): round(ratio · F),
  /// at least 1.
  double ratio = 0.1;
  /// W of the rule above, >= 0; 0 = plain quadric decimation.
  double saliency_weight = 10.0;
  /// The per-vertex float map S (needed when saliency_weight > 0; any range, min-max normalised).
  std::string property = "meshsal.saliency";
  /// Boundary vertices are never removed (the boundary keeps every vertex and edge).
  bool keep_boundary = false;
  /// ModNormalFlippingT's bound, degrees in (0, 180]: a collapse is refused when a face's normal
  /// would turn by more than this. 90 = only flips are refused (OpenMesh's default).
  double max_normal_deviation = 90.0;
};

struct SimplifyResult {
  int input_faces = 0;      ///< faces before
  int input_vertices = 0;   ///< vertices before (copies included)
  int target_faces = 0;     ///< the target the options resolved to
  int output_faces = 0;     ///< faces after
  int output_vertices = 0;  ///< vertices after (copies included)
  int collapses = 0;        ///< halfedge collapses done
  int locked = 0;           ///< vertices locked (boundary with keep_boundary, non-manifold spots)
  bool reached = true;      ///< output_faces <= target_faces
  double seconds = 0.0;     ///< time of the decimation alone (renumbering, heap, collapses; not the rebuild)
  /// For each output file vertex i (0 .. source_vertex_count − 1 of the output), the input file
  /// vertex it is.
  std::vector<int> kept;
};

/// The face count `options` asks for on a mesh of `faces` faces: OptionError when `faces` < 0 or
/// `ratio` is outside (0, 1]; InputError when `faces` > the mesh's face count.
int simplify_target_faces(const SimplifyOptions& options, int mesh_faces);

/// Simplifies the mesh in place (see above). Throws OptionError on invalid options (ratio,
/// saliency_weight < 0 or not finite, max_normal_deviation), InputError when the target exceeds
/// the face count or the map has a non-finite value, MissingPropertyError when saliency_weight > 0
/// and the mesh lacks the float vertex property `property`. Deterministic: the same result for
/// any thread count (the set-up runs in parallel, the collapses one after another).
SimplifyResult simplify(Mesh& mesh, const SimplifyOptions& options = {});

}  // namespace meshsal
