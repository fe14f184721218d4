// meshsal/metrics.h: agreement of a per-vertex saliency map with a per-vertex ground truth (notes
// §6; the `eval` module, used by `meshsal-eval`).
//
// Every function takes the map and the ground truth as equally long vectors, one value per vertex
// (the input file's vertex order). A NaN in the ground truth means "no value": that vertex is left
// out of every score. The scores are computed over the remaining vertices ("scored vertices"):
//
// - LCC: Pearson correlation of map and ground truth. The weighted variant uses per-vertex weights
//   (e.g. `vertex_areas`, a third of the incident triangles' areas) in the means, variances and
//   covariance. A map (or ground truth) that is constant over the scored vertices has no
//   correlation: NaN is returned ("undefined") and a warning logged.
// - AUC: positives = the ceil(`positive_fraction` · n) scored vertices with the largest ground
//   truth; vertices tied with the smallest positive value are positives too (so ties never split
//   arbitrarily, and there may be slightly more than 20 %). Exact ROC area of the map separating
//   positives from negatives via the Mann–Whitney rank sum with average ranks (a positive and a
//   negative with equal map values count half). A constant map gives exactly 0.5. If every scored
//   vertex is a positive (constant ground truth) the AUC is undefined: NaN and a warning.
// - NSS: the map z-scored over the scored vertices (population standard deviation), averaged over
//   the positives of the AUC. A constant map: NaN ("undefined") and a warning.
// - KLD: KL(gt ‖ map) = Σ p_i · log(ε + p_i / (q_i + ε)), p and q the ground truth and the map
//   each shifted to ≥ 0 (its minimum subtracted when it is negative, otherwise left alone) and
//   normalised to sum 1; ε = `kld_epsilon` (default 1e-12, the MIT saliency benchmark's form of
//   the regularisation). A map that sums to 0 after the shift (all zero) is taken as uniform,
//   a ground truth that does is an InputError. 0 for the ground truth against itself; lower is
//   better.
//
// Errors (InputError): vectors of different lengths (weights too), a NaN or infinite map value at
// a scored vertex, an infinite ground truth value, negative or non-finite weights, and no scored
// vertex at all ("empty ground truth"). OptionError for a `positive_fraction` outside (0, 1).
#pragma once

#include <meshsal/mesh.h>

#include <cstddef>
#include <string>
#include <vector>

namespace meshsal {

struct MetricOptions {
  double positive_fraction = 0.2;  ///< AUC/NSS positives: this fraction of the scored vertices
  double kld_epsilon = 1e-12;      ///< ε of the KLD (see above)
};

/// All scores of one map. NaN marks an undefined score (see above); `lcc_weighted` is NaN when no
/// weights were given.
struct MetricScores {
  double lcc = 0.0;
  double lcc_weighted = 0.0;
  double auc = 0.0;
  double nss = 0.0;
  double kld = 0.0;
  std::size_t scored = 0;     ///< vertices with a ground truth value
  std::size_t positives = 0;  ///< of those, the AUC/NSS positives
};

/// Pearson correlation over the scored vertices; `weights` (optional, same length, ≥ 0) makes it
/// the weighted correlation. NaN (with a warning) when either side is constant.
double lcc(const std::vector<double>& map, const std::vector<double>& gt,
           const std::vector<double>* weights = nullptr);

/// The exact ROC area (see above).
double auc(const std::vector<double>& map, const std::vector<double>& gt,
           const MetricOptions& options = {});

/// The normalised scanpath saliency (see above).
double nss(const std::vector<double>& map, const std::vector<double>& gt,
           const MetricOptions& options = {});

/// KL(gt ‖ map) (see above).
double kld(const std::vector<double>& map, const std::vector<double>& gt,
           const MetricOptions& options = {});

/// Every score at once; `weights` (optional) fills `lcc_weighted`.
MetricScores score(const std::vector<double>& map, const std::vector<double>& gt,
                   const std::vector<double>* weights = nullptr, const MetricOptions& options = {});

/// Per input-file vertex (meshsal::source_vertex_count of them): a third of the areas of the
/// incident triangles, copies made at non-manifold spots folded onto their file vertex; 0 for
/// isolated vertices.
std::vector<double> vertex_areas(const Mesh& mesh);

/// Reads a per-vertex value file: one value per line, `nan` (any case) = no value; blank lines
/// and lines starting with '#' are skipped. IOError when it cannot be opened, InputError (naming
/// the line) for a line that is not a number.
std::vector<double> read_values_txt(const std::string& path);

}  // namespace meshsal
