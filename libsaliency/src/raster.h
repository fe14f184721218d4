// raster.h (internal): the triangle traversal render.cpp and viewpoint.cpp share. Corners are in
// fixed point (1/256 sample); sample (i, j) sits at (i + 1/2, j + 1/2); a sample is inside when no
// edge function is negative, all in exact 64-bit integers, so both give the same coverage.
#pragma once

#include <algorithm>
#include <cstdint>

namespace meshsal::detail {

constexpr int kSubBits = 8;  // fixed point: 1/256 sample
constexpr std::int32_t kSub = 1 << kSubBits;

// Floor and ceiling of a / 256 (>> is an arithmetic shift for negative values with every supported
// compiler, and C++20 requires it).
inline std::int32_t floor_sub(std::int32_t a) { return a >> kSubBits; }
inline std::int32_t ceil_sub(std::int32_t a) { return -((-a) >> kSubBits); }

/// One triangle's walk over the samples of a width × height buffer.
struct TriangleSamples {
  std::int64_t area = 0;  ///< twice the area, in fixed point² (> 0)
  bool swapped = false;   ///< b and c were swapped to make the corners counter-clockwise
  std::int32_t i0 = 0, i1 = -1, j0 = 0, j1 = -1;  ///< the samples of the bounding box
  std::int64_t row0 = 0, row1 = 0, row2 = 0;      ///< edge functions at (i0, j0)
  std::int64_t dx0 = 0, dy0 = 0, dx1 = 0, dy1 = 0, dx2 = 0, dy2 = 0;  ///< their steps

  /// Calls inside(i, j, w0, w1, w2) for each sample in the triangle, rows from j0, columns from
  /// i0; w0 weighs corner a (edge b -> c), w1 weighs b, w2 weighs c (after the swap), and
  /// w0 + w1 + w2 = area.
  template <class Inside>
  void for_each(Inside&& inside) const {
    std::int64_t r0 = row0, r1 = row1, r2 = row2;
    for (std::int32_t j = j0; j <= j1; ++j, r0 += dy0, r1 += dy1, r2 += dy2) {
      std::int64_t w0 = r0, w1 = r1, w2 = r2;
      for (std::int32_t i = i0; i <= i1; ++i, w0 += dx0, w1 += dx1, w2 += dx2)
        if ((w0 | w1 | w2) >= 0) inside(i, j, w0, w1, w2);  // else some edge function is negative
    }
  }
};

/// Sets up the walk of triangle (a, b, c) (anything with int32 x, y in fixed point) over a
/// width × height buffer. False when no sample can be inside: its bounding box holds no sample
/// centre (tested first: most triangles of a big mesh hold none) or it has no area. When true, b
/// and c are swapped if that makes the corners counter-clockwise (t.swapped says so).
template <class Corner>
bool triangle_samples(const Corner*& a, const Corner*& b, const Corner*& c, std::int32_t width,
                      std::int32_t height, TriangleSamples& t) {
  t.i0 = std::max(0, ceil_sub(std::min({a->x, b->x, c->x}) - kSub / 2));
  t.i1 = std::min(width - 1, floor_sub(std::max({a->x, b->x, c->x}) - kSub / 2));
  if (t.i0 > t.i1) return false;
  t.j0 = std::max(0, ceil_sub(std::min({a->y, b->y, c->y}) - kSub / 2));
  t.j1 = std::min(height - 1, floor_sub(std::max({a->y, b->y, c->y}) - kSub / 2));
  if (t.j0 > t.j1) return false;
  // edge function of p -> q at (x, y): positive on the left
  auto edge = [](const Corner* p, const Corner* q, std::int64_t x, std::int64_t y) {
    return std::int64_t(q->x - p->x) * (y - p->y) - std::int64_t(q->y - p->y) * (x - p->x);
  };
  t.area = edge(a, b, c->x, c->y);
  if (t.area == 0) return false;
  t.swapped = t.area < 0;
  if (t.swapped) std::swap(b, c), t.area = -t.area;
  const std::int64_t sx0 = std::int64_t(t.i0) * kSub + kSub / 2, sy0 = std::int64_t(t.j0) * kSub + kSub / 2;
  t.row0 = edge(b, c, sx0, sy0), t.row1 = edge(c, a, sx0, sy0), t.row2 = edge(a, b, sx0, sy0);
  t.dx0 = -std::int64_t(c->y - b->y) * kSub, t.dy0 = std::int64_t(c->x - b->x) * kSub;
  t.dx1 = -std::int64_t(a->y - c->y) * kSub, t.dy1 = std::int64_t(a->x - c->x) * kSub;
  t.dx2 = -std::int64_t(b->y - a->y) * kSub, t.dy2 = std::int64_t(b->x - a->x) * kSub;
  return true;
}

}  // namespace meshsal::detail
