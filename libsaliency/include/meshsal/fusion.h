// meshsal/fusion.h: the default map, a linear fusion of the chain's map with cues it misses.
//
// The paper's chain alone does not agree with people (docs/evaluation.md): on the gaze set its
// map is at chance and below |mean curvature|, and once curvature is known it points away from
// where people look. The fusion keeps the chain as two cues among fifteen and learns, on the dev
// gaze meshes, how much each says about fixations:
//
//   S(v) = minmax( Σ_k w_k · zscore(c_k)(v) )
//
// over the fifteen per-vertex cues c_k below, each z-scored over the mesh's vertices that belong
// to a face (a constant cue gives 0; cue 12 is scaled after). The cues (all invariant to
// rotation, translation and uniform scale; none uses an axis of the file):
//    0 |H|, the mean curvature (baselines.h);          1 log(|H| + 10⁻³ median |H|);
//    2 the chain's smoothed map (meshsal.saliency as the smooth stage wrote it);
//    3 S_f, the chain's foreground pass of the vertex's patch (unsmoothed);
//  and for the descriptors at two scales, z = meshsal.zernike (radius r, the describe stage's)
//  and the coarse descriptors at `coarse_radius` (4 r by default, computed here):
//    4 / 8   ‖z_v − z̄‖, the vertex's distance to the mean descriptor;
//    5 / 9   rarity of its patch: −log Σ_j a_j exp(−‖Z_p − Z_j‖² / h) / Σ_j a_j over the patches
//            j (Z = patch means, a = patch areas, h = the median squared distance of the pairs
//            in every k-th patch's row, k = ⌈patches / 1000⌉);
//    6 / 10  global contrast of its patch: Σ_j a_j ‖Z_p − Z_j‖ / Σ_j a_j;
//    7 / 11  local contrast: ‖Z_p − mean of Z over the patches within two patch rings‖;
//   12 spread curvature: cue 0 (z-scored) times curvature_spread(), one number per mesh, so that
//      the weight of |H| can depend on how its curvature is distributed (machined parts, whose
//      creases people follow, against organic shapes). Its built-in weight is 0 (see
//      default_fusion_weights); `--train-fusion` fits it unless told `--train-without`.
//   13 / 14 protrusion at `protrusion_radius` (r = 1.5 %) and at `coarse_radius` (6 %): how far the
//      vertex stands out of the surface around it along its normal (protrusion() below), > 0 on
//      tips and bumps, < 0 in hollows. Where people look, at equal curvature, is where the shape
//      sticks out (docs/evaluation.md); |H| and the descriptors' moduli do not have the sign.
// Weights come from `meshsal-eval --dataset DIR --train-fusion FILE` (ridge least squares of the
// per-mesh z-scored fixation time on the z-scored cues, every dev mesh weighted alike); the
// defaults are that command's output on ../shared/data/gaze with `--train-without
// spread_curvature`, the protrusions' further ridge chosen by `--choose-cue-ridge` with the
// feature points (default_fusion_weights; docs/evaluation.md says how they score under
// cross-validation, with the ridge chosen and the weights retrained on each fold).
//
// Meshes with more than `coarse_max_vertices` vertices get the coarse descriptors at about
// `coarse_samples` of them, every k-th vertex by index (so the same vertices for a rotated copy),
// and every other vertex takes the descriptor of the nearest sampled vertex along the mesh's edges
// (ties: the lower index; a component without a sample computes its own): a coarse descriptor costs as many triangles as lie within its radius,
// which grows with the resolution. The patch-level cues (3 and 5–7, 9–11) are smoothed before
// they are weighted: each patch's value averaged 3 times with its neighbours' (the patch graph),
// then per vertex over the vertex rings as the smooth stage's explicit rule does at spread 1 (the
// patches differ slightly between a mesh and its rotated copy; smoothing keeps the map's
// invariance at Pearson ≥ 0.99, and it scores better).
// Deterministic for any thread count.
#pragma once

#include <meshsal/mesh.h>

#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace meshsal {

inline constexpr int kFusionCues = 15;

/// 1 / (1 + (κ / 10)²), κ the kurtosis (fourth standardised moment) of `abs_h` over the active
/// vertices, weighted by `area`: ~0 for a mesh whose curvature sits in a few spots (κ in the
/// hundreds: faces, fingertips), 0.3–0.5 for one whose curvature runs along creases (κ ≈ 10–14:
/// the machined dev meshes), 0 when |H| is constant or no active vertex has area. Invariant to
/// rotation, translation and uniform scale. Throws InputError when the lengths differ.
double curvature_spread(const std::vector<double>& abs_h, const std::vector<double>& area,
                        const std::vector<char>& active);

/// +1, or −1 when the signed volume V of the mesh about the centroid of its vertices in a face is
/// negative and encloses something, V < −0.01 · area · mesh_scale (a sphere: V = area · scale / 6):
/// faces wound inwards, or a mirrored copy of a closed or nearly closed mesh. What the protrusion
/// multiplies by, so that "outwards" means the same for such a mesh and its mirror image. An open
/// sheet (a height field, a scan of one side) encloses next to nothing and keeps its winding (+1),
/// as does an empty mesh.
double orientation_sign(const Mesh& mesh);
/// How far each vertex stands out of the surface around it, at `radius` (mesh units):
///   orientation_sign · n_v · (p_v − c_v) / radius,
/// n_v the unit area-weighted vertex normal, c_v the centroid, weighted by corner area (a third
/// of each incident face's area), of the vertices within `radius` of p_v whose normal makes an
/// acute angle with n_v (so that the far side of a thin part does not count). > 0 on tips, bumps
/// and ridges, < 0 in hollows and creases, ~0 on planes and saddles; a sphere of radius ρ ≫ r gives
/// r / (4ρ) (the centroid of the cap within r of a point lies r²/(4ρ) inwards, for r ≤ ρ√2).
/// Invariant to rotation, translation, uniform scale (with the radius), and to mirroring a mesh
/// that encloses a volume (orientation_sign).
/// The vertices among which c_v is taken: every vertex in a face with area when there are at most
/// `max_points` of them (0 = no limit), else every k-th of them in index order (k the smallest that
/// keeps ≤ max_points), which bounds the work on dense meshes; then, when `only` is null, the
/// value is computed at those points only and every other vertex takes that of the point nearest
/// to it along the edges (ties: the lower index; a component without a point computes its own).
/// `only` (one flag per vertex): compute these vertices only, each its own value. Vertices not in
/// a face, without a normal, or not asked: 0.
/// Deterministic for any thread count. Throws OptionError for a radius that is not positive.
std::vector<double> protrusion(const Mesh& mesh, double radius, const std::vector<unsigned char>* only = nullptr,
                               std::size_t max_points = 100000);
/// The cues' names, in order (as in the weights files and the run record).
const std::array<const char*, kFusionCues>& fusion_cue_names();
/// The index of the cue of that name in fusion_cue_names(), or −1 for no such cue.
int fusion_cue_index(const std::string& name);

/// The weights trained on the dev gaze set (see above), the protrusions' weights shrunk by a
/// further ridge (`--cue-ridge`) of 42 each, the value the protocol chooses among 14–400 by an
/// inner cross-validation (`--choose-cue-ridge`: the best held-out gaze LCC among the values
/// whose held-out feature-point percentile is within 0.05 of the best), so that the feature
/// points keep their score.
std::array<double, kFusionCues> default_fusion_weights();
/// The same fit without the further ridge (`--preset gaze`): the best held-out agreement with
/// gaze, and lower feature-point figures (docs/evaluation.md).
std::array<double, kFusionCues> gaze_fusion_weights();

struct FusionOptions {
  std::array<double, kFusionCues> weights = default_fusion_weights();  ///< one per cue
  double coarse_radius = 0.06;              ///< coarse descriptor radius, fraction of mesh_scale
  double protrusion_radius = 0.015;         ///< the fine protrusion's radius, fraction of mesh_scale
  std::size_t coarse_max_vertices = 30000;  ///< up to this many vertices, coarse descriptors at all
  std::size_t coarse_samples = 3000;        ///< above it, at this many (every k-th vertex)
  /// Up to coarse_max_vertices: the coarse descriptors' sharing (DescribeOptions::share_spacing,
  /// in the coarse grid's cells); 0 = each vertex its own.
  double coarse_share_spacing = 0.0;
};

struct FusionResult {
  std::size_t coarse_samples = 0;  ///< vertices whose coarse descriptor was computed
  double min_value = 0.0, max_value = 0.0;  ///< the fused sum's range before normalisation
};

/// The fifteen cues per mesh vertex (row-major n_vertices × kFusionCues), each z-scored over the
/// vertices in a face (the others get 0). Needs meshsal.zernike, meshsal.patch,
/// meshsal.saliency_foreground and meshsal.saliency (MissingPropertyError naming the stage).
std::vector<double> fusion_cues(const Mesh& mesh, const FusionOptions& options = {},
                                FusionResult* result = nullptr);

/// Replaces `meshsal.saliency` (the chain's smoothed map, which it keeps as
/// `meshsal.saliency_chain`) by the fused map in [0,1]; stores `meshsal.run.fusion`. Throws
/// OptionError for non-finite weights or options, MissingPropertyError as fusion_cues.
FusionResult fuse(Mesh& mesh, const FusionOptions& options = {});

/// The fusion's cues that read only the mesh's geometry (the coarse descriptors, the two
/// protrusions, |H|: most of the fusion's time), computed ahead, for a caller with other work to
/// overlap them with (the all-in-one job computes them while the Ncut runs on a thread of its
/// own). The constructor needs no stage's property (OptionError for bad options, InputError as
/// describe for a mesh without extent); it only reads the mesh, so other threads may read it
/// meanwhile. fuse(mesh, options, geometry) is fuse(mesh, options) with these cues: the same bits.
/// There the mesh must have the same vertex and face counts (InputError otherwise; its points and
/// faces must not have changed), and `options` the same radii, sample counts and share spacing
/// (OptionError otherwise; the weights may differ). Cues moved from may only be assigned to or
/// destroyed (using them is a std::logic_error).
class FusionGeometry {
 public:
  explicit FusionGeometry(const Mesh& mesh, const FusionOptions& options = {});
  FusionGeometry(FusionGeometry&&) noexcept;
  FusionGeometry& operator=(FusionGeometry&&) noexcept;
  ~FusionGeometry();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  friend struct FusionGeometryAccess;
};
FusionResult fuse(Mesh& mesh, const FusionOptions& options, const FusionGeometry& geometry);

/// Ridge least squares for the weights: `cues[m]` is mesh m's cue matrix (rows = vertices,
/// z-scored as fusion_cues gives them, in any vertex order) and `target[m]` its ground truth in
/// the same order (NaN = no value, left out). Each mesh's target is z-scored and each mesh counts
/// alike; the intercept is fitted and dropped (the map is min-max normalised). `ridge` is added
/// to the diagonal of the averaged normal equations. The cues named in `held_at_zero` are left
/// out of the fit (weight 0, the others as if those columns did not exist). `cue_ridge` adds a
/// further ridge to the named cues' diagonal entries only (each z-scored cue's entry is about the
/// number of meshes), which shrinks their weights and lets the others take up what they can.
/// An unknown name, or a cue ridge that is negative or not finite, throws OptionError.
std::array<double, kFusionCues> train_fusion(const std::vector<std::vector<double>>& cues,
                                             const std::vector<std::vector<double>>& target,
                                             double ridge = 1.0,
                                             const std::vector<std::string>& held_at_zero = {},
                                             const std::vector<std::pair<std::string, double>>& cue_ridge = {});

/// train_fusion in two steps, so that a fit repeated over subsets of the meshes (a choice by
/// cross-validation) reads each mesh's vertices once: one mesh's share of the normal equations
/// (every cue, the intercept last; (kFusionCues + 1)² and kFusionCues + 1 values, divided by its
/// scored vertices; `used` false for a target with fewer than two values or no spread, which adds
/// nothing), and the solve over any of them, summed in the order given, with train_fusion's ridge,
/// held cues and cue ridges. train_fusion(cues, target, ...) is solve_fusion over
/// fusion_normal_equations of each mesh in order, bit for bit. InputError for lengths that differ;
/// OptionError as train_fusion.
struct FusionNormalEquations {
  std::vector<double> a, b;
  bool used = false;
};
FusionNormalEquations fusion_normal_equations(const std::vector<double>& cues, const std::vector<double>& target);
std::array<double, kFusionCues> solve_fusion(const std::vector<const FusionNormalEquations*>& meshes, double ridge = 1.0,
                                             const std::vector<std::string>& held_at_zero = {},
                                             const std::vector<std::pair<std::string, double>>& cue_ridge = {});
/// Weights file: one line per cue, "name weight" (the order of fusion_cue_names; '#' comments).
void write_fusion_weights(const std::array<double, kFusionCues>& weights, const std::string& path);
std::array<double, kFusionCues> read_fusion_weights(const std::string& path);

}  // namespace meshsal
