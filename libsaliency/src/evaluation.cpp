// The evaluation protocol (meshsal/evaluation.h).
#include <meshsal/evaluation.h>

#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/geometry.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/version.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;

namespace meshsal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fmt(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string fixed(double v, int prec) {
  if (std::isnan(v)) return "undefined";
  char b[40];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

/// Mean of the values of `v` at `idx` that are not NaN (NaN when none).
double mean_at(const std::vector<double>& v, const std::vector<std::size_t>& idx) {
  double s = 0;
  std::size_t k = 0;
  for (std::size_t i : idx)
    if (i < v.size() && !std::isnan(v[i])) s += v[i], ++k;
  return k ? s / double(k) : kNaN;
}

double mean_defined(const std::vector<double>& v) {
  double s = 0;
  std::size_t k = 0;
  for (double x : v)
    if (!std::isnan(x)) s += x, ++k;
  return k ? s / double(k) : kNaN;
}

/// a > b where NaN is below everything.
bool greater(double a, double b) {
  if (std::isnan(a)) return false;
  if (std::isnan(b)) return true;
  return a > b;
}

/// The largest feature-point percentile of the sets (NaN when none is defined).
double best_fp_percentile(const std::vector<SetMeans>& sets) {
  double best = kNaN;
  for (const SetMeans& m : sets)
    if (greater(m.fp_percentile, best)) best = m.fp_percentile;
  return best;
}

/// The protocol's eligibility: a set whose feature-point percentile is within `margin` of `best`
/// (every set when `best` is NaN: no criterion).
std::vector<char> eligible_within(const std::vector<SetMeans>& sets, double best, double margin) {
  std::vector<char> e(sets.size(), 1);
  if (!std::isnan(best))
    for (std::size_t c = 0; c < sets.size(); ++c)
      e[c] = !std::isnan(sets[c].fp_percentile) && sets[c].fp_percentile >= best - margin;
  return e;
}

/// The protocol's choice among the eligible sets: the largest mean LCC, then the largest mean
/// AUC, then the first (0 when none is eligible).
std::size_t choose_among(const std::vector<SetMeans>& sets, const std::vector<char>& eligible) {
  std::size_t chosen = 0;
  bool any = false;
  for (std::size_t c = 0; c < sets.size(); ++c) {
    if (!eligible[c]) continue;
    if (!any) {
      chosen = c, any = true;
      continue;
    }
    const SetMeans &a = sets[c], &b = sets[chosen];
    const bool lcc_tie = a.lcc == b.lcc || (std::isnan(a.lcc) && std::isnan(b.lcc));
    if (greater(a.lcc, b.lcc) || (lcc_tie && greater(a.auc, b.auc))) chosen = c;
  }
  return chosen;
}

/// Diagnostic maps of the meshsal pipeline (per input vertex), for `--diagnose`.
std::vector<std::pair<std::string, std::vector<double>>> diagnostic_maps(const Mesh& mesh,
                                                                         const std::vector<double>& gt,
                                                                         UpAxis up) {
  std::vector<std::pair<std::string, std::vector<double>>> maps;
  const std::size_t n = source_vertex_count(mesh);
  // Descriptor distinctiveness: ‖z_v − mean z‖ per vertex and of its patch's mean descriptor.
  const auto hz = props::require(mesh, props::zernike, "eval");
  const auto hp = props::require(mesh, props::patch, "eval");
  std::size_t dim = 0;
  for (std::size_t i = 0; i < n && !dim; ++i) dim = mesh.property(hz, Mesh::VertexHandle(int(i))).size();
  std::vector<double> mean(dim, 0.0);
  std::size_t cnt = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& z = mesh.property(hz, Mesh::VertexHandle(int(i)));
    if (z.size() != dim) continue;
    for (std::size_t k = 0; k < dim; ++k) mean[k] += z[k];
    ++cnt;
  }
  for (double& m : mean) m /= double(std::max<std::size_t>(cnt, 1));
  std::vector<double> dv(n, 0.0);
  int np = 0;
  for (std::size_t i = 0; i < n; ++i) np = std::max(np, mesh.property(hp, Mesh::VertexHandle(int(i))) + 1);
  std::vector<double> pz(std::size_t(np) * dim, 0.0), pcount(std::size_t(np), 0.0), pgt(std::size_t(np), 0.0),
      pgtn(std::size_t(np), 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& z = mesh.property(hz, Mesh::VertexHandle(int(i)));
    const int p = mesh.property(hp, Mesh::VertexHandle(int(i)));
    if (z.size() != dim) continue;
    double d = 0;
    for (std::size_t k = 0; k < dim; ++k) d += (z[k] - mean[k]) * (z[k] - mean[k]);
    dv[i] = std::sqrt(d);
    if (p < 0) continue;
    for (std::size_t k = 0; k < dim; ++k) pz[std::size_t(p) * dim + k] += z[k];
    pcount[std::size_t(p)] += 1;
    if (!std::isnan(gt[i])) pgt[std::size_t(p)] += gt[i], pgtn[std::size_t(p)] += 1;
  }
  std::vector<double> pd(std::size_t(np), 0.0);
  for (int p = 0; p < np; ++p) {
    double d = 0;
    for (std::size_t k = 0; k < dim; ++k) {
      const double z = pcount[std::size_t(p)] > 0 ? pz[std::size_t(p) * dim + k] / pcount[std::size_t(p)] : 0.0;
      d += (z - mean[k]) * (z - mean[k]);
    }
    pd[std::size_t(p)] = std::sqrt(d);
  }
  std::vector<double> dp(n, 0.0), oracle(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const int p = mesh.property(hp, Mesh::VertexHandle(int(i)));
    if (p < 0) continue;
    dp[i] = pd[std::size_t(p)];
    oracle[i] = pgtn[std::size_t(p)] > 0 ? pgt[std::size_t(p)] / pgtn[std::size_t(p)] : 0.0;
  }
  maps.emplace_back("zernike distinctiveness (vertex)", dv);
  maps.emplace_back("zernike distinctiveness (patch)", dp);
  maps.emplace_back("S_b (background pass)", source_values(mesh, props::saliency_background.name));
  maps.emplace_back("S_f (before smoothing)", source_values(mesh, props::saliency_foreground.name));
  maps.emplace_back("final (the map written)", source_values(mesh, props::saliency.name));
  maps.emplace_back("oracle: patch mean of GT", oracle);
  // The viewing prior alone (prior.h): vertices 0..n-1 are the input file's, in order.
  std::vector<double> height = height_map(mesh, up);
  height.resize(n);
  maps.emplace_back(std::string("height along ") + up_axis_name(up), height);
  return maps;
}

Diagnosis diagnose(const Mesh& mesh, const std::vector<double>& gt, const MethodSettings& s,
                   const MetricOptions& metrics) {
  Diagnosis d;
  for (auto& [label, m] : diagnostic_maps(mesh, gt, s.prior.up)) {
    d.labels.push_back(label);
    const MetricScores sc = score(m, gt, nullptr, metrics);
    d.lcc.push_back(sc.lcc), d.auc.push_back(sc.auc);
  }
  // Seeds: mean GT over the background / foreground seed vertices relative to the mean GT, and
  // the fraction of them among the AUC positives (20 % by chance).
  const std::vector<double> flags = source_values(mesh, props::seed.name);
  std::vector<double> finite_gt;
  for (double g : gt)
    if (!std::isnan(g)) finite_gt.push_back(g);
  std::vector<double> sorted = finite_gt;
  const std::size_t k = std::size_t(std::ceil(metrics.positive_fraction * double(sorted.size())));
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(k - 1), sorted.end(), std::greater<double>());
  const double thr = sorted[k - 1];
  double all = 0;
  for (double g : finite_gt) all += g;
  all /= double(finite_gt.size());
  std::size_t slot = 0;
  for (int bit : {1, 2}) {
    double sum = 0, pos = 0, c = 0;
    for (std::size_t i = 0; i < gt.size(); ++i)
      if (!std::isnan(gt[i]) && (int(flags[i]) & bit)) sum += gt[i], pos += gt[i] >= thr, c += 1;
    d.seeds[slot++] = c ? (sum / c) / all : kNaN;
    d.seeds[slot++] = c ? pos / c : kNaN;
    d.seeds[slot++] = c / double(finite_gt.size());
  }
  return d;
}

/// The numeric value of a feature-point id, for sorting (ids that are not numbers sort after).
unsigned long long id_number(const std::string& id) {
  if (id.empty() || !std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isdigit(c); }))
    return std::numeric_limits<unsigned long long>::max();
  return std::stoull(id);
}

}  // namespace

const char* saliency_method_name(SaliencyMethod m) {
  switch (m) {
    case SaliencyMethod::Meshsal: return "meshsal";
    case SaliencyMethod::Lee2005: return "lee2005";
    case SaliencyMethod::Curvature: return "curvature";
  }
  return "?";
}

// ---- cache ---------------------------------------------------------------------------------------

std::string options_text(const DescribeOptions& o) {
  return "radius=" + fmt(o.radius) + ";absolute_radius=" + fmt(o.absolute_radius) +
         ";reading=" + std::to_string(int(o.reading)) + ";grid=" + std::to_string(o.grid) +
         ";order=" + std::to_string(o.order) + ";no_hit_height=" + fmt(o.no_hit_height) +
         ";include_large_faces=" + std::to_string(int(o.include_large_faces)) +
         ";share_spacing=" + fmt(o.share_spacing) + ";";
}

std::string options_text(const SegmentOptions& o) {
  return "segments=" + std::to_string(o.segments) + ";patches=" + std::to_string(o.patches) +
         ";eta=" + fmt(o.eta) + ";concave_factor=" + fmt(o.concave_factor) +
         ";diagonal_offset=" + fmt(o.diagonal_offset) + ";method=" + std::to_string(int(o.method)) +
         ";multilevel_above=" + std::to_string(o.multilevel_above) +
         ";supervertices=" + std::to_string(o.supervertices) + ";crease_cost=" + fmt(o.crease_cost) +
         ";refine_passes=" + std::to_string(o.refine_passes) + ";min_fragment=" + fmt(o.min_fragment) +
         ";min_patches_per_segment=" + std::to_string(o.min_patches_per_segment) +
         ";patch_iterations=" + std::to_string(o.patch_iterations) +
         ";descriptor_weight=" + fmt(o.descriptor_weight) + ";";
}

std::string cache_key(const MethodSettings& s, const std::string& mesh_path) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const std::string& t) {
    for (unsigned char c : t) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xffu) * 1099511628211ull;  // field separator
  };
  mix(version());
  mix(options_text(s.describe));
  mix(options_text(s.segment));
  mix(s.cache_salt);
  std::error_code ec;
  mix(std::to_string(fs::file_size(mesh_path, ec)));
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void describe_and_segment(Mesh& mesh, const std::string& mesh_path, const std::string& name,
                          const MethodSettings& s, const std::string& cache) {
  std::string cached;
  if (!cache.empty()) {
    std::error_code ec;
    fs::create_directories(cache, ec);
    cached = (fs::path(cache) / (name + "." + cache_key(s, mesh_path) + ".segment.om")).string();
    if (fs::exists(cached)) {
      read_mesh(cached, mesh);
      return;
    }
  }
  read_mesh(mesh_path, mesh);
  describe(mesh, s.describe);
  segment(mesh, s.segment);
  if (!cached.empty()) {
    keep_all_properties(mesh);
    write_mesh(mesh, cached);
  }
}

void compute_map(Mesh& mesh, const std::string& mesh_path, const std::string& name, const MethodSettings& s,
                 const std::string& cache) {
  if (s.method == SaliencyMethod::Meshsal) {
    describe_and_segment(mesh, mesh_path, name, s, cache);
    saliency(mesh, s.saliency);
    smooth(mesh, s.smooth);
    if (s.fusion) fuse(mesh, s.fusion_options);
  } else {
    read_mesh(mesh_path, mesh);
    if (s.method == SaliencyMethod::Lee2005) lee2005(mesh, s.lee);
    else curvature_saliency(mesh);
  }
  if (s.prior.weight > 0.0) height_prior(mesh, s.prior);
}

namespace {

// The chain's stages on a mesh (the fusion and the prior left out), into `mesh`; returns the
// fusion's cues of the input file's vertices (0..n-1, n = source_vertex_count).
std::vector<double> chain_cues(Mesh& mesh, const std::string& path, const std::string& name,
                               const MethodSettings& settings, const EvaluationOptions& o) {
  if (settings.method != SaliencyMethod::Meshsal) throw OptionError("the fusion is trained on the meshsal method's cues");
  MethodSettings chain = settings;
  chain.fusion = false;
  chain.prior.weight = 0.0;
  compute_map(mesh, path, name, chain, o.cache);
  const std::size_t n = source_vertex_count(mesh);
  std::vector<double> all = fusion_cues(mesh, settings.fusion_options);
  all.resize(n * kFusionCues);
  return all;
}

}  // namespace

FusionSample fusion_sample(const GazeItem& item, const MethodSettings& settings, const EvaluationOptions& o) {
  Mesh mesh;
  FusionSample s;
  s.name = item.name;
  s.ground_truth = read_values_txt(item.ground_truth);  // a bad file fails before the stages run
  s.cues = chain_cues(mesh, item.mesh, item.name, settings, o);
  const std::size_t n = source_vertex_count(mesh);
  if (s.ground_truth.size() != n)
    throw InputError(item.name + ": the ground truth has " + std::to_string(s.ground_truth.size()) +
                     " values for " + std::to_string(n) + " vertices");
  s.areas = vertex_areas(mesh);
  return s;
}

std::vector<double> fused_values(const std::vector<double>& cues, const std::array<double, kFusionCues>& w) {
  const std::size_t n = cues.size() / kFusionCues;
  std::vector<double> m(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < kFusionCues; ++k) m[i] += w[static_cast<std::size_t>(k)] * cues[i * kFusionCues + static_cast<std::size_t>(k)];
  minmax_normalise(m, std::vector<char>(n, 1));
  return m;
}

std::vector<double> fused_map(const FusionSample& sample, const std::array<double, kFusionCues>& w) {
  if (sample.cues.size() != sample.ground_truth.size() * kFusionCues)
    throw InputError(sample.name + ": the cues and the ground truth differ in length");
  return fused_values(sample.cues, w);
}

FeaturePointSample feature_point_sample(const FeaturePointItem& item, const MethodSettings& settings,
                                        const EvaluationOptions& o) {
  Mesh mesh;
  FeaturePointSample s;
  s.name = item.name;
  const std::vector<FeaturePoint> points = read_feature_points(item.points);  // a bad file fails first
  s.cues = chain_cues(mesh, item.mesh, item.name, settings, o);
  const std::size_t n = source_vertex_count(mesh);
  for (const FeaturePoint& p : points) {
    if (p.vertex >= n)
      throw InputError(item.points + ": vertex " + std::to_string(p.vertex) + " beyond the " + std::to_string(n) +
                       " vertices of " + item.mesh);
    s.vertices.push_back(p.vertex);
  }
  return s;
}

namespace {

// compute_map, or false with the message when the map cannot be computed: a numerical failure of
// one mesh's map (SolverError) is a result ("failed"), not the end of the study; bad files still
// stop the run.
bool map_or_failure(Mesh& mesh, const std::string& path, const std::string& name, const MethodSettings& s,
                    const std::string& cache, std::string& failure) {
  try {
    compute_map(mesh, path, name, s, cache);
    return true;
  } catch (const SolverError& e) {
    log_warning(name + ": the map could not be computed (" + e.what() + "); its row is 'failed'");
    failure = e.what();
    return false;
  }
}

}  // namespace

// ---- gaze dataset --------------------------------------------------------------------------------

std::vector<GazeItem> gaze_dataset(const std::string& dir, const std::vector<std::string>& only) {
  const fs::path meshes = fs::path(dir) / "meshes", pv = fs::path(dir) / "per_vertex";
  if (!fs::is_directory(meshes) || !fs::is_directory(pv))
    throw IOError("--dataset " + dir + " has no meshes/ and per_vertex/ folders");
  std::vector<std::string> names;
  for (auto& e : fs::directory_iterator(meshes))
    if (e.path().extension() == ".obj") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  if (!only.empty()) {
    for (auto& o : only)
      if (std::find(names.begin(), names.end(), o) == names.end())
        throw InputError("--only " + o + ": no meshes/" + o + ".obj in " + dir);
    names = only;
  }
  if (names.empty()) throw InputError("--dataset " + dir + ": no meshes/*.obj");
  std::vector<GazeItem> items;
  for (auto& n : names)
    items.push_back({n, (meshes / (n + ".obj")).string(), (pv / (n + "_fixation_time.txt")).string()});
  return items;
}

MeshEvaluation evaluate_gaze_mesh(const GazeItem& item, const MethodSettings& s, const EvaluationOptions& o) {
  MeshEvaluation r;
  r.name = item.name;
  const std::vector<double> gt = read_values_txt(item.ground_truth);
  Mesh mesh;
  if (!map_or_failure(mesh, item.mesh, item.name, s, o.cache, r.failure)) {
    r.vertices = gt.size();
    r.failed = true;
    r.scores.lcc = r.scores.lcc_weighted = r.scores.auc = r.scores.nss = r.scores.kld = kNaN;
    return r;
  }
  const std::vector<double> map = source_values(mesh, props::saliency.name);
  const std::vector<double> areas = vertex_areas(mesh);
  try {
    r.scores = score(map, gt, &areas, o.metrics);
  } catch (const InputError& e) {
    throw InputError(item.name + ": " + e.what());
  }
  r.vertices = map.size();
  if (o.diagnose && s.method == SaliencyMethod::Meshsal) {
    r.diagnosis = diagnose(mesh, gt, s, o.metrics);
    r.diagnosed = true;
  }
  return r;
}

std::vector<MeshEvaluation> evaluate_gaze(const std::vector<GazeItem>& items, const MethodSettings& s,
                                          const EvaluationOptions& o) {
  std::vector<MeshEvaluation> out;
  for (std::size_t t = 0; t < items.size(); ++t) {
    Timer timer;
    out.push_back(evaluate_gaze_mesh(items[t], s, o));
    const MeshEvaluation& r = out.back();
    if (r.failed) continue;
    std::ostringstream msg;
    msg << "[" << t + 1 << "/" << items.size() << "] " << r.name << " (" << r.vertices << " vertices, "
        << saliency_method_name(s.method) << "): LCC " << fixed(r.scores.lcc, 4) << ", AUC "
        << fixed(r.scores.auc, 4) << ", " << fixed(timer.seconds(), 1) << " s";
    log_info(msg.str());
  }
  return out;
}

// ---- feature points ------------------------------------------------------------------------------

std::vector<FeaturePoint> read_feature_points(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IOError("cannot open " + path);
  std::vector<FeaturePoint> pts;
  std::string line;
  for (std::size_t no = 1; std::getline(in, line); ++no) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    long long v = -1;
    FeaturePoint p;
    std::string rest;
    if (!(ls >> v >> p.position[0] >> p.position[1] >> p.position[2]) || v < 0 || (ls >> rest))
      throw InputError(path + " line " + std::to_string(no) + ": not 'vertex_index x y z'");
    if (!std::isfinite(p.position[0]) || !std::isfinite(p.position[1]) || !std::isfinite(p.position[2]))
      throw InputError(path + " line " + std::to_string(no) + ": non-finite coordinate");
    p.vertex = std::size_t(v);
    pts.push_back(p);
  }
  return pts;
}

std::vector<FeaturePointItem> featurepoint_dataset(const std::string& fp_dir, const std::string& meshes_dir) {
  const fs::path vts = fs::path(fp_dir) / "vts";
  if (!fs::is_directory(vts)) throw IOError("--featurepoints " + fp_dir + " has no vts/ folder");
  if (!fs::is_directory(meshes_dir)) throw IOError("--meshes " + meshes_dir + " is not a folder");
  std::vector<std::string> offs;
  for (auto& e : fs::directory_iterator(meshes_dir))
    if (e.path().extension() == ".off") offs.push_back(e.path().filename().string());
  std::sort(offs.begin(), offs.end());
  std::vector<FeaturePointItem> items;
  for (auto& e : fs::directory_iterator(vts)) {
    if (e.path().extension() != ".vts") continue;
    FeaturePointItem it;
    it.id = e.path().stem().string();
    it.points = e.path().string();
    const std::string prefix = "psb_" + it.id + "_";
    for (auto& f : offs)
      if (f.rfind(prefix, 0) == 0) {
        if (!it.mesh.empty())
          throw InputError(it.points + ": several meshes " + prefix + "*.off in " + meshes_dir);
        it.mesh = (fs::path(meshes_dir) / f).string();
        it.name = fs::path(f).stem().string();
      }
    if (it.mesh.empty()) throw InputError(it.points + ": no mesh " + prefix + "*.off in " + meshes_dir);
    items.push_back(it);
  }
  if (items.empty()) throw InputError("--featurepoints " + fp_dir + ": no vts/*.vts");
  std::sort(items.begin(), items.end(), [](const FeaturePointItem& a, const FeaturePointItem& b) {
    const auto na = id_number(a.id), nb = id_number(b.id);
    return na != nb ? na < nb : a.id < b.id;
  });
  return items;
}

FeaturePointScores feature_point_scores(const std::vector<double>& map, const std::vector<std::size_t>& vertices,
                                        const FeaturePointOptions& o) {
  if (!(o.top_fraction > 0.0 && o.top_fraction < 1.0))
    throw OptionError("the feature points' top fraction must be in (0, 1)");
  FeaturePointScores r;
  r.points = vertices.size();
  const std::size_t n = map.size();
  for (std::size_t v : vertices)
    if (v >= n)
      throw InputError("feature point at vertex " + std::to_string(v) + " of a mesh of " + std::to_string(n) +
                       " vertices");
  for (double x : map)
    if (!std::isfinite(x)) throw InputError("the map has a non-finite value");
  if (vertices.empty() || n == 0) {
    r.percentile = r.top_share = kNaN;
    return r;
  }
  std::vector<double> sorted = map;
  std::sort(sorted.begin(), sorted.end());
  // The top set's threshold: the ceil(f n)-th largest value; ties with it are in the top.
  const std::size_t k = std::max<std::size_t>(1, std::size_t(std::ceil(o.top_fraction * double(n))));
  const double thr = sorted[n - std::min(k, n)];
  double pct = 0, top = 0;
  for (std::size_t v : vertices) {
    const double x = map[v];
    const auto lo = std::lower_bound(sorted.begin(), sorted.end(), x);
    const auto hi = std::upper_bound(sorted.begin(), sorted.end(), x);
    pct += (double(lo - sorted.begin()) + 0.5 * double(hi - lo)) / double(n);
    top += x >= thr ? 1.0 : 0.0;
  }
  r.percentile = pct / double(vertices.size());
  r.top_share = top / double(vertices.size());
  return r;
}

FeaturePointEvaluation evaluate_feature_point_mesh(const FeaturePointItem& item, const MethodSettings& s,
                                                   const EvaluationOptions& o, const FeaturePointOptions& fo) {
  FeaturePointEvaluation r;
  r.id = item.id;
  r.name = item.name;
  const std::vector<FeaturePoint> pts = read_feature_points(item.points);
  Mesh mesh;
  if (!map_or_failure(mesh, item.mesh, item.name, s, o.cache, r.failure)) {
    r.failed = true;
    r.scores.points = pts.size();
    r.scores.percentile = r.scores.top_share = kNaN;
    return r;
  }
  const std::vector<double> map = source_values(mesh, props::saliency.name);
  r.vertices = map.size();
  const double scale = mesh_scale(mesh);
  std::vector<std::size_t> vertices;
  for (const FeaturePoint& p : pts) {
    if (p.vertex >= map.size())
      throw InputError(item.points + ": vertex " + std::to_string(p.vertex) + " beyond the " +
                       std::to_string(map.size()) + " vertices of " + item.mesh);
    vertices.push_back(p.vertex);
    const double d = (mesh.point(Mesh::VertexHandle(int(p.vertex))) - p.position).norm();
    const double rel = scale > 0 ? d / scale : d;
    r.max_offset = std::max(r.max_offset, rel);
    if (rel > fo.tolerance) ++r.misplaced;
  }
  if (r.misplaced)
    log_warning(item.points + ": " + std::to_string(r.misplaced) + " of " + std::to_string(pts.size()) +
                " points are further than " + fmt(fo.tolerance) + " x the mesh scale from their vertex (up to " +
                fixed(r.max_offset, 4) + ")");
  r.scores = feature_point_scores(map, vertices, fo);
  return r;
}

std::vector<FeaturePointEvaluation> evaluate_feature_points(const std::vector<FeaturePointItem>& items,
                                                            const MethodSettings& s, const EvaluationOptions& o,
                                                            const FeaturePointOptions& fo) {
  std::vector<FeaturePointEvaluation> out;
  for (std::size_t t = 0; t < items.size(); ++t) {
    Timer timer;
    out.push_back(evaluate_feature_point_mesh(items[t], s, o, fo));
    const FeaturePointEvaluation& r = out.back();
    if (r.failed) continue;
    std::ostringstream msg;
    msg << "[" << t + 1 << "/" << items.size() << "] " << r.name << " (" << r.vertices << " vertices, "
        << r.scores.points << " points, " << saliency_method_name(s.method) << "): percentile "
        << fixed(r.scores.percentile, 4) << ", top share " << fixed(r.scores.top_share, 4) << ", "
        << fixed(timer.seconds(), 1) << " s";
    log_info(msg.str());
  }
  return out;
}

// ---- cross-validation ----------------------------------------------------------------------------

std::vector<std::vector<std::size_t>> round_robin_folds(std::size_t count, std::size_t folds) {
  if (folds < 1 || folds > count)
    throw OptionError(std::to_string(folds) + " folds of " + std::to_string(count) +
                      " meshes: the folds must be between 1 and the meshes");
  std::vector<std::vector<std::size_t>> f(folds);
  for (std::size_t i = 0; i < count; ++i) f[i % folds].push_back(i);
  return f;
}

CandidateScores candidate_scores(const std::vector<MeshEvaluation>& gaze,
                                 const std::vector<FeaturePointEvaluation>& fp) {
  CandidateScores c;
  for (auto& r : gaze) c.lcc.push_back(r.scores.lcc), c.auc.push_back(r.scores.auc);
  for (auto& r : fp) c.fp_percentile.push_back(r.scores.percentile), c.fp_top.push_back(r.scores.top_share);
  return c;
}

CrossValidationResult cross_validate(const std::vector<CandidateScores>& cands, const CrossValidationOptions& o) {
  if (cands.empty()) throw OptionError("cross-validation needs at least one candidate");
  const std::size_t n = cands[0].lcc.size(), nfp = cands[0].fp_percentile.size();
  for (auto& c : cands)
    if (c.lcc.size() != n || c.auc.size() != n || c.fp_percentile.size() != nfp || c.fp_top.size() != nfp)
      throw OptionError("cross-validation: the candidates were scored on different meshes");
  if (o.folds < 2 || o.folds > n)
    throw OptionError("--folds " + std::to_string(o.folds) + ": must be between 2 and the " + std::to_string(n) +
                      " meshes (" + std::to_string(n) + " = leave one out)");
  if (!(o.fp_margin >= 0.0)) throw OptionError("--fp-margin must not be negative");
  CrossValidationResult res;
  res.folds = o.folds;
  res.fp_folds = nfp ? std::min(o.folds, nfp) : 0;
  const auto folds = round_robin_folds(n, o.folds);
  const auto fp_folds = nfp ? round_robin_folds(nfp, res.fp_folds) : std::vector<std::vector<std::size_t>>{};
  std::vector<double> pooled_lcc, pooled_auc, pooled_pct, pooled_top;
  std::vector<double> fold_lcc, fold_auc, fold_pct, fold_top;
  auto complement = [](std::size_t count, const std::vector<std::size_t>& held) {
    std::vector<std::size_t> rest;
    for (std::size_t i = 0; i < count; ++i)
      if (!std::binary_search(held.begin(), held.end(), i)) rest.push_back(i);
    return rest;
  };
  for (std::size_t f = 0; f < o.folds; ++f) {
    CrossValidationFold cf;
    cf.test = folds[f];
    const std::vector<std::size_t> train = complement(n, cf.test);
    if (nfp) {
      if (f < res.fp_folds) cf.fp_test = fp_folds[f];
      cf.fp_train = complement(nfp, cf.fp_test);
    }
    for (auto& c : cands) {
      cf.train.push_back({mean_at(c.lcc, train), mean_at(c.auc, train), mean_at(c.fp_percentile, cf.fp_train),
                          mean_at(c.fp_top, cf.fp_train)});
      cf.held_out.push_back({mean_at(c.lcc, cf.test), mean_at(c.auc, cf.test), mean_at(c.fp_percentile, cf.fp_test),
                             mean_at(c.fp_top, cf.fp_test)});
    }
    // Eligibility by the feature points' mean percentile on the training feature-point meshes.
    const double best = nfp && !cf.fp_train.empty() ? best_fp_percentile(cf.train) : kNaN;
    cf.eligible = eligible_within(cf.train, best, o.fp_margin);
    cf.chosen = choose_among(cf.train, cf.eligible);
    const CandidateScores& ch = cands[cf.chosen];
    for (std::size_t i : cf.test) pooled_lcc.push_back(ch.lcc[i]), pooled_auc.push_back(ch.auc[i]);
    for (std::size_t i : cf.fp_test) pooled_pct.push_back(ch.fp_percentile[i]), pooled_top.push_back(ch.fp_top[i]);
    const SetMeans& h = cf.held_out[cf.chosen];
    fold_lcc.push_back(h.lcc), fold_auc.push_back(h.auc);
    if (!cf.fp_test.empty()) fold_pct.push_back(h.fp_percentile), fold_top.push_back(h.fp_top);
    res.per_fold.push_back(std::move(cf));
  }
  res.pooled = {mean_defined(pooled_lcc), mean_defined(pooled_auc), mean_defined(pooled_pct),
                mean_defined(pooled_top)};
  res.fold_mean = {mean_defined(fold_lcc), mean_defined(fold_auc), mean_defined(fold_pct), mean_defined(fold_top)};
  return res;
}

std::array<double, kFusionCues> fit_fusion(const std::vector<const FusionSample*>& gaze, const FusionFit& fit) {
  if (gaze.empty()) throw InputError("train_fusion: one cue matrix per ground truth needed");
  std::vector<FusionNormalEquations> ne;  // train_fusion without copying the cue matrices
  for (const FusionSample* g : gaze) ne.push_back(fusion_normal_equations(g->cues, g->ground_truth));
  std::vector<const FusionNormalEquations*> p;
  for (const auto& e : ne) p.push_back(&e);
  return solve_fusion(p, fit.ridge, fit.held_at_zero, fit.cue_ridge);
}

FusionChoice choose_fusion_fit(const std::vector<const FusionSample*>& gaze,
                               const std::vector<const FeaturePointSample*>& fp, const std::vector<double>& fp_reference,
                               const std::vector<FusionFit>& candidates, const FusionChoiceOptions& o) {
  if (candidates.empty()) throw OptionError("choosing the fusion's fit needs at least one candidate");
  if (gaze.size() < 2) throw OptionError("choosing the fusion's fit needs at least two gaze meshes");
  if (o.inner_folds < 2) throw OptionError("choosing the fusion's fit needs at least two inner folds");
  if (!fp_reference.empty() && fp_reference.size() != fp.size())
    throw OptionError("the feature-point reference has " + std::to_string(fp_reference.size()) + " values for " +
                      std::to_string(fp.size()) + " meshes");
  if (!(o.fp_margin >= 0) || !std::isfinite(o.fp_margin)) throw OptionError("the feature-point margin must be >= 0");
  const auto gfold = round_robin_folds(gaze.size(), std::min(o.inner_folds, gaze.size()));
  const std::size_t kf = fp.empty() ? 0 : std::min(gfold.size(), fp.size());  // each scored by one gaze fold's fit
  const auto ffold = kf ? round_robin_folds(fp.size(), kf) : std::vector<std::vector<std::size_t>>();
  // each mesh's normal equations once; every candidate and fold sums its training meshes' (in order)
  std::vector<FusionNormalEquations> ne;
  for (const FusionSample* g : gaze) ne.push_back(fusion_normal_equations(g->cues, g->ground_truth));
  FusionChoice c;
  for (const FusionFit& cand : candidates) {
    std::vector<double> lcc, auc, pct, top;
    for (std::size_t f = 0; f < gfold.size(); ++f) {
      std::vector<const FusionNormalEquations*> train;  // the other folds' meshes, fold by fold
      for (std::size_t g = 0; g < gfold.size(); ++g)
        if (g != f)
          for (std::size_t i : gfold[g]) train.push_back(&ne[i]);
      const auto w = solve_fusion(train, cand.ridge, cand.held_at_zero, cand.cue_ridge);
      for (std::size_t i : gfold[f]) {
        const MetricScores sc = score(fused_map(*gaze[i], w), gaze[i]->ground_truth, nullptr, o.metrics);
        lcc.push_back(sc.lcc), auc.push_back(sc.auc);
      }
      if (f < kf)
        for (std::size_t j : ffold[f]) {
          const FeaturePointScores sc = feature_point_scores(fused_values(fp[j]->cues, w), fp[j]->vertices);
          pct.push_back(sc.percentile), top.push_back(sc.top_share);
        }
    }
    c.inner.push_back({mean_defined(lcc), mean_defined(auc), fp.empty() ? kNaN : mean_defined(pct),
                       fp.empty() ? kNaN : mean_defined(top)});
  }
  c.fp_best = kNaN;
  if (!fp.empty()) {
    c.fp_best = best_fp_percentile(c.inner);
    if (!fp_reference.empty() && greater(mean_defined(fp_reference), c.fp_best)) c.fp_best = mean_defined(fp_reference);
  }
  c.eligible = eligible_within(c.inner, c.fp_best, o.fp_margin);
  if (std::find(c.eligible.begin(), c.eligible.end(), 1) == c.eligible.end()) {  // all lose: the one that loses least
    std::size_t least = 0;
    for (std::size_t k = 1; k < candidates.size(); ++k)
      if (greater(c.inner[k].fp_percentile, c.inner[least].fp_percentile)) least = k;
    c.eligible[least] = 1;
  }
  c.chosen = choose_among(c.inner, c.eligible);
  return c;
}

}  // namespace meshsal
