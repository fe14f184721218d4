// meshsal/evaluation.h: the evaluation protocol (module `evaluation`, used by `meshsal-eval`):
// a method with its options scored over a gaze dataset, over the feature points of the PSB
// meshes, and chosen among candidate option sets by cross-validation by mesh.
//
// Gaze dataset (`gaze_dataset`): DIR/meshes/<name>.obj with DIR/per_vertex/<name>_fixation_time.txt
// (one value per OBJ vertex, `nan` = no value), sorted by name. Each mesh's map is computed with
// `compute_map` and scored with metrics.h's `score` (the LCC weighted by `vertex_areas`). A mesh
// whose map cannot be computed (SolverError) is a result, `failed`, left out of the means; bad
// files still throw (InputError naming the mesh).
//
// Describe+segment cache (`EvaluationOptions::cache`): the meshsal method's describe and segment
// results are kept as <cache>/<name>.<key>.segment.om and reused. The key (`cache_key`) is the
// FNV-1a hash, in 16 hex digits, of the meshsal version, every DescribeOptions and SegmentOptions
// value (`options_text`), `MethodSettings::cache_salt` (the apps: the describe and segment flags
// as typed, so that an option added to the CLI before this serialiser knows it still changes the
// key) and the input file's size. Two option sets that differ in any describe or segment value
// never share a file. Files are written atomically (io.h), so concurrent runs are safe.
//
// Feature points (`featurepoint_dataset`): FP/vts/<id>.vts, lines `vertex_index x y z`, the index
// 0-based into MESHES/psb_<id>_*.off; sorted by the numeric id. Per mesh, over its points:
// - percentile of a point: (#vertices whose map value is strictly below the point's vertex's +
//   ½ #vertices with the same value, itself included) / #vertices, over every vertex of the input
//   file; a constant map gives 0.5, a map that is 1 at k points and 0 elsewhere 1 − k/(2n);
// - top share: the fraction of points whose vertex is among the top `top_fraction` of the map:
//   the ceil(top_fraction · n) vertices with the largest values, and every vertex tied with the
//   smallest of them (the AUC positives' tie rule, metrics.h), so that ties never split
//   arbitrarily. (A map that is 0 on more than 80 % of the vertices therefore puts every vertex
//   with 0 in its top 20 %.)
// The position given in the file is compared with the mesh's vertex: points further than
// `FeaturePointOptions::tolerance` × mesh_scale away are counted and warned about (the score
// still uses the vertex index). An index beyond the mesh's vertices is an InputError.
//
// Cross-validation by mesh (`cross_validate`): the meshes, sorted (names; feature points: numeric
// ids), go round robin to the folds: mesh i is in fold i mod K (`round_robin_folds`). Every
// candidate is scored once on every mesh; for each fold the candidate is chosen on the other
// folds' meshes (the training meshes) by the mean LCC, the mean AUC breaking an exact tie, then
// the first candidate; and it is scored on the held-out fold. With feature points, they are folded
// the same way into min(K, count) folds (gaze fold f trains on the feature-point meshes outside
// feature-point fold f, when f < that count, else on all of them), and a candidate is eligible
// for fold f's choice only if its mean percentile on those training feature-point meshes is at
// least the best candidate's there minus `fp_margin`; the gaze rule chooses among the eligible.
// Means are over the defined values (a failed mesh or an undefined LCC is NaN and left out);
// a candidate whose mean is NaN ranks last.
//
// Everything is deterministic (sorted inputs, fixed order of the means); no global state, so
// candidates and meshes may be scored from several threads (each its own Mesh) with the same
// results.
#pragma once

#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/fusion.h>
#include <meshsal/mesh.h>
#include <meshsal/metrics.h>
#include <meshsal/prior.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace meshsal {

enum class SaliencyMethod {
  Meshsal,    ///< describe, segment, saliency, smooth (the paper's method)
  Lee2005,    ///< baselines.h lee2005
  Curvature,  ///< baselines.h curvature_saliency (|mean curvature|)
};

/// "meshsal", "lee2005", "curvature".
const char* saliency_method_name(SaliencyMethod method);

/// One option set: the method and every stage's options. `prior.weight` 0 (the initial value
/// here) means no prior step; > 0 mixes prior.h's height prior into the finished map.
struct MethodSettings {
  SaliencyMethod method = SaliencyMethod::Meshsal;
  DescribeOptions describe;
  SegmentOptions segment;
  SaliencyOptions saliency;
  SmoothOptions smooth;
  Lee2005Options lee;
  HeightPriorOptions prior{0.0, UpAxis::PosY};
  bool fusion = true;      ///< meshsal: fuse the chain's map with the other cues (fusion.h); false = the paper's map
  FusionOptions fusion_options;
  std::string cache_salt;  ///< more text for the cache key (see above); "" for none
};

struct EvaluationOptions {
  MetricOptions metrics;  ///< the gaze scores' options
  std::string cache;      ///< describe+segment cache folder ("" = none; created when absent)
  bool diagnose = false;  ///< meshsal: also score the intermediate maps and the seeds
};

/// Every option value of the struct as text ("radius=0.015;..."), %.17g for numbers.
std::string options_text(const DescribeOptions& options);
std::string options_text(const SegmentOptions& options);

/// The cache key of `settings` for the input file `mesh_path` (see above).
std::string cache_key(const MethodSettings& settings, const std::string& mesh_path);

/// Reads `mesh_path` and runs describe + segment, or reads <cache>/<name>.<key>.segment.om when
/// present (and writes it when not); `cache` "" for none.
void describe_and_segment(Mesh& mesh, const std::string& mesh_path, const std::string& name,
                          const MethodSettings& settings, const std::string& cache = "");

/// Reads the mesh and computes the method's `meshsal.saliency` (then the prior when asked for).
/// `name` names the cache file. Throws what the stages throw (SolverError when a solve fails).
void compute_map(Mesh& mesh, const std::string& mesh_path, const std::string& name,
                 const MethodSettings& settings, const std::string& cache = "");

// ---- gaze dataset --------------------------------------------------------------------------------

struct GazeItem {
  std::string name;          ///< <name> of meshes/<name>.obj
  std::string mesh;          ///< its path
  std::string ground_truth;  ///< per_vertex/<name>_fixation_time.txt
};

/// The dataset's meshes sorted by name, or `only` in its order (InputError for a name without
/// meshes/<name>.obj); IOError when DIR lacks meshes/ or per_vertex/, InputError when empty.
std::vector<GazeItem> gaze_dataset(const std::string& dir, const std::vector<std::string>& only = {});

/// `--diagnose`: the intermediate maps' scores and the seeds (meshsal only).
struct Diagnosis {
  std::vector<std::string> labels;  ///< the maps: descriptor distinctiveness, S_b, S_f, final, oracle, height
  std::vector<double> lcc, auc;     ///< per map
  /// background then foreground seeds: mean GT over their vertices / mean GT, the share of them
  /// among the GT's top `positive_fraction`, their share of the scored vertices
  std::array<double, 6> seeds{};
};

/// The fusion's training data of one gaze mesh: its cues (fusion_cues, rows in the input file's
/// vertex order) and its ground truth, computed with `settings` (the chain's stages; the fusion
/// step itself is not run).
struct FusionSample {
  std::string name;
  std::vector<double> cues;          ///< n × kFusionCues
  std::vector<double> ground_truth;  ///< n
  std::vector<double> areas;         ///< n, vertex areas (the area-weighted LCC)
};
FusionSample fusion_sample(const GazeItem& item, const MethodSettings& settings, const EvaluationOptions& options = {});

/// The fused map of a sample under `weights` (min-max normalised), and its scores.
std::vector<double> fused_map(const FusionSample& sample, const std::array<double, kFusionCues>& weights);

struct MeshEvaluation {
  std::string name;
  std::size_t vertices = 0;  ///< the map's values (failed: the ground truth's)
  bool failed = false;       ///< the map could not be computed (SolverError)
  std::string failure;       ///< its message
  MetricScores scores;       ///< NaN when failed
  bool diagnosed = false;
  Diagnosis diagnosis;
};

/// One mesh of the dataset.
MeshEvaluation evaluate_gaze_mesh(const GazeItem& item, const MethodSettings& settings,
                                  const EvaluationOptions& options = {});

/// Every mesh, in order, with a progress line each at Info level ("[i/n] name ...").
std::vector<MeshEvaluation> evaluate_gaze(const std::vector<GazeItem>& items, const MethodSettings& settings,
                                          const EvaluationOptions& options = {});

// ---- feature points ------------------------------------------------------------------------------

struct FeaturePoint {
  std::size_t vertex = 0;  ///< 0-based vertex of the input file
  Vec3 position{0, 0, 0};  ///< as given in the file
};

/// A .vts file (InputError naming the line for a bad one; IOError when it cannot be opened).
std::vector<FeaturePoint> read_feature_points(const std::string& path);

struct FeaturePointItem {
  std::string id;      ///< <id> of vts/<id>.vts
  std::string name;    ///< the mesh file's stem, psb_<id>_<class>
  std::string mesh;    ///< MESHES/psb_<id>_<class>.off
  std::string points;  ///< the .vts
};

/// Every vts/<id>.vts (numeric ids, sorted numerically) with its mesh; InputError for a .vts
/// without mesh (or with several), IOError for a missing folder, InputError when there is none.
std::vector<FeaturePointItem> featurepoint_dataset(const std::string& featurepoints_dir,
                                                   const std::string& meshes_dir);

struct FeaturePointOptions {
  double top_fraction = 0.2;  ///< the top share's fraction of the vertices, in (0, 1)
  double tolerance = 1e-3;    ///< a point further than this × mesh_scale from its vertex is warned about
};

struct FeaturePointScores {
  std::size_t points = 0;
  double percentile = 0.0;  ///< mean over the points (see above); NaN without points
  double top_share = 0.0;   ///< share of the points in the top `top_fraction`; NaN without points
};

/// The scores of a per-vertex map at the given vertices (see above). InputError for a vertex out
/// of range or a non-finite map value; OptionError for a top_fraction outside (0, 1).
FeaturePointScores feature_point_scores(const std::vector<double>& map, const std::vector<std::size_t>& vertices,
                                        const FeaturePointOptions& options = {});

struct FeaturePointEvaluation {
  std::string id, name;
  std::size_t vertices = 0;
  bool failed = false;  ///< the map could not be computed (SolverError)
  std::string failure;
  FeaturePointScores scores;  ///< NaN when failed
  std::size_t misplaced = 0;  ///< points further than the tolerance from their vertex
  double max_offset = 0.0;    ///< the largest distance point–vertex, in units of mesh_scale
};

FeaturePointEvaluation evaluate_feature_point_mesh(const FeaturePointItem& item, const MethodSettings& settings,
                                                   const EvaluationOptions& options = {},
                                                   const FeaturePointOptions& fp_options = {});

/// Every mesh, in order, with a progress line each at Info level.
std::vector<FeaturePointEvaluation> evaluate_feature_points(const std::vector<FeaturePointItem>& items,
                                                            const MethodSettings& settings,
                                                            const EvaluationOptions& options = {},
                                                            const FeaturePointOptions& fp_options = {});

// ---- cross-validation by mesh -------------------------------------------------------------------

/// Fold f holds the items i with i mod folds == f, ascending. OptionError unless 1 ≤ folds ≤ count.
std::vector<std::vector<std::size_t>> round_robin_folds(std::size_t count, std::size_t folds);

/// One candidate's per-mesh scores, in the datasets' (sorted) order; NaN = failed or undefined.
struct CandidateScores {
  std::vector<double> lcc, auc;                 ///< per gaze mesh
  std::vector<double> fp_percentile, fp_top;    ///< per feature-point mesh (empty: no criterion)
};

/// The gaze and feature-point scores of `evaluate_gaze` / `evaluate_feature_points` results.
CandidateScores candidate_scores(const std::vector<MeshEvaluation>& gaze,
                                 const std::vector<FeaturePointEvaluation>& feature_points = {});

struct CrossValidationOptions {
  std::size_t folds = 2;   ///< K: 2 ≤ K ≤ the gaze meshes (K = meshes: leave one out)
  double fp_margin = 0.05; ///< feature-point eligibility margin on the mean percentile (≥ 0)
};

/// Means over a set of meshes (NaN when no defined value).
struct SetMeans {
  double lcc = 0.0, auc = 0.0, fp_percentile = 0.0, fp_top = 0.0;
};

struct CrossValidationFold {
  std::vector<std::size_t> test;      ///< held-out gaze meshes
  std::vector<std::size_t> fp_test;   ///< held-out feature-point meshes (may be empty)
  std::vector<std::size_t> fp_train;  ///< the feature-point meshes the eligibility used
  std::size_t chosen = 0;             ///< the candidate chosen on the training meshes
  std::vector<char> eligible;         ///< per candidate (all 1 without feature points)
  std::vector<SetMeans> train;        ///< per candidate, on the training meshes
  std::vector<SetMeans> held_out;     ///< per candidate, on the held-out meshes
};

struct CrossValidationResult {
  std::size_t folds = 0, fp_folds = 0;  ///< K, and min(K, feature-point meshes) (0: none)
  std::vector<CrossValidationFold> per_fold;
  SetMeans pooled;     ///< mean over every held-out mesh of its fold's chosen candidate's scores
  SetMeans fold_mean;  ///< mean over the folds of the chosen candidate's held-out means
};

/// The protocol above. OptionError for no candidate, candidates of different mesh counts, K < 2
/// or K > the gaze meshes, a negative margin.
CrossValidationResult cross_validate(const std::vector<CandidateScores>& candidates,
                                     const CrossValidationOptions& options = {});

// ---- choosing how to fit the fusion ------------------------------------------------------------

/// The fusion's cues on a feature-point mesh (fusion_cues, rows in the input file's vertex
/// order, as fusion_sample) and its points' vertices, for choosing how to fit the fusion.
struct FeaturePointSample {
  std::string name;
  std::vector<double> cues;            ///< n × kFusionCues
  std::vector<std::size_t> vertices;   ///< the points' vertices (0-based, the input file's)
};
FeaturePointSample feature_point_sample(const FeaturePointItem& item, const MethodSettings& settings,
                                        const EvaluationOptions& options = {});

/// The fused map of a cue matrix (n × kFusionCues) under `weights`, min-max normalised.
std::vector<double> fused_values(const std::vector<double>& cues, const std::array<double, kFusionCues>& weights);

/// How the fusion's weights are fitted: train_fusion's arguments.
struct FusionFit {
  double ridge = 1.0;
  std::vector<std::string> held_at_zero;
  std::vector<std::pair<std::string, double>> cue_ridge;
};

/// train_fusion on these gaze samples.
std::array<double, kFusionCues> fit_fusion(const std::vector<const FusionSample*>& gaze, const FusionFit& fit);

struct FusionChoiceOptions {
  std::size_t inner_folds = 7;  ///< the inner cross-validation's folds (at most the gaze meshes)
  double fp_margin = 0.05;      ///< the feature-point eligibility margin (CrossValidationOptions)
  MetricOptions metrics;
};

struct FusionChoice {
  std::size_t chosen = 0;
  std::vector<SetMeans> inner;  ///< per candidate, its inner cross-validation's held-out means
  std::vector<char> eligible;   ///< per candidate
  double fp_best = 0.0;         ///< the best held-out feature-point percentile, the reference's included (NaN: none)
};

/// Chooses one of `candidates` the way cross_validate chooses an option set, with every figure
/// held out: the gaze samples go round robin (in the given order) into min(inner_folds, their
/// count) folds, the feature-point samples likewise into as many folds as that, at most their count; for each
/// inner fold the weights are fitted on the other folds' gaze samples and score that fold's gaze
/// and feature-point samples. A candidate is eligible when its mean held-out feature-point
/// percentile is at least the best one's minus fp_margin, the best taken over the candidates and
/// `fp_reference` (per feature-point sample, a reference map's percentile, e.g. Lee 2005's; empty:
/// none); among the eligible, the largest mean LCC, then the largest mean AUC, then the first.
/// Without feature-point samples every candidate is eligible; when none is (all lose to the
/// reference), the one with the best percentile is. Means are pooled over the held-out
/// meshes (NaN left out). OptionError for no candidate, fewer than two gaze samples or
/// inner_folds < 2, a reference of the wrong length.
FusionChoice choose_fusion_fit(const std::vector<const FusionSample*>& gaze,
                               const std::vector<const FeaturePointSample*>& feature_points,
                               const std::vector<double>& fp_reference, const std::vector<FusionFit>& candidates,
                               const FusionChoiceOptions& options = {});

}  // namespace meshsal
