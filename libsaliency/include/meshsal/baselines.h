// meshsal/baselines.h: the methods meshsal is compared with (notes §5), each writing the same
// `meshsal.saliency` property (float, [0,1]) as the smooth stage and, like it, storing its
// RunRecord as `meshsal.run.smooth` (the contract's record of the stage that writes the map), with
// the option "method" naming the baseline.
//
// Mean curvature (both baselines): H = ½ (Δx · n) with the cotangent Laplacian
//     Δx_i = (1 / (2 A_i)) Σ_j (cot α_ij + cot β_ij) (x_j − x_i),
// cotangents clamped to [−19.1, 19.1] (angles of 3° to 177°, as in smooth.h) and A_i the mixed
// Voronoi area (Meyer et al. 2003: Voronoi area for non-obtuse triangles, half / a quarter of the
// triangle's area at an obtuse / other corner). Taking the normal component of Δx keeps boundary
// vertices finite and meaningful (the in-plane part there is the boundary's own curvature). A
// vertex with zero area, no face or a zero normal gets H = 0. |H| is in 1/mesh-units.
//
// Lee, Varshney, Jacobs 2005 ("Mesh saliency"), exactly as the notes §5 describe:
//   G(v, σ) = Σ_{‖x−v‖ ≤ 2σ} |H(x)| exp(−‖x−v‖²/(2σ²)) / Σ_{‖x−v‖ ≤ 2σ} exp(−‖x−v‖²/(2σ²)),
// over the vertices x that belong to a face (Euclidean ball, a spatial grid, one query of radius
// 4·σ_max per vertex shared by all eight Gaussians); S_i = |G(v, σ_i) − G(v, 2σ_i)|,
// σ_i ∈ `scales`·ε, ε = `epsilon_fraction` · meshsal::mesh_scale (the rotation-invariant
// principal-axes diagonal, geometry.h, not the axis-aligned one: the same saliency for a rotated
// copy). Per scale: S_i min-max normalised to [0,1], multiplied by (M_i − m̄_i)², M_i = 1 the
// global maximum and m̄_i the mean of the other local maxima (vertices whose value is ≥ every
// vertex of their `suppression_rings`-ring and > at least one; the first global-maximum vertex by
// index is left out; m̄_i = 0 when there is no other). Sum over scales, min-max normalise.
// Double accumulators throughout. A scale whose range max S_i − min S_i is at most
// `flat_tolerance` × mean |H| has no contrast and contributes 0; when every scale does, the map is
// all 0 (a sphere: constant curvature, a flat map).
//
// Vertices without a face get saliency 0 and are left out of every average. Deterministic and the
// same bytes for any thread count (every vertex's sums are computed by one thread in a fixed
// order). Throws OptionError on invalid options, InputError for a mesh without faces.
#pragma once

#include <meshsal/mesh.h>

#include <cstddef>
#include <vector>

namespace meshsal {

/// Per vertex (mesh vertex order, every vertex): the signed discrete mean curvature H (see above).
std::vector<double> mean_curvature(const Mesh& mesh);

struct Lee2005Options {
  std::vector<double> scales{2, 3, 4, 5, 6};  ///< σ_i in units of ε
  double epsilon_fraction = 0.003;            ///< ε as a fraction of meshsal::mesh_scale
  int suppression_rings = 2;                  ///< local maxima over this k-ring
  double flat_tolerance = 1e-2;               ///< a scale with range ≤ this × mean |H| is flat
};

struct BaselineResult {
  double epsilon = 0.0;          ///< ε in mesh units (lee2005)
  double mean_abs_curvature = 0.0;
  std::size_t flat_scales = 0;   ///< scales without contrast (lee2005)
  std::vector<double> suppression;  ///< (M_i − m̄_i)² per scale (lee2005)
  std::vector<std::size_t> local_maxima;  ///< per scale (lee2005)
  double min_value = 0.0, max_value = 0.0;  ///< range of the map before normalisation
};

/// Lee 2005 multi-scale saliency; writes `meshsal.saliency`, stores `meshsal.run.smooth` with
/// "method": "lee2005". Keeps every other property.
BaselineResult lee2005(Mesh& mesh, const Lee2005Options& options = {});

/// The trivial baseline: |H| min-max normalised (all 0 when constant); writes `meshsal.saliency`,
/// stores `meshsal.run.smooth` with "method": "curvature".
BaselineResult curvature_saliency(Mesh& mesh);

/// The Lee 2005 map without touching the mesh (per mesh vertex; for tests and tools).
std::vector<double> lee2005_map(const Mesh& mesh, const Lee2005Options& options = {},
                                BaselineResult* result = nullptr);

}  // namespace meshsal
