// meshsal/saliency.h: the saliency stage, two absorbing Markov chains over the patches (paper
// §4.3–4.6; the solver is meshsal/markov.h).
//
// 1. Patch descriptor z_i = mean of its vertices' `meshsal.zernike`.
// 2. Background seeds (eq. 4): for each segment with at least `min_segment_patches` patches,
//    Sv = mean_i ‖z_i − z̄‖² over its patches; the seeds are all patches of the segment with the
//    smallest Sv (ties: the lowest segment id).
// 3. Graph (§4.4): d̂_ij = ‖z_i − z_j‖ / max ‖z_k − z_l‖; an edge when d̂_ij ≤ `neighbourhood`,
//    weight w_ij = exp(−d̂_ij / σ²), self-loops w_ii = 1. A weight below `weight_tolerance` times
//    the strongest edge weight of i or of j (their nearest neighbours') is dropped: that perturbs
//    each row of D − W by less than tolerance × its diagonal, so the solution changes by no more
//    than its rounding error, and for typical patches (nearest neighbour close, weight ≈ 1) it
//    drops every pair with d̂ > 0.246 at σ² = (2/3)·10⁻², which makes the system sparse. (A
//    tolerance relative to the self-loop alone would cut the only links of a patch whose edges
//    are all weak, whose absorbed time hangs on exactly those links.)
// 4. Background pass: absorbing duplicates of the seeds, y = absorbed time, S_b = minmax(y).
// 5. Foreground pass (§4.6): absorbing duplicates of the patches with S_b > mean(S_b), every patch
//    transient, S_f = 1 − minmax(y_f).
//
// Unreachable patches (the rule): a patch whose graph component (after dropping weights) holds no
// absorbing patch is never absorbed, its absorbed time is infinite. It is given the largest finite
// absorbed time of its pass before normalisation: S_b = 1 (unlike every background patch) and
// S_f = 0 (unlike every foreground patch). This keeps the order the infinite times imply and the
// contrast among the other patches; a warning reports how many patches it concerned.
//
// A vertex with a negative patch id belongs to no patch: S_b = S_f = 0 and no seed flag.
#pragma once

#include <meshsal/geometry.h>  // UpAxis
#include <meshsal/markov.h>
#include <meshsal/mesh.h>

#include <cstddef>
#include <vector>

namespace meshsal {

/// What the graph weights' distances are divided by (the neighbourhood rule always uses the
/// maximum, so the edge set does not depend on it).
enum class DistanceScale {
  Max,     ///< d̂ = d / max d (the paper; default)
  Median,  ///< d̂ = d / median d over all patch pairs (robust to a few outlying patches)
};

/// Which segment gives the background seeds.
enum class BackgroundPrior {
  Variance,  ///< the smallest feature variance, eq. 4 (the paper; default)
  Flattest,  ///< the smallest mean |H| (mean curvature, baselines.h) over its patches
  Lowest,    ///< the smallest mean height along `up` over its patches (where the object stands)
};

struct SaliencyOptions {
  /// σ² of w = exp(−d̂/σ²) on max-normalised distances. The paper's "σ = 10⁻²·2/3" read as σ²
  /// (2/300, the notes' reading) is numerically degenerate on real meshes with these descriptors:
  /// outlying patches get absorbed times of 1e20+, the map hangs on one patch and the
  /// factorisation fails on 3 of 19 real meshes (docs/saliency.md, docs/evaluation.md). The
  /// default is the image absorbing-chain papers' 0.1; `--sigma2 0.00667` gives the literal one.
  double sigma2 = 0.1;
  double neighbourhood = 2.0 / 3.0;  ///< edge when d̂ ≤ this fraction of the largest distance
  double weight_tolerance = 1e-16;   ///< drop weights below this × the endpoints' strongest
                                     ///< edge weight; 0 keeps every pair within the neighbourhood
  int min_segment_patches = 3;       ///< segments with fewer patches cannot be background; lowered
                                     ///< to the largest segment's patch count (with a warning)
  MarkovSolver solver = MarkovSolver::Auto;  ///< how the absorbed time is solved
  DistanceScale distance_scale = DistanceScale::Max;  ///< the weights' d̂ = d / this (see above);
                                                      ///< recorded in the RunRecord only if Median
  /// Options beyond the paper (docs/evaluation.md measures them on the gaze data; recorded in the
  /// RunRecord only when not the default):
  BackgroundPrior background = BackgroundPrior::Variance;  ///< how the background seeds are chosen
  /// > 0 appends one component to every patch descriptor: this weight × the patch's mean of
  /// |H|·ρ, ρ = 1.5 % of the mesh scale (the default descriptor radius), a scale-invariant
  /// curvature of the order of the Zernike moduli.
  double curvature_weight = 0.0;
  /// > 0 appends one component to every patch descriptor: this weight × the patch's mean height
  /// along `up` (geometry.h height_map, in [0,1]): the viewing prior inside the chain.
  double height_weight = 0.0;
  UpAxis up = UpAxis::PosY;  ///< the viewer's up axis (Lowest, height_weight)
};

struct SaliencyResult {
  std::size_t patches = 0;             ///< patches with at least one vertex
  std::size_t segments = 0;            ///< segments holding a patch
  int background_segment = -1;         ///< segment id whose patches are the background seeds
  std::size_t background_seeds = 0;    ///< its patch count
  std::size_t foreground_seeds = 0;    ///< patches with S_b > mean(S_b)
  double max_distance = 0.0;           ///< largest patch descriptor distance (d̂'s denominator)
  double weight_distance_scale = 0.0;  ///< the weights' denominator (max or median distance)
  std::size_t neighbour_pairs = 0;     ///< pairs with d̂ ≤ neighbourhood
  std::size_t edges_kept = 0;          ///< of those, pairs whose weight is kept (see step 3)
  std::size_t unreachable_background = 0;  ///< patches the background pass could not absorb
  std::size_t unreachable_foreground = 0;  ///< patches the foreground pass could not absorb
  std::vector<double> background;      ///< S_b per patch (dense patch index, see patch_ids)
  std::vector<double> foreground;      ///< S_f per patch
  std::vector<int> patch_ids;          ///< the `meshsal.patch` id of each dense patch index
};

/// Runs the stage on a mesh carrying `meshsal.zernike`, `meshsal.segment` and `meshsal.patch`
/// (MissingPropertyError naming the stage to run first otherwise). Writes `meshsal.saliency_
/// background`, `meshsal.saliency_foreground` and `meshsal.seed` per vertex (each vertex its
/// patch's values), keeps every other property, stores `meshsal.run.saliency`. Deterministic for
/// any thread count. Throws OptionError on invalid options; InputError when descriptors have
/// different lengths or are not finite, or a patch spans two segments.
SaliencyResult saliency(Mesh& mesh, const SaliencyOptions& options = {});

/// Steps 1–2 as saliency() runs them, without changing the mesh: what the graph and the passes
/// start from.
struct PatchSetup {
  std::vector<double> descriptors;    ///< n × dim, row-major, in dense patch order (patch_ids)
  std::size_t dim = 0;                ///< the descriptor length (+1 with a curvature weight)
  std::vector<int> background_seeds;  ///< dense patch indices
  std::vector<int> vertex_patch;      ///< per mesh vertex: its dense patch index, −1 for none
};

/// Patch descriptors and background seeds of a mesh carrying `meshsal.zernike`, `.segment` and
/// `.patch` (the same checks and errors as saliency()). Fills `result`'s patch_ids, patches,
/// segments, background_segment and background_seeds.
PatchSetup patch_setup(const Mesh& mesh, const SaliencyOptions& options, SaliencyResult& result);

/// The descriptor-space graph of step 3 over the rows of `descriptors` (n × dim, row-major).
/// `result` (optional) receives max_distance, neighbour_pairs and edges_kept.
AffinityGraph patch_graph(const std::vector<double>& descriptors, std::size_t dim,
                          const SaliencyOptions& options, SaliencyResult* result = nullptr);

/// The same graph as a packed single-precision matrix: the same weights rounded to float, 0 for
/// the pairs patch_graph drops, self-loops 1. What MarkovSolver::Auto solves when the graph is at
/// least 1/16 full (σ² = 0.1: every pair within the neighbourhood is kept).
DenseAffinity dense_patch_graph(const std::vector<double>& descriptors, std::size_t dim,
                                const SaliencyOptions& options, SaliencyResult* result = nullptr);

/// Steps 3–5, what saliency() runs once the seeds are chosen: the graph (packed when Auto and
/// dense_enough (markov.h): at most kMaxDenseNodes patches, at least 1/16 full; else patch_graph's
/// edge list solved by `options.solver`), the background pass from `background_seeds` and the
/// foreground pass. Fills `result`'s background, foreground, foreground_seeds, graph counts and
/// unreachable counts; returns the foreground seeds (dense patch indices).
std::vector<int> absorbing_passes(const std::vector<double>& descriptors, std::size_t dim,
                                  const std::vector<int>& background_seeds, const SaliencyOptions& options,
                                  SaliencyResult& result);

}  // namespace meshsal
