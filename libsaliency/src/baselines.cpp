#include <meshsal/baselines.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include "given_normals.h"
#include "spatial.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace meshsal {

namespace {

double clamped_cot(const Vec3& a, const Vec3& b) {
  constexpr double bound = 19.1;  // cot(3°)
  const double c = OpenMesh::cross(a, b).norm();
  const double cot = OpenMesh::dot(a, b) / std::max(c, std::numeric_limits<double>::min());
  return std::clamp(cot, -bound, bound);
}

void check_options(const Lee2005Options& o) {
  if (o.scales.empty()) throw OptionError("lee2005: at least one scale is needed");
  for (double s : o.scales)
    if (!(s > 0.0) || !std::isfinite(s)) throw OptionError("lee2005: scales must be > 0");
  if (!(o.epsilon_fraction > 0.0) || !std::isfinite(o.epsilon_fraction))
    throw OptionError("lee2005: epsilon_fraction must be > 0");
  if (o.suppression_rings < 1) throw OptionError("lee2005: suppression_rings must be >= 1");
  if (!(o.flat_tolerance >= 0.0)) throw OptionError("lee2005: flat_tolerance must be >= 0");
}

/// Vertex indices of the k-ring of every vertex (CSR), excluding the vertex itself.
void k_rings(const Mesh& mesh, int k, std::vector<int>& start, std::vector<int>& ring) {
  const int n = static_cast<int>(mesh.n_vertices());
  start.assign(static_cast<std::size_t>(n) + 1, 0);
  std::vector<std::vector<int>> rings(static_cast<std::size_t>(n));
#pragma omp parallel
  {
    std::vector<int> mark(static_cast<std::size_t>(n), -1);
    std::vector<int> frontier, next;
#pragma omp for schedule(dynamic, 256)
    for (int v = 0; v < n; ++v) {
      auto& r = rings[static_cast<std::size_t>(v)];
      mark[static_cast<std::size_t>(v)] = v;
      frontier.assign(1, v);
      for (int d = 0; d < k && !frontier.empty(); ++d) {
        next.clear();
        for (int u : frontier)
          for (auto w : mesh.vv_range(Mesh::VertexHandle(u)))
            if (mark[static_cast<std::size_t>(w.idx())] != v) {
              mark[static_cast<std::size_t>(w.idx())] = v;
              next.push_back(w.idx());
              r.push_back(w.idx());
            }
        frontier.swap(next);
      }
    }
  }
  for (int v = 0; v < n; ++v)
    start[static_cast<std::size_t>(v) + 1] =
        start[static_cast<std::size_t>(v)] + static_cast<int>(rings[static_cast<std::size_t>(v)].size());
  ring.clear();
  ring.reserve(static_cast<std::size_t>(start.back()));
  for (auto& r : rings) ring.insert(ring.end(), r.begin(), r.end());
}

void write_map(Mesh& mesh, const std::vector<double>& map) {
  const auto h = props::get_or_add(mesh, props::saliency);
  for (auto v : mesh.vertices()) mesh.property(h, v) = static_cast<float>(map[static_cast<std::size_t>(v.idx())]);
  remove_run_record(mesh, "prior");  // a new map: no prior in it (prior.h)
  remove_run_record(mesh, "fusion");  // nor a fusion (fusion.h)
  props::remove(mesh, props::saliency_chain);
}

double mean_abs(const std::vector<double>& h, const std::vector<char>& active) {
  double s = 0.0;
  std::size_t c = 0;
  for (std::size_t i = 0; i < h.size(); ++i)
    if (active[i]) s += std::abs(h[i]), ++c;
  return c ? s / static_cast<double>(c) : 0.0;
}

}  // namespace

std::vector<double> mean_curvature(const Mesh& mesh) { return detail::mean_curvature(mesh, vertex_normals(mesh)); }

std::vector<double> detail::mean_curvature(const Mesh& mesh, const std::vector<Vec3>& normals) {
  const std::size_t n = mesh.n_vertices();
  if (normals.size() != n) throw std::logic_error("mean_curvature: normals of another mesh");
  std::vector<Vec3> K(n, Vec3(0, 0, 0));
  std::vector<double> area(n, 0.0);
  for (auto f : mesh.faces()) {
    int idx[3], c = 0;
    for (auto v : mesh.fv_range(f)) idx[c++] = v.idx();
    if (c != 3) continue;
    Vec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = mesh.point(Mesh::VertexHandle(idx[k]));
    const double a = OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm() / 2.0;
    if (!(a > 0.0) || !std::isfinite(a)) continue;
    double cot[3];
    for (int k = 0; k < 3; ++k) cot[k] = clamped_cot(p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
    for (int k = 0; k < 3; ++k) {  // edge (i, j) opposite corner k
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      K[static_cast<std::size_t>(idx[i])] += cot[k] * (p[j] - p[i]);
      K[static_cast<std::size_t>(idx[j])] += cot[k] * (p[i] - p[j]);
    }
    // Mixed Voronoi area (Meyer et al. 2003).
    int obtuse = -1;
    for (int k = 0; k < 3; ++k)
      if (OpenMesh::dot(p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]) < 0.0) obtuse = k;
    for (int k = 0; k < 3; ++k) {
      double ak;
      if (obtuse < 0) {
        const int q = (k + 1) % 3, r = (k + 2) % 3;  // 1/8 (|PR|² cot Q + |PQ|² cot R)
        ak = ((p[r] - p[k]).sqrnorm() * cot[q] + (p[q] - p[k]).sqrnorm() * cot[r]) / 8.0;
      } else {
        ak = obtuse == k ? a / 2.0 : a / 4.0;
      }
      area[static_cast<std::size_t>(idx[k])] += ak;
    }
  }
  std::vector<double> H(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(area[i] > 0.0)) continue;
    const double h = 0.5 * OpenMesh::dot(K[i] / (2.0 * area[i]), normals[i]);
    H[i] = std::isfinite(h) ? -h : 0.0;  // sign: positive on a convex (outward-normal) sphere
  }
  return H;
}

std::vector<double> lee2005_map(const Mesh& mesh, const Lee2005Options& o, BaselineResult* result) {
  check_options(o);
  if (mesh.n_faces() == 0) throw InputError("lee2005: the mesh has no faces");
  const std::size_t n = mesh.n_vertices();
  const std::vector<char> active = in_face(mesh);
  std::vector<double> H = mean_curvature(mesh);
  for (double& h : H) h = std::abs(h);
  const double eps = o.epsilon_fraction * mesh_scale(mesh);
  if (!(eps > 0.0)) throw InputError("lee2005: the mesh has zero extent");

  // The distinct Gaussian widths (σ_i and 2σ_i), ascending; each scale's two indices into them.
  std::vector<double> sig;
  for (double s : o.scales) sig.push_back(s * eps), sig.push_back(2.0 * s * eps);
  std::sort(sig.begin(), sig.end());
  sig.erase(std::unique(sig.begin(), sig.end()), sig.end());
  const std::size_t ns = o.scales.size(), nw = sig.size();
  std::vector<std::size_t> fine(ns), coarse(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    fine[i] = static_cast<std::size_t>(std::lower_bound(sig.begin(), sig.end(), o.scales[i] * eps) - sig.begin());
    coarse[i] = static_cast<std::size_t>(std::lower_bound(sig.begin(), sig.end(), 2.0 * o.scales[i] * eps) - sig.begin());
  }
  std::vector<double> reach2(nw), inv2s2(nw);
  for (std::size_t k = 0; k < nw; ++k) reach2[k] = 4.0 * sig[k] * sig[k], inv2s2[k] = 1.0 / (2.0 * sig[k] * sig[k]);
  const double radius = 2.0 * sig.back();

  std::vector<int> ids;  // mesh vertex of each grid point
  std::vector<Vec3> pts;
  for (std::size_t i = 0; i < n; ++i)
    if (active[i]) ids.push_back(static_cast<int>(i)), pts.push_back(mesh.point(Mesh::VertexHandle(static_cast<int>(i))));
  const detail::PointGrid grid(pts, radius / 2.0);
  const int np = static_cast<int>(pts.size());

  // S[i][v] = |G(v, σ_i) − G(v, 2σ_i)|.
  std::vector<std::vector<double>> S(ns, std::vector<double>(n, 0.0));
#pragma omp parallel
  {
    std::vector<double> num(nw), den(nw);
#pragma omp for schedule(dynamic, 64)
    for (int q = 0; q < np; ++q) {
      std::fill(num.begin(), num.end(), 0.0);
      std::fill(den.begin(), den.end(), 0.0);
      const Vec3 c = pts[static_cast<std::size_t>(q)];
      grid.for_each_within(c, radius, [&](int j) {
        const double d2 = (pts[static_cast<std::size_t>(j)] - c).sqrnorm();
        const double hj = H[static_cast<std::size_t>(ids[static_cast<std::size_t>(j)])];
        for (std::size_t k = nw; k-- > 0;) {
          if (d2 > reach2[k]) break;
          const double w = std::exp(-d2 * inv2s2[k]);
          num[k] += w * hj, den[k] += w;
        }
      });
      const std::size_t v = static_cast<std::size_t>(ids[static_cast<std::size_t>(q)]);
      for (std::size_t i = 0; i < ns; ++i) {
        const double g1 = num[fine[i]] / den[fine[i]], g2 = num[coarse[i]] / den[coarse[i]];
        S[i][v] = std::abs(g1 - g2);
      }
    }
  }

  std::vector<int> rstart, ring;
  k_rings(mesh, o.suppression_rings, rstart, ring);
  const double mean_h = mean_abs(H, active);
  BaselineResult r;
  r.epsilon = eps;
  r.mean_abs_curvature = mean_h;
  std::vector<double> total(n, 0.0);
  for (std::size_t i = 0; i < ns; ++i) {
    std::vector<double>& s = S[i];
    double lo = 0, hi = 0;
    minmax_normalise(s, active, &lo, &hi);
    if (!(hi - lo > o.flat_tolerance * mean_h)) {
      ++r.flat_scales;
      r.suppression.push_back(0.0);
      r.local_maxima.push_back(0);
      continue;
    }
    // Local maxima over the k-ring; the first global maximum (value 1) is left out of the mean.
    std::size_t global = n;
    for (std::size_t v = 0; v < n; ++v)
      if (active[v] && s[v] == 1.0) {
        global = v;
        break;
      }
    double sum = 0.0;
    std::size_t count = 0, maxima = 0;
    for (std::size_t v = 0; v < n; ++v) {
      if (!active[v]) continue;
      bool ge = true, gt = false;
      for (int t = rstart[v]; t < rstart[v + 1] && ge; ++t) {
        const double u = s[static_cast<std::size_t>(ring[static_cast<std::size_t>(t)])];
        ge = s[v] >= u;
        gt = gt || s[v] > u;
      }
      if (!ge || !gt) continue;
      ++maxima;
      if (v == global) continue;
      sum += s[v], ++count;
    }
    const double mbar = count ? sum / static_cast<double>(count) : 0.0;
    const double factor = (1.0 - mbar) * (1.0 - mbar);
    r.suppression.push_back(factor);
    r.local_maxima.push_back(maxima);
    for (std::size_t v = 0; v < n; ++v) total[v] += factor * s[v];
  }
  minmax_normalise(total, active, &r.min_value, &r.max_value);
  if (result) *result = r;
  return total;
}

BaselineResult lee2005(Mesh& mesh, const Lee2005Options& o) {
  BaselineResult r;
  const std::vector<double> map = lee2005_map(mesh, o, &r);
  write_map(mesh, map);
  std::ostringstream scales;
  for (std::size_t i = 0; i < o.scales.size(); ++i) scales << (i ? "," : "") << o.scales[i];
  RunRecord rec("smooth");
  rec.option("method", "lee2005")
      .option("scales", scales.str())
      .option("epsilon_fraction", o.epsilon_fraction)
      .option("suppression_rings", o.suppression_rings)
      .option("flat_tolerance", o.flat_tolerance)
      .result("epsilon", r.epsilon)
      .result("mean_abs_curvature", r.mean_abs_curvature)
      .result("flat_scales", static_cast<long long>(r.flat_scales))
      .result("min_value", r.min_value)
      .result("max_value", r.max_value);
  store_run_record(mesh, rec);
  if (r.flat_scales == o.scales.size()) log_info("lee2005: no scale has contrast, the map is all 0");
  return r;
}

BaselineResult curvature_saliency(Mesh& mesh) {
  if (mesh.n_faces() == 0) throw InputError("curvature: the mesh has no faces");
  const std::vector<char> active = in_face(mesh);
  std::vector<double> H = mean_curvature(mesh);
  for (double& h : H) h = std::abs(h);
  BaselineResult r;
  r.mean_abs_curvature = mean_abs(H, active);
  minmax_normalise(H, active, &r.min_value, &r.max_value);
  write_map(mesh, H);
  RunRecord rec("smooth");
  rec.option("method", "curvature")
      .result("mean_abs_curvature", r.mean_abs_curvature)
      .result("min_value", r.min_value)
      .result("max_value", r.max_value);
  store_run_record(mesh, rec);
  return r;
}

}  // namespace meshsal
