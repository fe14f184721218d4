// Internal spatial structures of the library (not installed).
#pragma once

#include <meshsal/mesh.h>

#include <array>
#include <cstdint>
#include <vector>

namespace meshsal {
namespace detail {

/// A uniform grid over points, cells stored sorted (counting sort) for cache-friendly queries.
class PointGrid {
public:
  /// `cell` is the preferred cell size; it is enlarged if the grid would exceed ~4 cells a point.
  PointGrid(const std::vector<Vec3>& points, double cell);
  /// Calls f(index) for every point within distance `radius` of `q` (inclusive), in a fixed order.
  template <class F>
  void for_each_within(const Vec3& q, double radius, F&& f) const;
  /// Points in grid order (use as a cache-friendly processing order).
  const std::vector<int>& order() const { return order_; }
  /// The points in that order: sorted_points()[k] is points[order()[k]].
  const std::vector<Vec3>& sorted_points() const { return sorted_; }
  /// Cells: cell c holds order()[cell_begin(c) .. cell_begin(c + 1)).
  std::size_t n_cells() const { return start_.size() - 1; }
  int cell_begin(std::size_t c) const { return start_[c]; }
  /// The cell a position falls in (clamped to the grid).
  int cell_id(const Vec3& p) const {
    const auto c = cell_of(p);
    return (c[2] * dims_[1] + c[1]) * dims_[0] + c[0];
  }
  /// Calls f(cell) for every cell the box q ± radius overlaps, in a fixed order: with
  /// cell_id, a caller keeps its own points by cell.
  template <class F>
  void for_each_cell_near(const Vec3& q, double radius, F&& f) const;

private:
  std::array<int, 3> cell_of(const Vec3& p) const;
  Vec3 origin_;
  double inv_cell_ = 1.0;
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<int> start_;   // cells + 1
  std::vector<int> order_;   // point indices sorted by cell
  std::vector<Vec3> sorted_;  // points in that order
};

template <class F>
void PointGrid::for_each_within(const Vec3& q, double radius, F&& f) const {
  const Vec3 lo = q - Vec3(radius, radius, radius), hi = q + Vec3(radius, radius, radius);
  const auto a = cell_of(lo), b = cell_of(hi);
  const double r2 = radius * radius;
  for (int z = a[2]; z <= b[2]; ++z)
    for (int y = a[1]; y <= b[1]; ++y) {
      const int row = (z * dims_[1] + y) * dims_[0];
      const int s = start_[row + a[0]], e = start_[row + b[0] + 1];
      for (int k = s; k < e; ++k) {
        const Vec3 d = sorted_[k] - q;
        if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= r2) f(order_[k]);
      }
    }
}

template <class F>
void PointGrid::for_each_cell_near(const Vec3& q, double radius, F&& f) const {
  const auto a = cell_of(q - Vec3(radius, radius, radius)), b = cell_of(q + Vec3(radius, radius, radius));
  for (int z = a[2]; z <= b[2]; ++z)
    for (int y = a[1]; y <= b[1]; ++y) {
      const int row = (z * dims_[1] + y) * dims_[0];
      for (int x = a[0]; x <= b[0]; ++x) f(row + x);
    }
}

/// Bounding-volume hierarchy over triangles, for "which triangles come within r of q".
class TriangleBVH {
public:
  TriangleBVH() = default;
  TriangleBVH(const std::vector<Vec3>& points, const std::vector<int>& tris,
              std::vector<int> faces);
  bool empty() const { return faces_.empty(); }
  /// Calls f(face) for every face whose closest point to q is within `radius`.
  template <class F>
  void for_each_within(const Vec3& q, double radius, F&& f) const;

private:
  struct Node {
    Vec3 lo, hi;
    int left = -1, right = -1, begin = 0, end = 0;
  };
  int build(int begin, int end, int depth);
  const std::vector<Vec3>* points_ = nullptr;
  const std::vector<int>* tris_ = nullptr;
  std::vector<int> faces_;
  std::vector<Vec3> centroid_;
  std::vector<Node> nodes_;
};

/// Squared distance from p to triangle abc.
double point_triangle_distance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

template <class F>
void TriangleBVH::for_each_within(const Vec3& q, double radius, F&& f) const {
  if (nodes_.empty()) return;
  const double r2 = radius * radius;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top) {
    const Node& n = nodes_[stack[--top]];
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = q[k] < n.lo[k] ? n.lo[k] - q[k] : (q[k] > n.hi[k] ? q[k] - n.hi[k] : 0.0);
      d2 += d * d;
    }
    if (d2 > r2) continue;
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i) {
        const int fi = faces_[i];
        const int* t = &(*tris_)[3 * fi];
        if (point_triangle_distance2(q, (*points_)[t[0]], (*points_)[t[1]], (*points_)[t[2]]) <= r2)
          f(fi);
      }
    } else {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
}

/// The indices 0..n-1 of `points` sorted by the Morton code of their position (21 bits an axis
/// over the bounding box of the finite points; a NaN or −∞ coordinate counts as the box's low
/// side, +∞ as its high side; ties by index): new index -> old. Points close in space get close indices, so
/// that a sweep over a neighbourhood reads compact ranges of memory.
std::vector<int> morton_order(const Vec3* points, int n);

}  // namespace detail
}  // namespace meshsal
