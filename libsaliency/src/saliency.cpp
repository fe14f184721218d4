#include <meshsal/baselines.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/saliency.h>
#include <meshsal/validate.h>

#include "fastmath.h"
#include "simd.h"
#include "select.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

namespace meshsal {

namespace {

using detail::exp_nonpositive;

void check_options(const SaliencyOptions& o) {
  if (!(o.sigma2 > 0.0) || !std::isfinite(o.sigma2)) throw OptionError("saliency: sigma2 must be > 0");
  if (!(o.neighbourhood > 0.0) || o.neighbourhood > 1.0)
    throw OptionError("saliency: neighbourhood must be in (0, 1]");
  if (!(o.weight_tolerance >= 0.0) || o.weight_tolerance >= 1.0)
    throw OptionError("saliency: weight tolerance must be in [0, 1)");
  if (o.min_segment_patches < 1) throw OptionError("saliency: min segment patches must be >= 1");
  if (!(o.curvature_weight >= 0.0) || !std::isfinite(o.curvature_weight))
    throw OptionError("saliency: curvature weight must be >= 0");
  if (!(o.height_weight >= 0.0) || !std::isfinite(o.height_weight))
    throw OptionError("saliency: height weight must be >= 0");
}

double squared_distance(const double* a, const double* b, std::size_t dim) {
  double s = 0.0;
  for (std::size_t k = 0; k < dim; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return s;
}

// out[j − j0] = squared_distance(z_i, z_j) for j in [j0, n), from the transposed descriptors
// zt (dim × n): the loop over j vectorises, and each value is summed in the same order (k = 0, 1,
// …) with the same operations as squared_distance, so it is the same double.
MESHSAL_AVX2_CLONES
void squared_distance_row(const std::vector<double>& zt, int n, std::size_t dim, int i, int j0, double* out) {
  const std::size_t ns = static_cast<std::size_t>(n);
  for (int j = j0; j < n; ++j) out[j - j0] = 0.0;
  for (std::size_t k = 0; k < dim; ++k) {
    const double zik = zt[k * ns + static_cast<std::size_t>(i)];
    const double* row = &zt[k * ns];
#pragma omp simd
    for (int j = j0; j < n; ++j) {
      const double t = zik - row[j];
      out[j - j0] += t * t;
    }
  }
}

// One row of the packed graph: out[j] = float(w_ij) for the pairs after i, from their squared
// distances d2; 0 beyond the neighbourhood or below the tolerance (kept = threshold ≤ w). Returns
// the number of neighbours (d̂ ≤ neighbourhood); *kept gets the number of positive weights.
MESHSAL_AVX2_CLONES
int weights_row(const double* d2, const double* threshold, int len, double inv_scale, double neighbourhood,
                double exponent, float* out, int* kept) {
  int neighbours = 0, positive = 0;
  for (int j = 0; j < len; ++j) {
    const double dh = std::sqrt(d2[j]) * inv_scale;
    const bool near = dh <= neighbourhood;
    const double w = exp_nonpositive(dh * exponent);
    const float value = near && w > 0.0 && w >= threshold[j] ? static_cast<float>(w) : 0.0f;
    out[j] = value;
    neighbours += near;
    positive += value > 0.0f;
  }
  *kept = positive;
  return neighbours;
}

// Sorted distinct values of `ids` that are >= 0, and each value's rank.
std::vector<int> distinct_ids(const std::vector<int>& ids) {
  std::vector<int> out;
  for (int id : ids)
    if (id >= 0) out.push_back(id);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}
int rank_of(const std::vector<int>& sorted, int id) {
  return static_cast<int>(std::lower_bound(sorted.begin(), sorted.end(), id) - sorted.begin());
}

// Absorbed times with the unreachable rule applied: an infinite time becomes the largest finite
// one. Returns false (and leaves `y` untouched) when no node is absorbed at all.
bool clamp_unreachable(std::vector<double>& y) {
  double finite_max = -1.0;
  for (double t : y)
    if (std::isfinite(t)) finite_max = std::max(finite_max, t);
  if (finite_max < 0.0) return false;
  for (double& t : y)
    if (!std::isfinite(t)) t = finite_max;
  return true;
}

const char* solver_name(MarkovSolver s) {
  switch (s) {
    case MarkovSolver::Auto: return "auto";
    case MarkovSolver::Cholesky: return "cholesky";
    case MarkovSolver::Dense: return "dense";
    case MarkovSolver::ConjugateGradient: return "cg";
  }
  return "?";
}

}  // namespace

namespace {

// What both graph forms share: the largest distance (d̂'s denominator), the weights' scale and
// each patch's strongest edge weight (the tolerance's reference, see patch_graph).
struct GraphScales {
  std::vector<double> zt;  // descriptors transposed: dim × n
  double inv_scale = 0.0;  // 1 / max distance (0 if all descriptors are equal)
  double wfactor = 1.0;    // d̂ of the weights = d̂ · wfactor
  double max_d = 0.0, weight_d = 0.0;
  std::vector<double> strongest;
};

GraphScales graph_scales(const std::vector<double>& z, std::size_t dim, int n, const SaliencyOptions& o) {
  GraphScales g;
  // Largest distance and each patch's nearest neighbour: every pair once (upper triangle), rows in
  // parallel, the column minima per thread; max and min are exact in any order.
  std::vector<double> row_max(static_cast<std::size_t>(n), 0.0),
      row_min(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  g.zt.resize(z.size());
  for (int i = 0; i < n; ++i)
    for (std::size_t k = 0; k < dim; ++k) g.zt[k * static_cast<std::size_t>(n) + static_cast<std::size_t>(i)] = z[i * dim + k];
#pragma omp parallel
  {
    std::vector<double> d2(static_cast<std::size_t>(n)), col_min(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
#pragma omp for schedule(dynamic, 16)
    for (int i = 0; i < n; ++i) {
      squared_distance_row(g.zt, n, dim, i, i + 1, d2.data());
      double hi = 0.0, lo = std::numeric_limits<double>::infinity();
      for (int j = i + 1; j < n; ++j) {
        const double d = d2[j - i - 1];
        hi = std::max(hi, d), lo = std::min(lo, d);
        col_min[j] = std::min(col_min[j], d);
      }
      row_max[i] = hi, row_min[i] = std::min(row_min[i], lo);
    }
#pragma omp critical
    for (int j = 0; j < n; ++j) row_min[j] = std::min(row_min[j], col_min[j]);
  }
  g.max_d = n > 0 ? std::sqrt(*std::max_element(row_max.begin(), row_max.end())) : 0.0;
  g.inv_scale = g.max_d > 0.0 ? 1.0 / g.max_d : 0.0;
  // The weights' scale: the maximum (paper) or the median over all pairs (exact: the order
  // statistic of every pair's distance, a deterministic value whatever the thread count).
  g.weight_d = g.max_d;
  if (o.distance_scale == DistanceScale::Median && n > 1) {
    std::vector<double> all;
    all.reserve(static_cast<std::size_t>(n) * static_cast<std::size_t>(n - 1) / 2);
    std::vector<double> d2(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      squared_distance_row(g.zt, n, dim, i, i + 1, d2.data());
      all.insert(all.end(), d2.begin(), d2.begin() + (n - i - 1));
    }
    g.weight_d = std::sqrt(detail::kth_smallest(all, all.size() / 2));
    if (!(g.weight_d > 0.0)) g.weight_d = g.max_d;
  }
  const double inv_weight = g.weight_d > 0.0 ? 1.0 / g.weight_d : 0.0;
  g.wfactor = inv_weight / (g.inv_scale > 0.0 ? g.inv_scale : 1.0);
  // The tolerance is relative to each patch's strongest edge (the nearest neighbour's weight), a
  // lower bound of its row of D − W: a dropped weight then perturbs every row by less than
  // tolerance × its diagonal, also for a patch whose edges are all weak (whose absorbed time is
  // huge and hangs on exactly those weights).
  g.strongest.assign(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    const double dh = std::sqrt(row_min[i]) * g.inv_scale;
    if (dh <= o.neighbourhood) g.strongest[i] = std::exp(-dh * g.wfactor / o.sigma2);
  }
  return g;
}

int descriptor_count(const std::vector<double>& z, std::size_t dim) {
  if (dim == 0 || z.size() % dim) throw OptionError("patch_graph: descriptor array is not n x dim");
  if (z.size() / dim > static_cast<std::size_t>(std::numeric_limits<int>::max() / 2))
    throw OptionError("patch_graph: too many patches");
  return static_cast<int>(z.size() / dim);
}

void fill_result(const GraphScales& g, std::size_t neighbours, std::size_t kept, SaliencyResult* result) {
  if (!result) return;
  result->max_distance = g.max_d;
  result->weight_distance_scale = g.weight_d;
  result->neighbour_pairs = neighbours;
  result->edges_kept = kept;
}

}  // namespace

AffinityGraph patch_graph(const std::vector<double>& z, std::size_t dim, const SaliencyOptions& o,
                          SaliencyResult* result) {
  check_options(o);
  const int n = descriptor_count(z, dim);
  const GraphScales sc = graph_scales(z, dim, n, o);

  // Edges with d̂ ≤ neighbourhood and w ≥ tolerance × min(strongest), per row, joined in row order.
  std::vector<std::vector<WeightedEdge>> rows(static_cast<std::size_t>(n));
  std::vector<std::size_t> row_neighbours(static_cast<std::size_t>(n), 0);
#pragma omp parallel
  {
    std::vector<double> d2(static_cast<std::size_t>(n));
#pragma omp for schedule(dynamic, 16)
    for (int i = 0; i < n; ++i) {
      squared_distance_row(sc.zt, n, dim, i, i + 1, d2.data());
      rows[i].reserve(static_cast<std::size_t>(n - i - 1));  // no regrowth (page faults dominate)
      std::size_t neighbours = 0;
      for (int j = i + 1; j < n; ++j) {
        const double dh = std::sqrt(d2[j - i - 1]) * sc.inv_scale;
        if (dh > o.neighbourhood) continue;
        ++neighbours;
        const double w = std::exp(-dh * sc.wfactor / o.sigma2);
        if (w > 0.0 && w >= o.weight_tolerance * std::min(sc.strongest[i], sc.strongest[j])) rows[i].push_back({i, j, w});
      }
      row_neighbours[i] = neighbours;
    }
  }
  AffinityGraph g;
  g.self_loop.assign(static_cast<std::size_t>(n), 1.0);
  std::size_t total = 0, neighbours = 0;
  for (int i = 0; i < n; ++i) total += rows[i].size(), neighbours += row_neighbours[i];
  g.edges.reserve(total);
  for (auto& r : rows) g.edges.insert(g.edges.end(), r.begin(), r.end());
  fill_result(sc, neighbours, total, result);
  return g;
}

DenseAffinity dense_patch_graph(const std::vector<double>& z, std::size_t dim, const SaliencyOptions& o,
                                SaliencyResult* result) {
  check_options(o);
  const int n = descriptor_count(z, dim);
  const GraphScales sc = graph_scales(z, dim, n, o);
  DenseAffinity w(n);
  std::vector<std::size_t> row_neighbours(static_cast<std::size_t>(n), 0), row_kept(static_cast<std::size_t>(n), 0);
  const double exponent = -sc.wfactor / o.sigma2;
#pragma omp parallel
  {
    std::vector<double> d2(static_cast<std::size_t>(n)), threshold(static_cast<std::size_t>(n));
#pragma omp for schedule(dynamic, 16)
    for (int i = 0; i < n; ++i) {
      squared_distance_row(sc.zt, n, dim, i, i + 1, d2.data());
      for (int j = i + 1; j < n; ++j) threshold[j - i - 1] = o.weight_tolerance * std::min(sc.strongest[i], sc.strongest[j]);
      float* out = w.row(i);
      out[0] = 1.0f;
      int kept = 0;
      row_neighbours[i] = static_cast<std::size_t>(
          weights_row(d2.data(), threshold.data(), n - i - 1, sc.inv_scale, o.neighbourhood, exponent, out + 1, &kept));
      row_kept[i] = static_cast<std::size_t>(kept);
    }
  }
  std::size_t neighbours = 0, kept = 0;
  for (int i = 0; i < n; ++i) neighbours += row_neighbours[i], kept += row_kept[i];
  fill_result(sc, neighbours, kept, result);
  return w;
}

std::vector<int> absorbing_passes(const std::vector<double>& z, std::size_t dim,
                                  const std::vector<int>& background_seeds, const SaliencyOptions& o,
                                  SaliencyResult& r) {
  check_options(o);
  const int n = descriptor_count(z, dim);
  // Auto: the packed single-precision form when the graph is at least 1/16 full (σ² = 0.1 keeps
  // every pair within the neighbourhood), else the sparse edge list (small σ²).
  DenseAffinity dense;
  AffinityGraph sparse;
  bool packed = false;
  if (o.solver == MarkovSolver::Auto && n <= kMaxDenseNodes) {
    dense = dense_patch_graph(z, dim, o, &r);
    packed = dense_enough(static_cast<std::size_t>(n), r.edges_kept);
    if (!packed) dense = DenseAffinity();
  }
  if (!packed) sparse = patch_graph(z, dim, o, &r);
  auto absorbed = [&](const std::vector<int>& seeds, AbsorbedTimeReport* rep) {
    return packed ? absorbed_time(dense, seeds, rep) : absorbed_time(sparse, seeds, o.solver, rep);
  };

  AbsorbedTimeReport rep;
  std::vector<double> y = absorbed(background_seeds, &rep);
  r.unreachable_background = rep.unreachable;
  clamp_unreachable(y);  // the seeds themselves are always absorbed
  r.background = min_max_normalised(y);

  double mean = 0.0;
  for (double s : r.background) mean += s;
  mean /= n;
  std::vector<int> foreground_seeds;
  for (int p = 0; p < n; ++p)
    if (r.background[p] > mean) foreground_seeds.push_back(p);
  r.foreground_seeds = foreground_seeds.size();
  std::vector<double> yf = absorbed(foreground_seeds, &rep);
  r.unreachable_foreground = rep.unreachable;
  r.foreground.assign(static_cast<std::size_t>(n), 0.0);
  if (clamp_unreachable(yf)) {
    const std::vector<double> t = min_max_normalised(yf);
    for (int p = 0; p < n; ++p) r.foreground[p] = 1.0 - t[p];
  } else {
    log_warning("saliency: the background map is constant, so there is no foreground; S_f = 0");
  }
  return foreground_seeds;
}

PatchSetup patch_setup(const Mesh& mesh, const SaliencyOptions& o, SaliencyResult& r) {
  check_options(o);
  validate_stage_inputs(mesh, "saliency");
  PatchSetup out;
  const auto hz = props::require(mesh, props::zernike, "saliency");
  const auto hs = props::require(mesh, props::segment, "saliency");
  const auto hp = props::require(mesh, props::patch, "saliency");
  const std::size_t nv = mesh.n_vertices();

  std::vector<int> vertex_patch(nv), vertex_segment(nv);
  for (auto v : mesh.vertices()) vertex_patch[v.idx()] = mesh.property(hp, v), vertex_segment[v.idx()] = mesh.property(hs, v);
  r.patch_ids = distinct_ids(vertex_patch);
  const int n = static_cast<int>(r.patch_ids.size());
  if (n == 0) throw InputError("saliency: no vertex belongs to a patch (meshsal.patch is negative everywhere)");
  r.patches = static_cast<std::size_t>(n);

  // Patch descriptors (means in double, summed in vertex order) and each patch's segment. The
  // descriptors, ids and the nesting of patches in segments are checked (validate_stage_inputs).
  std::size_t& dim = out.dim;
  for (auto v : mesh.vertices())
    if (vertex_patch[v.idx()] >= 0) { dim = mesh.property(hz, v).size(); break; }
  std::vector<double>& z = out.descriptors;
  z.assign(static_cast<std::size_t>(n) * dim, 0.0);
  std::vector<int> count(static_cast<std::size_t>(n), 0), patch_segment(static_cast<std::size_t>(n), -1);
  std::vector<int>& dense = out.vertex_patch;
  dense.assign(nv, -1);
  for (auto v : mesh.vertices()) {
    const int id = vertex_patch[v.idx()];
    if (id < 0) continue;
    const int p = dense[v.idx()] = rank_of(r.patch_ids, id);
    const std::vector<float>& d = mesh.property(hz, v);
    for (std::size_t k = 0; k < dim; ++k) z[p * dim + k] += d[k];
    ++count[p];
    patch_segment[p] = vertex_segment[v.idx()];
  }
  for (int p = 0; p < n; ++p)
    for (std::size_t k = 0; k < dim; ++k) z[p * dim + k] /= count[p];

  // The mean over each patch's vertices of a per-vertex value.
  auto patch_mean = [&](const std::vector<double>& value) {
    std::vector<double> mean(static_cast<std::size_t>(n), 0.0);
    for (auto v : mesh.vertices())
      if (dense[v.idx()] >= 0) mean[dense[v.idx()]] += value[v.idx()];
    for (int p = 0; p < n; ++p) mean[p] /= count[p];
    return mean;
  };
  // Beyond the paper: each patch's mean |H|·ρ, for the curvature component and the flattest prior,
  // and its mean height along `up`, for the height component and the lowest prior.
  std::vector<double> patch_curvature, patch_height;
  if (o.curvature_weight > 0.0 || o.background == BackgroundPrior::Flattest) {
    std::vector<double> h = mean_curvature(mesh);
    const double rho = 0.015 * mesh_scale(mesh);
    for (double& x : h) x = std::abs(x) * rho;
    patch_curvature = patch_mean(h);
  }
  if (o.height_weight > 0.0 || o.background == BackgroundPrior::Lowest) patch_height = patch_mean(height_map(mesh, o.up));
  // One more descriptor component per patch: weight × value[p].
  auto append_component = [&](double weight, const std::vector<double>& value) {
    std::vector<double> extended(static_cast<std::size_t>(n) * (dim + 1));
    for (int p = 0; p < n; ++p) {
      std::copy(z.begin() + static_cast<std::ptrdiff_t>(p * dim), z.begin() + static_cast<std::ptrdiff_t>((p + 1) * dim),
                extended.begin() + static_cast<std::ptrdiff_t>(p * (dim + 1)));
      extended[p * (dim + 1) + dim] = weight * value[p];
    }
    z.swap(extended);
    ++dim;
  };
  if (o.curvature_weight > 0.0) append_component(o.curvature_weight, patch_curvature);
  if (o.height_weight > 0.0) append_component(o.height_weight, patch_height);

  // Background seeds: the patches of the segment with the smallest feature variance (eq. 4), or
  // (Flattest) the smallest mean patch curvature, or (Lowest) the smallest mean patch height.
  const std::vector<int> segment_ids = distinct_ids(patch_segment);
  const int ns = static_cast<int>(segment_ids.size());
  r.segments = static_cast<std::size_t>(ns);
  std::vector<int> seg_of(static_cast<std::size_t>(n));
  std::vector<int> seg_patches(static_cast<std::size_t>(ns), 0);
  // seg_score: Σ over a segment's patches of ‖z_p − z̄‖² (eq. 4), of the patch curvature or of the
  // patch height; divided by the patch count below, the segment's variance, mean curvature or
  // mean height.
  std::vector<double> seg_score(static_cast<std::size_t>(ns), 0.0);
  for (int p = 0; p < n; ++p) ++seg_patches[seg_of[p] = rank_of(segment_ids, patch_segment[p])];
  if (o.background == BackgroundPrior::Flattest) {
    for (int p = 0; p < n; ++p) seg_score[seg_of[p]] += patch_curvature[p];
  } else if (o.background == BackgroundPrior::Lowest) {
    for (int p = 0; p < n; ++p) seg_score[seg_of[p]] += patch_height[p];
  } else {
    std::vector<double> seg_mean(static_cast<std::size_t>(ns) * dim, 0.0);
    for (int p = 0; p < n; ++p)
      for (std::size_t k = 0; k < dim; ++k) seg_mean[seg_of[p] * dim + k] += z[p * dim + k];
    for (int s = 0; s < ns; ++s)
      for (std::size_t k = 0; k < dim; ++k) seg_mean[s * dim + k] /= seg_patches[s];
    for (int p = 0; p < n; ++p)
      seg_score[seg_of[p]] += squared_distance(&z[p * dim], &seg_mean[seg_of[p] * dim], dim);
  }
  const int largest = *std::max_element(seg_patches.begin(), seg_patches.end());
  int min_patches = o.min_segment_patches;
  if (largest < min_patches) {
    log_warning("saliency: no segment has " + std::to_string(min_patches) +
                " patches; background seeds chosen among segments with " + std::to_string(largest));
    min_patches = largest;
  }
  int best = -1;
  for (int s = 0; s < ns; ++s) {
    if (seg_patches[s] < min_patches) continue;
    seg_score[s] /= seg_patches[s];
    if (best < 0 || seg_score[s] < seg_score[best]) best = s;
  }
  r.background_segment = segment_ids[best];
  std::vector<int>& background_seeds = out.background_seeds;
  for (int p = 0; p < n; ++p)
    if (seg_of[p] == best) background_seeds.push_back(p);
  r.background_seeds = background_seeds.size();

  return out;
}

SaliencyResult saliency(Mesh& mesh, const SaliencyOptions& o) {
  Timer timer;  // (patch_setup checks the options)
  SaliencyResult r;
  const PatchSetup setup = patch_setup(mesh, o, r);
  const std::vector<int>& dense = setup.vertex_patch;
  const std::vector<int>& background_seeds = setup.background_seeds;
  const int n = static_cast<int>(r.patches);

  // The graph and the two passes.
  const std::vector<int> foreground_seeds = absorbing_passes(setup.descriptors, setup.dim, background_seeds, o, r);
  if (r.unreachable_background || r.unreachable_foreground)
    log_warning("saliency: " + std::to_string(r.unreachable_background) + " (background pass) and " +
                std::to_string(r.unreachable_foreground) +
                " (foreground pass) patches share no graph component with a seed; they get S_b = 1, S_f = 0");

  // Per-vertex output: each vertex its patch's values.
  const auto hb = props::get_or_add(mesh, props::saliency_background);
  const auto hf = props::get_or_add(mesh, props::saliency_foreground);
  const auto hseed = props::get_or_add(mesh, props::seed);
  std::vector<int> flags(static_cast<std::size_t>(n), 0);
  for (int p : background_seeds) flags[p] |= 1;
  for (int p : foreground_seeds) flags[p] |= 2;
  for (auto v : mesh.vertices()) {
    const int p = dense[v.idx()];
    mesh.property(hb, v) = p < 0 ? 0.0f : static_cast<float>(r.background[p]);
    mesh.property(hf, v) = p < 0 ? 0.0f : static_cast<float>(r.foreground[p]);
    mesh.property(hseed, v) = p < 0 ? 0 : flags[p];
  }

  RunRecord rec("saliency");
  rec.option("sigma2", o.sigma2)
      .option("neighbourhood", o.neighbourhood)
      .option("weight_tolerance", o.weight_tolerance)
      .option("min_segment_patches", o.min_segment_patches)
      .option("solver", solver_name(o.solver))
      .result("patches", static_cast<long long>(r.patches))
      .result("segments", static_cast<long long>(r.segments))
      .result("background_segment", r.background_segment)
      .result("background_seeds", static_cast<long long>(r.background_seeds))
      .result("foreground_seeds", static_cast<long long>(r.foreground_seeds))
      .result("max_distance", r.max_distance)
      .result("neighbour_pairs", static_cast<long long>(r.neighbour_pairs))
      .result("edges_kept", static_cast<long long>(r.edges_kept))
      .result("unreachable_background", static_cast<long long>(r.unreachable_background))
      .result("unreachable_foreground", static_cast<long long>(r.unreachable_foreground));
  if (o.distance_scale == DistanceScale::Median)  // default records stay byte-identical
    rec.option("distance_scale", "median").result("weight_distance_scale", r.weight_distance_scale);
  if (o.background == BackgroundPrior::Flattest) rec.option("background", "flattest");
  if (o.background == BackgroundPrior::Lowest) rec.option("background", "lowest");
  if (o.curvature_weight > 0.0) rec.option("curvature_weight", o.curvature_weight);
  if (o.height_weight > 0.0) rec.option("height_weight", o.height_weight);
  if (o.height_weight > 0.0 || o.background == BackgroundPrior::Lowest) rec.option("up", up_axis_name(o.up));
  store_run_record(mesh, rec);
  std::ostringstream msg;
  msg << "saliency: " << n << " patches, " << r.background_seeds << " background and "
      << r.foreground_seeds << " foreground seeds, " << r.edges_kept << " of " << r.neighbour_pairs
      << " graph edges kept, " << timer.seconds() << " s";
  log_info(msg.str());
  return r;
}

}  // namespace meshsal
