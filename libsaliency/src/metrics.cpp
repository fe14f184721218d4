#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/log.h>
#include <meshsal/metrics.h>
#include <meshsal/properties.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <string>

namespace meshsal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Scored pairs (map, gt[, weight]) after validation.
struct Scored {
  std::vector<double> m, g, w;
};

Scored collect(const std::vector<double>& map, const std::vector<double>& gt,
               const std::vector<double>* weights) {
  if (map.size() != gt.size())
    throw InputError("the map has " + std::to_string(map.size()) + " values but the ground truth " +
                     std::to_string(gt.size()));
  if (weights && weights->size() != gt.size())
    throw InputError("the weights have " + std::to_string(weights->size()) +
                     " values but the ground truth " + std::to_string(gt.size()));
  Scored s;
  s.m.reserve(map.size()), s.g.reserve(map.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (std::isnan(gt[i])) continue;
    if (!std::isfinite(gt[i]))
      throw InputError("the ground truth is infinite at vertex " + std::to_string(i));
    if (!std::isfinite(map[i]))
      throw InputError("the map is not finite (" + std::to_string(map[i]) + ") at vertex " +
                       std::to_string(i));
    s.m.push_back(map[i]), s.g.push_back(gt[i]);
    if (weights) {
      const double w = (*weights)[i];
      if (!(w >= 0.0) || !std::isfinite(w))
        throw InputError("weight of vertex " + std::to_string(i) + " is negative or not finite");
      s.w.push_back(w);
    }
  }
  if (s.g.empty()) throw InputError("the ground truth has no value (empty, or every value is nan)");
  return s;
}

void check(const MetricOptions& o) {
  if (!(o.positive_fraction > 0.0 && o.positive_fraction < 1.0))
    throw OptionError("positive_fraction must be in (0, 1)");
  if (!(o.kld_epsilon > 0.0) || !std::isfinite(o.kld_epsilon))
    throw OptionError("kld_epsilon must be > 0");
}

double pearson(const Scored& s, bool weighted) {
  const std::size_t n = s.g.size();
  long double sw = 0, sm = 0, sg = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const long double w = weighted ? s.w[i] : 1.0L;
    sw += w, sm += w * s.m[i], sg += w * s.g[i];
  }
  if (!(sw > 0)) {
    log_warning("LCC undefined: the weights sum to 0");
    return kNaN;
  }
  const long double mm = sm / sw, mg = sg / sw;
  long double vmm = 0, vgg = 0, vmg = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const long double w = weighted ? s.w[i] : 1.0L;
    const long double a = s.m[i] - mm, b = s.g[i] - mg;
    vmm += w * a * a, vgg += w * b * b, vmg += w * a * b;
  }
  if (!(vmm > 0) || !(vgg > 0)) {
    log_warning(std::string("LCC undefined: the ") + (vmm > 0 ? "ground truth" : "map") +
                " is constant over the scored vertices");
    return kNaN;
  }
  const double r = static_cast<double>(vmg / std::sqrt(vmm * vgg));
  return std::clamp(r, -1.0, 1.0);
}

/// Positive flags (top fraction by ground truth, ties with the threshold included).
std::vector<char> positives(const std::vector<double>& g, double fraction, std::size_t* count) {
  const std::size_t n = g.size();
  const std::size_t k = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(n) - 1e-9)), 1, n);
  std::vector<double> sorted = g;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k - 1), sorted.end(),
                   std::greater<double>());
  const double threshold = sorted[k - 1];
  std::vector<char> pos(n, 0);
  std::size_t c = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (g[i] >= threshold) pos[i] = 1, ++c;
  *count = c;
  return pos;
}

double auc_of(const Scored& s, const MetricOptions& o, std::size_t* npos_out = nullptr) {
  std::size_t npos = 0;
  const std::vector<char> pos = positives(s.g, o.positive_fraction, &npos);
  if (npos_out) *npos_out = npos;
  const std::size_t n = s.g.size(), nneg = n - npos;
  if (nneg == 0) {
    log_warning("AUC undefined: every scored vertex is a positive (constant ground truth)");
    return kNaN;
  }
  // Average ranks (1-based) of the map values; ties share the mean of their ranks.
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), std::size_t(0));
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    return s.m[a] < s.m[b] || (s.m[a] == s.m[b] && a < b);
  });
  long double rank_sum = 0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && s.m[idx[j + 1]] == s.m[idx[i]]) ++j;
    const long double avg = (static_cast<long double>(i + 1) + static_cast<long double>(j + 1)) / 2;
    for (std::size_t t = i; t <= j; ++t)
      if (pos[idx[t]]) rank_sum += avg;
    i = j + 1;
  }
  const long double p = static_cast<long double>(npos), q = static_cast<long double>(nneg);
  return static_cast<double>((rank_sum - p * (p + 1) / 2) / (p * q));
}

double nss_of(const Scored& s, const MetricOptions& o) {
  std::size_t npos = 0;
  const std::vector<char> pos = positives(s.g, o.positive_fraction, &npos);
  const std::size_t n = s.m.size();
  long double sum = 0;
  for (double v : s.m) sum += v;
  const long double mean = sum / static_cast<long double>(n);
  long double var = 0;
  for (double v : s.m) var += (v - mean) * (v - mean);
  var /= static_cast<long double>(n);
  if (!(var > 0)) {
    log_warning("NSS undefined: the map is constant over the scored vertices");
    return kNaN;
  }
  const long double sd = std::sqrt(var);
  long double z = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (pos[i]) z += (s.m[i] - mean) / sd;
  return static_cast<double>(z / static_cast<long double>(npos));
}

/// Shifted to ≥ 0 and normalised to sum 1; false when it sums to 0.
bool distribution(std::vector<double>& v) {
  const double lo = *std::min_element(v.begin(), v.end());
  if (lo < 0.0)
    for (double& x : v) x -= lo;
  long double sum = 0;
  for (double x : v) sum += x;
  if (!(sum > 0)) return false;
  for (double& x : v) x = static_cast<double>(x / sum);
  return true;
}

double kld_of(const Scored& s, const MetricOptions& o) {
  std::vector<double> p = s.g, q = s.m;
  if (!distribution(p)) throw InputError("KLD: the ground truth sums to 0 (no fixation anywhere)");
  if (!distribution(q)) std::fill(q.begin(), q.end(), 1.0 / static_cast<double>(q.size()));
  const double eps = o.kld_epsilon;
  long double kl = 0;
  for (std::size_t i = 0; i < p.size(); ++i) kl += p[i] * std::log(eps + p[i] / (q[i] + eps));
  return static_cast<double>(kl);
}

}  // namespace

double lcc(const std::vector<double>& map, const std::vector<double>& gt,
           const std::vector<double>* weights) {
  return pearson(collect(map, gt, weights), weights != nullptr);
}

double auc(const std::vector<double>& map, const std::vector<double>& gt, const MetricOptions& o) {
  check(o);
  return auc_of(collect(map, gt, nullptr), o);
}

double nss(const std::vector<double>& map, const std::vector<double>& gt, const MetricOptions& o) {
  check(o);
  return nss_of(collect(map, gt, nullptr), o);
}

double kld(const std::vector<double>& map, const std::vector<double>& gt, const MetricOptions& o) {
  check(o);
  return kld_of(collect(map, gt, nullptr), o);
}

MetricScores score(const std::vector<double>& map, const std::vector<double>& gt,
                   const std::vector<double>* weights, const MetricOptions& o) {
  check(o);
  const Scored s = collect(map, gt, weights);
  MetricScores r;
  r.scored = s.g.size();
  r.lcc = pearson(s, false);
  r.lcc_weighted = weights ? pearson(s, true) : kNaN;
  r.auc = auc_of(s, o, &r.positives);
  r.nss = nss_of(s, o);
  r.kld = kld_of(s, o);
  return r;
}

std::vector<double> vertex_areas(const Mesh& mesh) {
  const std::size_t n = source_vertex_count(mesh);
  std::vector<double> area(n, 0.0);
  OpenMesh::VPropHandleT<int> src;
  const bool has_src = mesh.get_property_handle(src, props::source_vertex.name);
  for (auto f : mesh.faces()) {
    const double a = face_area_normal(mesh, f).norm() / 6.0;
    for (auto v : mesh.fv_range(f)) {
      int i = has_src ? mesh.property(src, v) : v.idx();
      if (i < 0 || static_cast<std::size_t>(i) >= n) i = v.idx();
      if (static_cast<std::size_t>(i) < n) area[static_cast<std::size_t>(i)] += a;
    }
  }
  return area;
}

std::vector<double> read_values_txt(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IOError("cannot open " + path);
  std::vector<double> v;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    const auto e = line.find_last_not_of(" \t\r");
    const std::string tok = line.substr(b, e - b + 1);
    std::string low = tok;
    std::transform(low.begin(), low.end(), low.begin(), [](unsigned char c) { return std::tolower(c); });
    if (low == "nan" || low == "-nan" || low == "+nan") {
      v.push_back(kNaN);
      continue;
    }
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0')
      throw InputError(path + ":" + std::to_string(lineno) + ": not a number: '" + tok + "'");
    v.push_back(x);
  }
  if (in.bad()) throw IOError("cannot read " + path);
  return v;
}

}  // namespace meshsal
