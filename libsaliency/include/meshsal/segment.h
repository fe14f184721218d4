// meshsal/segment.h: the segment stage, Ncut segments (Shi & Malik 2000) and, inside each segment,
// descriptor-aware patches (the paper's §4.2 over-segmentation).
//
// Graph. The nodes are the mesh's vertices, the edges its edges, with the affinity
//   w_ij = exp(−η · ‖n_i − n_j‖² / mean_edges ‖n_a − n_b‖²)
// (n = area-weighted unit vertex normals; η is multiplied by `concave_factor` on concave edges).
// The value reported as `ncut` is the k-way normalized cut of the final partition on this graph,
//   Ncut = Σ_s cut(s, V∖s) / vol(s),  vol(s) = Σ_{i∈s} Σ_j w_ij,
// a number in [0, k]; lower is better. `ncut_value` evaluates it for any partition.
//
// Segments, per connected component (a component never shares a segment with another):
//  1. spectral relaxation: the leading eigenvectors of D^-1/2 (W + offset·I) D^-1/2 by
//     shift-invert Lanczos (Spectra, CHOLMOD factorisation of (1−σ)D − W, σ slightly below 0);
//  2. discretisation: Yu & Shi 2003 (the rotation of the row-normalised eigenvectors closest to a
//     cluster indicator matrix), deterministic initialisation;
//  3. multilevel for components with more than `multilevel_above` vertices: the relaxation and
//     discretisation run on a graph of compact supervertices (farthest-point seeds and their
//     Voronoi cells in the edge metric length·(1 + crease_cost·(1 − w)), so that cells stop at
//     creases; the coarse weights are the sums of the fine ones, so the coarse Ncut of a union of
//     cells equals its fine Ncut, and the coarse eigenproblem is the fine one restricted to
//     vectors constant on cells), projected back to the vertices;
//  4. refinement: greedy moves of boundary vertices to a neighbouring segment while they lower the
//     Ncut (both methods; this is what aligns projected Voronoi boundaries with creases);
//  5. clean-up: every segment is split into its connected pieces; pieces whose area is below
//     `min_fragment` × (area / segments) merge into the adjacent piece with the longest shared
//     boundary (the sum of the lengths of the edges between them). Empty ids are dropped.
// Patches, per segment: `patches` in total, shared out in proportion to segment area (largest
// remainder), at least `min_patches_per_segment` per segment. Seeds are geodesic farthest points
// inside the segment; every vertex joins the seed reached first by a multi-source region growth
// restricted to the segment with the SLIC-like key  sqrt(g² + (descriptor_weight·‖z_v − z_c‖/G)²),
// g the geodesic (edge-path) distance from the centre, z_c the patch's mean descriptor and G the
// median descriptor gradient ‖z_u − z_v‖/|uv| over the mesh's edges (so the descriptor difference
// counts as the length over which it typically builds up; the key is independent of the mesh's
// resolution and units). Centres move to the patch vertex nearest the patch's area centroid,
// `patch_iterations` times. Growth from a fixed centre keeps every patch connected and non-empty.
//
// Counts, components and degenerate input (each clamp is a log_warning):
//  - `segments` larger than the number of vertices that lie on a face is clamped to it; smaller
//    than the number of connected components it is raised to it (a segment is connected). The
//    budget is shared out over components in proportion to their area, at least one each.
//  - a segment gets at most as many patches as it has vertices (so the minimum of 3 is not
//    reached on a segment of one or two vertices, e.g. a stray triangle's component); the total
//    exceeds `patches` when the minimum per segment asks for more.
//  - the final count of segments is "roughly" the request: empty discretisation clusters
//    disappear and disconnected pieces that are not tiny become segments of their own.
//  - vertices on no face (isolated) take the segment and patch of the nearest (Euclidean) vertex
//    on a face; they are not graph nodes and do not count in Ncut or in connectivity.
// Deterministic: the same mesh and options give the same ids for any thread count.
#pragma once

#include <meshsal/mesh.h>

#include <memory>
#include <vector>

namespace meshsal {

enum class SegmentMethod {
  Auto,        ///< multilevel for components larger than `multilevel_above` vertices (default)
  Direct,      ///< full-resolution eigensolve on every component (slow past ~100 K vertices)
  Multilevel,  ///< supervertex graph for every component larger than `supervertices`
};

struct SegmentOptions {
  int segments = 80;                ///< requested Ncut segments over the mesh (paper: ~80)
  int patches = 3000;               ///< requested patches over the mesh (notes: ~3000)
  double eta = 0.5;                 ///< η of the affinity exp(−η‖Δn‖²/mean) (Tao/Cao group: 0.5)
  double concave_factor = 1.0;      ///< η multiplier on concave edges (> 1 cuts creases sooner)
  double diagonal_offset = 0.5;     ///< added to W's diagonal for the eigensolve (reference Ncut)
  SegmentMethod method = SegmentMethod::Auto;  ///< full-resolution or multilevel eigensolve
  int multilevel_above = 1500;      ///< Auto: components with more vertices go multilevel (docs/segment.md)
  int supervertices = 1500;         ///< coarse-graph nodes of the multilevel scheme, over the mesh
  double crease_cost = 10.0;        ///< supervertex growth: edge cost length·(1 + c·(1 − w)) (0 = geodesic)
  int refine_passes = 8;            ///< maximum Ncut-decreasing boundary sweeps (0 = none)
  double min_fragment = 0.1;        ///< pieces below this × (area / segments) merge into a neighbour
  int min_patches_per_segment = 3;  ///< patches per segment at least (paper's seeds need ≥ 3)
  int patch_iterations = 3;         ///< SLIC re-centring rounds after the first growth (0 = none)
  double descriptor_weight = 1.0;   ///< weight of the Zernike difference in the patch key (0 = geodesic)
};

struct SegmentResult {
  int segments = 0;           ///< segments written (ids 0..segments-1)
  int patches = 0;            ///< patches written (ids 0..patches-1)
  double ncut = 0.0;          ///< k-way normalized cut of the segments on the mesh graph
  int components = 0;         ///< connected components of the vertices on faces
  int coarse_nodes = 0;       ///< supervertices used by the multilevel scheme (0 = none)
  double seconds_segments = 0.0;  ///< wall time of the graph and the Ncut (beside other work when a
                                  ///< SegmentPlan's ncut() ran on another thread; not stored in the file)
  double seconds_patches = 0.0;   ///< wall time of the patch part (not stored in the file)
};

/// Runs the stage: needs `meshsal.zernike` (MissingPropertyError "run meshsal-describe first"),
/// writes the int32 vertex properties `meshsal.segment` and `meshsal.patch` (every vertex, ids
/// contiguous from 0, every patch inside one segment, segments and patches connected) and the
/// record `meshsal.run.segment` (options and results, no timings). Throws OptionError on invalid
/// options, InputError on a mesh without faces or with descriptors of unequal lengths,
/// SolverError when the eigensolver fails.
SegmentResult segment(Mesh& mesh, const SegmentOptions& options = {});

/// segment() in three steps, for a caller with other work to do meanwhile (the all-in-one job
/// runs the Ncut on a thread of its own while describe and the fusion's geometric cues run):
///  1. `SegmentPlan plan(mesh, options)` checks the options and builds the vertex graph from the
///     geometry (points, adjacency, the affinities from the normals, areas: the segments need no
///     descriptors). OptionError, or InputError on a mesh without faces.
///  2. `plan.ncut()` computes the Ncut segments on that copy: it reads no mesh, so it may run on
///     another thread while the mesh changes (properties added), and only one thread may call it.
///     A second call does nothing. SolverError as segment().
///  3. `segment(mesh, plan)` (runs ncut() first if it has not run) grows the patches from
///     `meshsal.zernike` and stores what segment(mesh, plan's options) stores: the same bits.
///     The mesh must be the one the plan was made from, with its points and faces unchanged
///     (InputError when its vertex or face count differs); errors as segment().
/// A plan moved from may only be assigned to or destroyed (using it is a std::logic_error).
class SegmentPlan {
 public:
  explicit SegmentPlan(const Mesh& mesh, const SegmentOptions& options = {});
  SegmentPlan(SegmentPlan&&) noexcept;
  SegmentPlan& operator=(SegmentPlan&&) noexcept;
  ~SegmentPlan();
  void ncut();
  const SegmentOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  friend struct SegmentPlanAccess;
};
SegmentResult segment(Mesh& mesh, SegmentPlan& plan);

/// The k-way Ncut (see above) of a per-vertex partition on the mesh graph built with `options`'
/// η and concave factor. `labels` has one id ≥ 0 per vertex; isolated vertices are ignored.
/// Throws InputError when the sizes differ or an id is negative.
double ncut_value(const Mesh& mesh, const std::vector<int>& labels,
                  const SegmentOptions& options = {});

/// A geodesic Voronoi partition into `parts` cells (clamped to the vertices on faces, raised to
/// the number of components): farthest-point seeds in edge-path distance, every vertex labelled
/// by its nearest seed; isolated vertices get -1. The supervertices and the tests' baseline.
std::vector<int> geodesic_voronoi(const Mesh& mesh, int parts);

}  // namespace meshsal
