#include "spatial.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace meshsal {
namespace detail {

PointGrid::PointGrid(const std::vector<Vec3>& points, double cell) {
  Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (const Vec3& p : points) lo.minimize(p), hi.maximize(p);
  if (points.empty()) lo = hi = Vec3(0, 0, 0);
  const Vec3 ext = hi - lo;
  if (!(cell > 0)) cell = std::max({ext[0], ext[1], ext[2], 1e-300});
  // at most ~4 cells a point (and 2^26 cells): coarser cells only cost more distance tests
  const double limit = std::min(4.0 * std::max<double>(points.size(), 1), double(1 << 26));
  for (;;) {
    double cells = 1;
    for (int k = 0; k < 3; ++k) cells *= std::floor(ext[k] / cell) + 1;
    if (cells <= limit) break;
    cell *= 1.5;
  }
  origin_ = lo;
  inv_cell_ = 1.0 / cell;
  for (int k = 0; k < 3; ++k) dims_[k] = static_cast<int>(std::floor(ext[k] * inv_cell_)) + 1;
  const std::size_t n_cells = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
  std::vector<int> cell_id(points.size());
  start_.assign(n_cells + 1, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto c = cell_of(points[i]);
    cell_id[i] = (c[2] * dims_[1] + c[1]) * dims_[0] + c[0];
    ++start_[cell_id[i] + 1];
  }
  for (std::size_t c = 0; c < n_cells; ++c) start_[c + 1] += start_[c];
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  order_.resize(points.size());
  sorted_.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int k = fill[cell_id[i]]++;
    order_[k] = static_cast<int>(i);
    sorted_[k] = points[i];
  }
}

std::array<int, 3> PointGrid::cell_of(const Vec3& p) const {
  std::array<int, 3> c{};
  for (int k = 0; k < 3; ++k) {
    const double x = std::floor((p[k] - origin_[k]) * inv_cell_);
    c[k] = x < 0 ? 0 : (x >= dims_[k] ? dims_[k] - 1 : static_cast<int>(x));
  }
  return c;
}

TriangleBVH::TriangleBVH(const std::vector<Vec3>& points, const std::vector<int>& tris,
                         std::vector<int> faces)
    : points_(&points), tris_(&tris), faces_(std::move(faces)) {
  if (faces_.empty()) return;
  centroid_.resize(tris.size() / 3);
  for (int f : faces_) {
    const int* t = &tris[3 * f];
    centroid_[f] = (points[t[0]] + points[t[1]] + points[t[2]]) / 3.0;
  }
  nodes_.reserve(2 * faces_.size() / 2 + 2);
  build(0, static_cast<int>(faces_.size()), 0);
}

int TriangleBVH::build(int begin, int end, int depth) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  Vec3 clo = lo, chi = hi;
  for (int i = begin; i < end; ++i) {
    const int* t = &(*tris_)[3 * faces_[i]];
    for (int k = 0; k < 3; ++k) lo.minimize((*points_)[t[k]]), hi.maximize((*points_)[t[k]]);
    clo.minimize(centroid_[faces_[i]]), chi.maximize(centroid_[faces_[i]]);
  }
  nodes_[id].lo = lo;
  nodes_[id].hi = hi;
  nodes_[id].begin = begin;
  nodes_[id].end = end;
  if (end - begin <= 4 || depth >= 60) return id;
  const Vec3 ext = chi - clo;
  const int axis = ext[0] >= ext[1] && ext[0] >= ext[2] ? 0 : (ext[1] >= ext[2] ? 1 : 2);
  const int mid = (begin + end) / 2;
  std::nth_element(faces_.begin() + begin, faces_.begin() + mid, faces_.begin() + end,
                   [&](int a, int b) {
                     if (centroid_[a][axis] != centroid_[b][axis])
                       return centroid_[a][axis] < centroid_[b][axis];
                     return a < b;
                   });
  const int l = build(begin, mid, depth + 1);
  const int r = build(mid, end, depth + 1);
  nodes_[id].left = l;
  nodes_[id].right = r;
  return id;
}

double point_triangle_distance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5 (closest point by Voronoi regions).
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = OpenMesh::dot(ab, ap), d2 = OpenMesh::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return ap.sqrnorm();
  const Vec3 bp = p - b;
  const double d3 = OpenMesh::dot(ab, bp), d4 = OpenMesh::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return bp.sqrnorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return (p - (a + v * ab)).sqrnorm();
  }
  const Vec3 cp = p - c;
  const double d5 = OpenMesh::dot(ab, cp), d6 = OpenMesh::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return cp.sqrnorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return (p - (a + w * ac)).sqrnorm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return (p - (b + w * (c - b))).sqrnorm();
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) {  // degenerate triangle: nearest of its three edges' ends
    return std::min({ap.sqrnorm(), bp.sqrnorm(), cp.sqrnorm()});
  }
  const double v = vb / denom, w = vc / denom;
  return (p - (a + ab * v + ac * w)).sqrnorm();
}

namespace {
std::uint64_t spread_bits(std::uint64_t x) {  // 21 bits to every third bit
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}
}  // namespace

std::vector<int> morton_order(const Vec3* points, int n) {
  Vec3 lo(0.0), hi(0.0);
  bool first = true;
  for (int i = 0; i < n; ++i) {
    const Vec3& p = points[i];
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) continue;
    if (first) lo = hi = p, first = false;
    lo.minimize(p), hi.maximize(p);
  }
  std::vector<std::pair<std::uint64_t, int>> code(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    std::uint64_t c = 0;
    for (int k = 0; k < 3; ++k) {
      const double t = hi[k] > lo[k] ? (points[i][k] - lo[k]) / (hi[k] - lo[k]) * 2097151.0 : 0.0;
      const std::uint64_t q = t >= 0.0 ? (t <= 2097151.0 ? static_cast<std::uint64_t>(t) : 2097151u) : 0u;
      c |= spread_bits(q) << k;
    }
    code[static_cast<std::size_t>(i)] = {c, i};
  }
  std::sort(code.begin(), code.end());
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) order[static_cast<std::size_t>(j)] = code[static_cast<std::size_t>(j)].second;
  return order;
}

}  // namespace detail
}  // namespace meshsal
