#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include "compact.h"
#include "given_normals.h"
#include "simd.h"
#include "spatial.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace meshsal {

int zernike_count(int order) {
  int n = 0;
  for (int p = 0; p <= order; ++p)
    for (int q = p % 2; q <= p; q += 2) ++n;
  return n;
}

double zernike_radial(int p, int q, double rho) {
  q = std::abs(q);
  if ((p - q) % 2) return 0.0;
  double sum = 0.0;
  for (int k = 0; k <= (p - q) / 2; ++k) {
    // (-1)^k (p-k)! / (k! ((p+q)/2-k)! ((p-q)/2-k)!)
    double c = std::tgamma(p - k + 1.0) /
               (std::tgamma(k + 1.0) * std::tgamma((p + q) / 2 - k + 1.0) *
                std::tgamma((p - q) / 2 - k + 1.0));
    sum += (k % 2 ? -c : c) * std::pow(rho, p - 2 * k);
  }
  return sum;
}

ZernikeBasis zernike_basis(int grid, int order) {
  ZernikeBasis b;
  b.grid = grid;
  b.order = order;
  const double s = 2.0 / grid, dA = s * s;
  for (int j = 0; j < grid; ++j)
    for (int i = 0; i < grid; ++i) {
      const double x = -1.0 + (i + 0.5) * s, y = -1.0 + (j + 0.5) * s;
      if (x * x + y * y <= 1.0) {
        b.cell_index.push_back(j * grid + i);
        b.cell_x.push_back(x);
        b.cell_y.push_back(y);
      }
    }
  for (int p = 0; p <= order; ++p)
    for (int q = p % 2; q <= p; q += 2) b.p.push_back(p), b.q.push_back(q);
  const int nc = b.n_cells(), nm = b.n_moments();
  b.weight.resize(static_cast<std::size_t>(nm) * nc);
  for (int m = 0; m < nm; ++m)
    for (int c = 0; c < nc; ++c) {
      const double rho = std::hypot(b.cell_x[c], b.cell_y[c]);
      const double theta = std::atan2(b.cell_y[c], b.cell_x[c]);
      const double scale = (b.p[m] + 1) / M_PI * dA * zernike_radial(b.p[m], b.q[m], rho);
      b.weight[static_cast<std::size_t>(m) * nc + c] =
          std::polar(scale, -b.q[m] * theta);  // conj(V_pq)
    }
  return b;
}

std::vector<std::complex<double>> ZernikeBasis::moments(const std::vector<double>& h) const {
  const int nc = n_cells(), nm = n_moments();
  std::vector<std::complex<double>> z(nm);
  for (int m = 0; m < nm; ++m) {
    std::complex<double> acc = 0;
    for (int c = 0; c < nc; ++c) acc += weight[static_cast<std::size_t>(m) * nc + c] * h[c];
    z[m] = acc;
  }
  return z;
}

namespace {

void check_options(const DescribeOptions& o) {
  if (!(o.radius > 0) || !std::isfinite(o.radius))
    throw OptionError("describe: radius must be a positive fraction of the mesh scale");
  if (o.absolute_radius < 0 || !std::isfinite(o.absolute_radius))
    throw OptionError("describe: absolute radius must be >= 0");
  if (o.grid < 2 || o.grid > 256) throw OptionError("describe: grid must be in [2, 256]");
  if (o.order < 0 || o.order > 20) throw OptionError("describe: order must be in [0, 20]");
  if (!std::isfinite(o.no_hit_height)) throw OptionError("describe: no-hit height must be finite");
  if (!(o.share_spacing >= 0) || !std::isfinite(o.share_spacing))
    throw OptionError("describe: the share spacing must be a finite number >= 0 (grid cells)");
}

// An in-plane axis that turns with the mesh: the tangential part of the edge to the vertex's
// lowest-indexed neighbour (so the descriptor of a rotated copy is computed on the same grid);
// for a vertex without such an edge (isolated), `fallback` (the caller's axis that turns with the
// mesh, when it has one: non-zero); a fixed axis when neither exists.
Vec3 tangent_axis(const Mesh& mesh, Mesh::VertexHandle v, const Vec3& n, const Vec3& fallback) {
  Vec3 best(0, 0, 0);
  int best_idx = std::numeric_limits<int>::max();
  const Vec3& p = mesh.point(v);
  for (auto u : mesh.vv_range(v)) {
    Vec3 d = mesh.point(u) - p;
    d -= OpenMesh::dot(d, n) * n;
    const double len = d.norm();
    if (len > 1e-12 * (mesh.point(u) - p).norm() && len > 0 && u.idx() < best_idx) {
      best_idx = u.idx();
      best = d / len;
    }
  }
  if (best_idx != std::numeric_limits<int>::max()) return best;
  if (fallback.sqrnorm() > 0) return fallback;
  Vec3 a = std::abs(n[0]) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  a -= OpenMesh::dot(a, n) * n;
  return a.normalized();
}

// Per local vertex (coordinates in units of R): its projection u, v in cell units (cell i's centre
// at i), its height h along the normal, and a code for face_covers. The cells whose centre lies
// in a face's projected bounding box are columns lo_u..hi_u, lo_u = max(0, ceil(min u)) and
// hi_u = min(G - 1, floor(max u)), computed in float as below (clamped to [-1, G] and shifted to
// >= 0, truncation is floor); both roundings are monotone, so lo_u is the least of the corners'
// ceil_u and hi_u the greatest of their floor_u. Bits 0-8 of the code hold floor_u + 1, bits 9-17
// floor_v + 1, bit 18 "within R of the vertex" (and among the `near` vertices), bit 19 (20)
// ceil_u <= floor_u (the same in v). The arithmetic of u, v, h is that of the exact tests.
// The hot loops (project_vertices, select_faces, test_one_cell_faces) are written for GCC's
// vectoriser and compiled for AVX-512, AVX2 and the baseline (MESHSAL_WIDE_CLONES): elementwise
// float operations only, and no bool-typed values in a loop (they stop it vectorising).
struct Frame {
  float cx, cy, cz;            // the vertex, in local units
  float xs0, xs1, xs2, u_off;  // u = p . xs + u_off
  float ys0, ys1, ys2, v_off;  // v = p . ys + v_off
  float ns0, ns1, ns2;         // h = (p - c) . ns
  int G;
};

inline float clamp1(float x, float hi) { return x < -1.0f ? -1.0f : (x > hi ? hi : x); }

// The code of a corner at projection (u, v), squared distance d2 from the vertex
inline std::uint32_t corner_code(int G, float u, float v, float d2, std::uint32_t near) {
  const float gmax = static_cast<float>(G);
  const std::uint32_t in = (d2 <= 1.0f ? 1u : 0u) & near;
  const float cu = clamp1(u, gmax), cv = clamp1(v, gmax);
  const int ce_u = G + 1 - static_cast<int>(gmax + 1.0f - cu), fl_u = static_cast<int>(cu + 1.0f) - 1;
  const int ce_v = G + 1 - static_cast<int>(gmax + 1.0f - cv), fl_v = static_cast<int>(cv + 1.0f) - 1;
  const int lo_u = ce_u > 0 ? ce_u : 0, hi_u = fl_u < G - 1 ? fl_u : G - 1;
  const int lo_v = ce_v > 0 ? ce_v : 0, hi_v = fl_v < G - 1 ? fl_v : G - 1;
  const std::uint32_t ok_u = lo_u <= hi_u ? 1u : 0u, ok_v = lo_v <= hi_v ? 1u : 0u;
  return static_cast<std::uint32_t>(hi_u + 1) | static_cast<std::uint32_t>(hi_v + 1) << 9 | in << 18 |
         ok_u << 19 | ok_v << 20;
}

MESHSAL_WIDE_CLONES
void project_vertices(std::size_t nl, std::size_t n_near, const float* __restrict lx,
                      const float* __restrict ly, const float* __restrict lz, const Frame& fr,
                      float* __restrict pu, float* __restrict pv, float* __restrict ph,
                      std::uint32_t* __restrict code) {
  const float cx = fr.cx, cy = fr.cy, cz = fr.cz, xs0 = fr.xs0, xs1 = fr.xs1, xs2 = fr.xs2, u_off = fr.u_off;
  const float ys0 = fr.ys0, ys1 = fr.ys1, ys2 = fr.ys2, v_off = fr.v_off, ns0 = fr.ns0, ns1 = fr.ns1, ns2 = fr.ns2;
  const int G = fr.G;
#pragma omp simd
  for (std::size_t k = 0; k < nl; ++k) {
    const float x = lx[k], y = ly[k], z = lz[k];
    const float dx = x - cx, dy = y - cy, dz = z - cz;
    const float u = x * xs0 + y * xs1 + z * xs2 + u_off;
    const float v = x * ys0 + y * ys1 + z * ys2 + v_off;
    pu[k] = u, pv[k] = v, ph[k] = dx * ns0 + dy * ns1 + dz * ns2;
    code[k] = corner_code(G, u, v, dx * dx + dy * dy + dz * dz, k < n_near);
  }
}

// A corner's own first (lo) and last (hi) column (shift 0) or row (shift 9), from its code.
inline int corner_hi(std::uint32_t c, int shift) { return static_cast<int>((c >> shift) & 0x1FFu) - 1; }
inline int corner_lo(std::uint32_t c, int shift) {
  return static_cast<int>((c >> shift) & 0x1FFu) - static_cast<int>((c >> (19 + shift / 9)) & 1u);
}

// Does the projected bounding box of a face with these corner codes contain a cell centre, and is
// a corner within R? Exactly the test on the face's range of columns (and rows): a corner whose
// own lo_u > hi_u has lo_u = hi_u + 1 (the roundings move by less than a cell), so when no corner
// has lo_u <= hi_u the range is empty if and only if all corners share one hi_u.
inline std::uint32_t face_covers(std::uint32_t c0, std::uint32_t c1, std::uint32_t c2) {
  const std::uint32_t d = (c0 ^ c1) | (c1 ^ c2), o = c0 | c1 | c2;
  const std::uint32_t in_u = (((d & 0x1FFu) + 0x1FFu) >> 9) | ((o >> 19) & 1u);  // (x + 511) >> 9: x != 0
  const std::uint32_t in_v = ((((d >> 9) & 0x1FFu) + 0x1FFu) >> 9) | ((o >> 20) & 1u);
  return (o >> 18) & in_u & in_v & 1u;
}

// The faces (corner ids in structure-of-arrays form) whose projected bounding box holds a cell
// centre, with a corner within R: flag[f] = 1. Vectorised with gathers of the corners' codes.
MESHSAL_WIDE_CLONES
void select_faces(std::size_t nf, const int* __restrict i0, const int* __restrict i1, const int* __restrict i2,
                  const std::uint32_t* __restrict code, std::uint32_t* __restrict flag) {
#pragma omp simd
  for (std::size_t f = 0; f < nf; ++f) flag[f] = face_covers(code[i0[f]], code[i1[f]], code[i2[f]]);
}

// The faces' corners' cells, from their codes: columns i0..i1 and rows j0..j1 hold the cells
// whose centre lies in the face's projected bounding box (the ranges are empty for no cell).
inline void face_box(std::uint32_t c0, std::uint32_t c1, std::uint32_t c2, int& i0, int& i1, int& j0, int& j1) {
  i0 = std::min(std::min(corner_lo(c0, 0), corner_lo(c1, 0)), corner_lo(c2, 0));
  i1 = std::max(std::max(corner_hi(c0, 0), corner_hi(c1, 0)), corner_hi(c2, 0));
  j0 = std::min(std::min(corner_lo(c0, 9), corner_lo(c1, 9)), corner_lo(c2, 9));
  j1 = std::max(std::max(corner_hi(c0, 9), corner_hi(c1, 9)), corner_hi(c2, 9));
}

// The covering small faces cov[0..n) (corner ids in structure-of-arrays form, codes, projections
// and heights from project_vertices): multi[k] = 1 when face cov[k] covers more than one cell
// centre (the caller rasterises those); otherwise, when its one cell is in the disk and the cell's
// line meets the face, cell[k] is that cell and t[k] the height, and cell[k] = nc (a scratch
// cell) when not. The arithmetic of the one-by-one rasterisation with ilo = i0 and j = j0. Written
// for GCC's vectoriser: no bool-typed values, and one table lookup for the cell (cell_lut, row j
// column i at j (G + 1) + i), not the three row tables.
MESHSAL_WIDE_CLONES
void test_one_cell_faces(std::size_t n, const int* __restrict cov, const int* __restrict v0,
                         const int* __restrict v1, const int* __restrict v2, const std::uint32_t* __restrict code,
                         const float* __restrict pu, const float* __restrict pv, const float* __restrict ph,
                         const int* __restrict cell_lut, int G, int nc, float tol, int* __restrict cell,
                         float* __restrict t, std::uint32_t* __restrict multi) {
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const int f = cov[k], a = v0[f], b = v1[f], c = v2[f];
    int i0, i1, j0, j1;
    face_box(code[a], code[b], code[c], i0, i1, j0, j1);
    const std::uint32_t one = (i0 == i1 ? 1u : 0u) & (j0 == j1 ? 1u : 0u);
    const int cn = cell_lut[j0 * (G + 1) + i0];  // -1: not a disk cell (row and column G: none)
    const float x0 = pu[a], x1 = pu[b], x2 = pu[c], y0 = pv[a], y1 = pv[b], y2 = pv[c];
    const float qx = static_cast<float>(i0), qy = static_cast<float>(j0);
    const float area2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    const float inv_area2 = 1.0f / area2;
    const float w0 = ((x1 - qx) * (y2 - qy) - (x2 - qx) * (y1 - qy)) * inv_area2;
    const float w1 = ((x2 - qx) * (y0 - qy) - (x0 - qx) * (y2 - qy)) * inv_area2;
    const float w2 = 1.0f - w0 - w1;
    t[k] = w0 * ph[a] + w1 * ph[b] + w2 * ph[c];
    const std::uint32_t hit = (std::abs(area2) > 1e-10f ? 1u : 0u) & (w0 < -tol ? 0u : 1u) &
                              (w1 < -tol ? 0u : 1u) & (w2 < -tol ? 0u : 1u);
    cell[k] = (one & hit) != 0 && cn >= 0 ? cn : nc;
    multi[k] = one ^ 1u;
  }
}

// cls[k]: the size class of face list[k], a face covering more than one cell centre (arrays as
// for test_one_cell_faces): 0, 1, 2 when its cells span at most 2, 3, 4 columns and as many rows,
// 3 when more.
MESHSAL_WIDE_CLONES
void face_classes(std::size_t n, const int* __restrict list, const int* __restrict v0, const int* __restrict v1,
                  const int* __restrict v2, const std::uint32_t* __restrict code, std::uint32_t* __restrict cls) {
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const int f = list[k];
    int i0, i1, j0, j1;
    face_box(code[v0[f]], code[v1[f]], code[v2[f]], i0, i1, j0, j1);
    const int span = std::max(i1 - i0, j1 - j0) + 1;  // >= 2 here
    cls[k] = static_cast<std::uint32_t>(std::min(std::max(span, 2), 5) - 2);
  }
}

// The faces list[0..n) (small faces whose cells span at most N columns and N rows, as
// face_classes sorted them; arrays as for test_one_cell_faces): slot s = dj N + di of face k, cell[s n + k] and t[s n + k], is the cell
// at row j0 + dj and column ilo + di (ilo: the row's first column in both the box and the disk)
// and the height there; cell nc when that cell is outside the box or the disk, when the face is
// seen edge-on, or when the cell's line misses it. The arithmetic of Workspace::rasterise:
// barycentric coordinates at the row's first cell, then stepped along it by additions. Rows beyond
// G - 1 read the tables' empty sentinel row G.
template <int N>
__attribute__((always_inline)) inline void test_small_faces_n(
    std::size_t n, const int* __restrict list, const int* __restrict v0, const int* __restrict v1,
    const int* __restrict v2, const std::uint32_t* __restrict code, const float* __restrict pu,
    const float* __restrict pv, const float* __restrict ph, const int* __restrict row_first,
    const int* __restrict row_last, const int* __restrict row_cell, int G, int nc, float tol,
    int* __restrict cell, float* __restrict t) {
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const int f = list[k], a = v0[f], b = v1[f], c = v2[f];
    int i0, i1, j0, j1;
    face_box(code[a], code[b], code[c], i0, i1, j0, j1);
    const float x0 = pu[a], x1 = pu[b], x2 = pu[c], y0 = pv[a], y1 = pv[b], y2 = pv[c];
    const float h0 = ph[a], h1 = ph[b], h2 = ph[c];
    const float area2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    const std::uint32_t ok = std::abs(area2) > 1e-10f ? 1u : 0u;
    const float inv_area2 = 1.0f / area2;
    const float dw0 = (y1 - y2) * inv_area2, dw1 = (y2 - y0) * inv_area2;
#pragma GCC unroll 4
    for (int dj = 0; dj < N; ++dj) {
      const int j = j0 + dj, jt = j < G ? j : G;
      const int ilo = std::max(i0, row_first[jt]), ihi = std::min(i1, row_last[jt]);
      const std::uint32_t row = ok & (j <= j1 ? 1u : 0u);
      const float qy = static_cast<float>(j), qx = static_cast<float>(ilo);
      float w0 = ((x1 - qx) * (y2 - qy) - (x2 - qx) * (y1 - qy)) * inv_area2;
      float w1 = ((x2 - qx) * (y0 - qy) - (x0 - qx) * (y2 - qy)) * inv_area2;
      const int first = row_cell[jt] + (ilo - row_first[jt]);
#pragma GCC unroll 4
      for (int di = 0; di < N; ++di) {
        const float w2 = 1.0f - w0 - w1;
        const std::uint32_t hit = row & (ilo + di <= ihi ? 1u : 0u) & (w0 < -tol ? 0u : 1u) &
                                  (w1 < -tol ? 0u : 1u) & (w2 < -tol ? 0u : 1u);
        const std::size_t at = static_cast<std::size_t>(dj * N + di) * n + k;
        t[at] = w0 * h0 + w1 * h1 + w2 * h2;
        cell[at] = hit != 0 ? first + di : nc;
        w0 = w0 + dw0, w1 = w1 + dw1;
      }
    }
  }
}

#define MESHSAL_SMALL_FACES(NAME, N)                                                                             \
  MESHSAL_WIDE_CLONES                                                                                           \
  void NAME(std::size_t n, const int* __restrict list, const int* __restrict v0, const int* __restrict v1,     \
            const int* __restrict v2, const std::uint32_t* __restrict code, const float* __restrict pu,        \
            const float* __restrict pv, const float* __restrict ph, const int* __restrict row_first,           \
            const int* __restrict row_last, const int* __restrict row_cell, int G, int nc, float tol,          \
            int* __restrict cell, float* __restrict t) {                                                        \
    test_small_faces_n<N>(n, list, v0, v1, v2, code, pu, pv, ph, row_first, row_last, row_cell, G, nc, tol,    \
                          cell, t);                                                                             \
  }
MESHSAL_SMALL_FACES(test_faces_2x2, 2)
MESHSAL_SMALL_FACES(test_faces_3x3, 3)
MESHSAL_SMALL_FACES(test_faces_4x4, 4)
#undef MESHSAL_SMALL_FACES

// One face's cells in rows jb .. min(jb + 7, j1), a lane a row (the face's cells span columns
// i0..i1 and rows up to j1; x, y its corners' projections, inv_area2 and dw0, dw1 as in
// Workspace::rasterise): slot di * 8 + r of cell and t is the cell of row jb + r at column ilo + di
// (ilo: the row's first column in both the box and the disk) and its height when the cell's line
// meets the face, cell nc when not, for di < i1 - i0 + 1. The arithmetic of rasterise: barycentric
// coordinates at the row's first cell, then stepped by an addition a column.
MESHSAL_WIDE_CLONES
void face_rows(int i0, int i1, int jb, int j1, const int* __restrict row_first, const int* __restrict row_last,
               const int* __restrict row_cell, int G, float x0, float x1, float x2, float y0, float y1, float y2,
               float inv_area2, float dw0, float dw1, float h0, float h1, float h2, float tol, int nc,
               int* __restrict cell, float* __restrict t) {
  constexpr int L = 8;
  alignas(32) int count[L], first[L];
  alignas(32) float w0[L], w1[L];
#pragma omp simd
  for (int r = 0; r < L; ++r) {
    const int j = jb + r, jt = j < G ? j : G;  // row G: the tables' empty sentinel
    const int ilo = std::max(i0, row_first[jt]), ihi = std::min(i1, row_last[jt]);
    const float qy = static_cast<float>(j), qx = static_cast<float>(ilo);
    w0[r] = ((x1 - qx) * (y2 - qy) - (x2 - qx) * (y1 - qy)) * inv_area2;
    w1[r] = ((x2 - qx) * (y0 - qy) - (x0 - qx) * (y2 - qy)) * inv_area2;
    count[r] = j <= j1 ? ihi - ilo + 1 : 0;
    first[r] = row_cell[jt] + (ilo - row_first[jt]);
  }
  const int width = i1 - i0 + 1;
  for (int di = 0; di < width; ++di) {
#pragma omp simd
    for (int r = 0; r < L; ++r) {
      const float a = w0[r], b = w1[r];
      const float w2 = 1.0f - a - b;
      const std::uint32_t hit = (di < count[r] ? 1u : 0u) & (a < -tol ? 0u : 1u) & (b < -tol ? 0u : 1u) &
                                (w2 < -tol ? 0u : 1u);
      t[di * L + r] = a * h0 + b * h1 + w2 * h2;
      cell[di * L + r] = hit != 0 ? first[r] + di : nc;
      w0[r] = a + dw0, w1[r] = b + dw1;
    }
  }
}

// The moments: res = w h for the column-major rows x cols weights w, summed as Eigen's
// column-major matrix-vector product sums without FMA (so the results are its bits): columns in
// blocks (16 when there are 128 or more columns and the rows take < 32000 bytes), each block's
// products summed in column order from zero, then added to the result. Vectorised across rows.
// moments_block: the columns of a block (both sums below use it, so that they add alike).
inline int moments_block(int rows, int cols) {
  return cols < 128 ? cols : (rows * static_cast<int>(sizeof(double)) < 32000 ? 16 : 4);
}

MESHSAL_WIDE_CLONES
void moments_product(int rows, int cols, const double* __restrict w, const double* __restrict h,
                     double* __restrict acc, double* __restrict res) {
  const int block = moments_block(rows, cols);
  for (int i = 0; i < rows; ++i) res[i] = 0.0;
  for (int j0 = 0; j0 < cols; j0 += block) {
    const int j1 = std::min(j0 + block, cols);
    for (int i = 0; i < rows; ++i) acc[i] = 0.0;
    for (int j = j0; j < j1; ++j) {
      const double* __restrict col = w + static_cast<std::size_t>(j) * rows;
      const double hj = h[j];
#pragma omp simd
      for (int i = 0; i < rows; ++i) acc[i] = col[i] * hj + acc[i];
    }
#pragma omp simd
    for (int i = 0; i < rows; ++i) res[i] += acc[i];
  }
}

// moments_product's sums with the accumulators in registers, for rows <= 8 K: w column-major with
// a stride of 8 K rows (rows..8 K - 1 zero), res gets 8 K values. Each lane does what the loop above
// does for its row (the same products and sums, in the same order, each rounded: no FMA), so the
// first `rows` values are its bits. Written with Double8 (simd.h) so that the K sums of a block
// stay in registers (the loop above loads and stores them for every column).
// (always_inline: compiled apart, it would be the baseline code in every clone, and slower.)
template <int K>
__attribute__((always_inline)) inline void moments_product_regs(int rows, int cols, const double* __restrict w,
                                                                const double* __restrict h, double* __restrict res) {
  using detail::Double8;
  const int block = moments_block(rows, cols);
  Double8 total[K];
  for (int k = 0; k < K; ++k) total[k] = Double8{};
  for (int j0 = 0; j0 < cols; j0 += block) {
    const int j1 = std::min(j0 + block, cols);
    Double8 acc[K];
    for (int k = 0; k < K; ++k) acc[k] = Double8{};
    for (int j = j0; j < j1; ++j) {
      const double* __restrict col = w + static_cast<std::size_t>(j) * (8 * K);
      const double hj = h[j];
      for (int k = 0; k < K; ++k) {
        Double8 c;
        std::memcpy(&c, col + 8 * k, sizeof c);
        acc[k] = c * hj + acc[k];
      }
    }
    for (int k = 0; k < K; ++k) total[k] += acc[k];
  }
  std::memcpy(res, total, sizeof total);
}

#define MESHSAL_MOMENTS_REGS(K)                                                                   \
  MESHSAL_WIDE_CLONES                                                                             \
  void moments_product_##K(int rows, int cols, const double* __restrict w, const double* __restrict h, \
                           double* __restrict res) {                                              \
    moments_product_regs<K>(rows, cols, w, h, res);                                               \
  }
// the K of orders 0-2 (1), 3 (2), 4-5 (3), 6 (4), 7 (5), 8 (7: the default's 50 rows), 9 (8)
MESHSAL_MOMENTS_REGS(1)
MESHSAL_MOMENTS_REGS(2)
MESHSAL_MOMENTS_REGS(3)
MESHSAL_MOMENTS_REGS(4)
MESHSAL_MOMENTS_REGS(5)
MESHSAL_MOMENTS_REGS(7)
MESHSAL_MOMENTS_REGS(8)
#undef MESHSAL_MOMENTS_REGS

// The run's radius R in mesh units: `radius` times the mesh scale, or `absolute_radius`; halved
// for RadiusReading::Side (the square's half side). Throws InputError when the mesh has no extent.
double radius_of(const Mesh& mesh, const DescribeOptions& opt) {
  const double scale = mesh_scale(mesh);
  double r = opt.absolute_radius > 0 ? opt.absolute_radius : opt.radius * scale;
  if (opt.reading == RadiusReading::Side) r *= 0.5;  // the square's half side
  if (!(r > 0) || !std::isfinite(r))
    throw InputError("describe: the mesh has no extent (all vertices coincide)");
  return r;
}

// The grid's tables, the same for every vertex: the moments' weights (real parts in rows
// 0..nm-1, imaginary parts below: moments = weights · heights, column-major for
// moments_product); the disk's cells row by row (row j uses columns row_first[j]..row_last[j],
// numbered from row_cell[j]: cells are numbered row-major, as in the basis; row G is an empty
// sentinel); and cell_lut, row j column i at j (G + 1) + i: its disk cell, or -1.
struct Tables {
  int G = 0, nc = 0, nm = 0;
  // the weights, column-major, each column padded with zeros to 8 K rows, K = ceil(2 nm / 8), for
  // moments_product_regs when it is stamped for that K; else K = 0 and columns of 2 nm rows
  // (moments_product)
  int K = 0;
  std::vector<double> weights;
  std::vector<int> row_first, row_last, row_cell, cell_lut;
};

Tables make_tables(int grid, int order) {
  const ZernikeBasis basis = zernike_basis(grid, order);
  Tables t;
  const int nc = basis.n_cells(), nm = basis.n_moments(), G = grid;
  t.G = G, t.nc = nc, t.nm = nm;
  const int k = (2 * nm + 7) / 8;  // 6 is no order's (MESHSAL_MOMENTS_REGS): the plain loop then
  t.K = 2 * nm <= 64 && k != 6 ? k : 0;
  const std::size_t column = t.K > 0 ? 8 * static_cast<std::size_t>(t.K) : 2 * static_cast<std::size_t>(nm);
  t.weights.assign(column * nc, 0.0);
  for (int m = 0; m < nm; ++m)
    for (int c = 0; c < nc; ++c) {
      const std::complex<double> w = basis.weight[static_cast<std::size_t>(m) * nc + c];
      t.weights[c * column + m] = w.real();
      t.weights[c * column + nm + m] = w.imag();
    }
  t.row_first.assign(G + 1, G), t.row_last.assign(G + 1, -1), t.row_cell.assign(G + 1, 0);
  for (int c = nc - 1; c >= 0; --c) {
    const int j = basis.cell_index[c] / G, i = basis.cell_index[c] % G;
    t.row_first[j] = std::min(t.row_first[j], i), t.row_last[j] = std::max(t.row_last[j], i);
    t.row_cell[j] = c;
  }
  t.cell_lut.assign(static_cast<std::size_t>(G + 1) * (G + 1), -1);
  for (int c = 0; c < nc; ++c)
    t.cell_lut[static_cast<std::size_t>(basis.cell_index[c] / G) * (G + 1) + basis.cell_index[c] % G] = c;
  return t;
}

// The faces (mesh numbering, ascending) with an edge longer than R: with include_large_faces,
// they are gathered from a BVH and tested by their distance to the vertex.
std::vector<int> large_faces(const std::vector<Vec3>& pts, const std::vector<int>& tris, double r) {
  std::vector<int> large;
  const double r2 = r * r;
  for (std::size_t f = 0; f < tris.size() / 3; ++f) {
    const Vec3 &a = pts[tris[3 * f]], &b = pts[tris[3 * f + 1]], &c = pts[tris[3 * f + 2]];
    if ((a - b).sqrnorm() > r2 || (b - c).sqrnorm() > r2 || (c - a).sqrnorm() > r2)
      large.push_back(static_cast<int>(f));
  }
  return large;
}

// The mesh renumbered in the point grid's order, for the gathering, which walks vertices and
// faces by neighbourhood, to read memory in order: vertex k is order[k]; faces are numbered in the
// order they are first met from their vertices (faces without a vertex last). Each vertex keeps
// its faces in the same order, so the gathering yields the same local arrays, in the same order,
// as with the mesh's numbering. The same numbers for any thread count.
struct GridMesh {
  std::vector<int> rank;             // mesh vertex -> its number here
  std::vector<int> face_rank;        // mesh face -> its number here (kept for the large faces only)
  const Vec3* pts = nullptr;         // the vertices' positions (the point grid's sorted points)
  std::vector<int> tris;             // 3 vertices a face
  std::vector<int> vf_start, vf;     // vertex k's faces: vf[vf_start[k] .. vf_start[k + 1])
  std::vector<unsigned char> large;  // 1 for the faces of large_faces
};

// Without large faces, the mesh-order triangles serve nothing after this: `tris` is emptied once
// its faces are renumbered, before the last array is made, and face_rank is not kept (the peak of
// memory when the fusion's coarse descriptors are made beside describe, docs/cli.md).
GridMesh grid_mesh(std::size_t nv, std::vector<int>& tris, const detail::PointGrid& grid,
                   const std::vector<int>& large) {
  const std::vector<int>& order = grid.order();
  const std::size_t nf = tris.size() / 3;
  std::vector<int> vf_start(nv + 1, 0), vf;  // the mesh's vertex -> faces lists, faces ascending
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++vf_start[tris[3 * f + k] + 1];
  for (std::size_t i = 0; i < nv; ++i) vf_start[i + 1] += vf_start[i];
  vf.resize(vf_start[nv]);
  {
    std::vector<int> fill(vf_start.begin(), vf_start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) vf[fill[tris[3 * f + k]]++] = static_cast<int>(f);
  }
  GridMesh g;
  g.rank.resize(nv), g.face_rank.assign(nf, -1), g.tris.resize(3 * nf), g.vf_start.assign(nv + 1, 0);
  g.pts = grid.sorted_points().data();
  std::vector<int>&rank = g.rank, &face_rank = g.face_rank;
  // In parallel: a face is first met from its corner of least rank, in that vertex's list, so
  // it is numbered after the faces that vertex meets first, and after all faces of the vertices
  // before it: the numbers of the sequential walk.
  const std::ptrdiff_t n_v = static_cast<std::ptrdiff_t>(nv), n_f = static_cast<std::ptrdiff_t>(nf);
  std::vector<int> first(nf), start(nv + 1, 0);
  auto met_before = [&](int u, int j) {  // face vf[j] is in u's list before j (a repeated corner)
    for (int i = vf_start[u]; i < j; ++i)
      if (vf[i] == vf[j]) return true;
    return false;
  };
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t k = 0; k < n_v; ++k) rank[order[k]] = static_cast<int>(k);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t f = 0; f < n_f; ++f)
    first[f] = std::min({rank[tris[3 * f]], rank[tris[3 * f + 1]], rank[tris[3 * f + 2]]});
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t k = 0; k < n_v; ++k) {
    const int u = order[k];
    int own = 0;
    for (int j = vf_start[u]; j < vf_start[u + 1]; ++j) own += first[vf[j]] == k && !met_before(u, j);
    start[k + 1] = own;
    g.vf_start[k + 1] = vf_start[u + 1] - vf_start[u];
  }
  for (std::size_t k = 0; k < nv; ++k) start[k + 1] += start[k], g.vf_start[k + 1] += g.vf_start[k];
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t k = 0; k < n_v; ++k) {
    const int u = order[k];
    int next = start[k];
    for (int j = vf_start[u]; j < vf_start[u + 1]; ++j)
      if (first[vf[j]] == k && face_rank[vf[j]] < 0) face_rank[vf[j]] = next++;
  }
  int next = start[nv];
  for (std::size_t f = 0; f < nf; ++f)  // faces without a vertex cannot be met; keep them apart
    if (face_rank[f] < 0) face_rank[f] = next++;
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t f = 0; f < n_f; ++f)
    for (int a = 0; a < 3; ++a) g.tris[3 * face_rank[f] + a] = rank[tris[3 * f + a]];
  std::vector<int>().swap(first);
  if (large.empty()) std::vector<int>().swap(tris);
  g.vf.resize(vf.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t k = 0; k < n_v; ++k) {
    const int u = order[k];
    for (int j = vf_start[u]; j < vf_start[u + 1]; ++j) g.vf[g.vf_start[k] + (j - vf_start[u])] = face_rank[vf[j]];
  }
  // Large faces are gathered from the BVH only, and tested by their distance to the vertex. Found
  // through a nearby vertex they would land among the small faces, whose test is "a corner within
  // R", and which faces a vertex sees would depend on how the (axis-aligned) grouping by grid cell
  // cut the mesh: on the bundled bunny 6 % of the descriptors changed under a rotation.
  g.large.assign(nf, 0);
  for (int f : large) g.large[face_rank[f]] = 1;
  if (large.empty()) std::vector<int>().swap(g.face_rank);  // read for the large faces only
  return g;
}

// What every vertex reads, shared by the threads and not changed by them.
struct Shared {
  const Mesh& mesh;
  const std::vector<Vec3>& pts;      // by mesh vertex: for the large faces (else emptied)
  const std::vector<int>& tris;      // by mesh face: for the large faces (else emptied)
  const std::vector<Vec3>& normals;  // by mesh vertex (zero: no usable normal)
  const detail::PointGrid& grid;     // cells of side R/4; its order() is GridMesh's
  const detail::TriangleBVH& bvh;    // the large faces, mesh numbering
  const GridMesh& g;
  const Tables& tab;
  double r, inv_r;
  float s;        // a cell's side in units of R
  double no_hit;  // the height of a cell whose line meets no face, in units of R
};

// Per-thread scratch and one grid cell's neighbourhood. Vertices are processed by grid cell (side
// R/4): its members share one gathering (gather), then each member in turn gets its frame, its
// heights and its moments, each step reading what the one before wrote. Stamps (one a gathering)
// mark the gathered vertices and faces. Every result depends only on the grid
// cell and the member, not on what the workspace did before: any thread count gives the same bits.
class Workspace {
 public:
  Workspace(const Shared& sh, std::size_t nv, std::size_t nf)
      : sh_(sh), vstamp_(nv, 0), fstamp_(nf, 0), local_(nv), best_abs_(sh.tab.nc + 1), height_(sh.tab.nc + 1),
        height_d_(sh.tab.nc), acc_(2 * sh.tab.nm), z_(std::max(2 * sh.tab.nm, 8 * sh.tab.K)) {}

  // A grid cell's members are GridMesh vertices begin..end-1, of which those `wanted` (by
  // mesh vertex; null: all) get a descriptor. Gathers the vertices within R + (the farthest wanted
  // member's distance) of the centre of the members' bounding box, or within R of the only wanted
  // member when it has a normal (the first n_near local vertices: only these can be within R of a
  // wanted member) and their small faces, as 3 local vertex ids each, in the order of the
  // vertices' face lists; then, with include_large_faces, the large faces within that reach
  // (local faces first_large.. , their corners appended to the local vertices); and the local
  // vertices' positions relative to the centre in units of R (float). Sizes the per-member
  // scratch. A smaller reach drops only what no wanted member can use and keeps the order of the
  // rest (the heights do not depend on the order of the faces either), so the descriptors are the
  // same bits.
  void gather(int begin, int end, const unsigned char* wanted);

  // Member m's frame (projection onto the grid in cell units, heights in units of R, see Frame):
  // the normal is the vertex's, or for an isolated or zero-area vertex the nearby surface's; the
  // x axis from tangent_axis. False when there is no normal at all (the member's descriptor is
  // that of an empty neighbourhood).
  bool frame(int m, Frame& fr);

  // Member m's height grid (best_abs_, height_ over the disk's cells; best_abs_ infinite for a cell
  // whose line meets no candidate face): the nearest hit along each cell centre's line, of two
  // equally near the one above, independent of face order. Without a frame, every cell is empty.
  void heights(int m, const Frame* fr);

  // The height grid (empty cells at no_hit) to the descriptor: the moduli of the nm moments.
  void moments(float* dst);

 private:
  void nearby_normal(const Vec3& c, const Frame& fr, Vec3& n, Vec3& fallback);
  // Does local large face f (>= first_large_) pass within R of the point c?
  bool large_within_r(std::size_t f, const Vec3& c) const {
    const int* t = &sh_.tris[3 * large_local_[f - first_large_]];
    return detail::point_triangle_distance2(c, sh_.pts[t[0]], sh_.pts[t[1]], sh_.pts[t[2]]) <= sh_.r * sh_.r;
  }
  std::size_t select(std::size_t& n_small);
  std::size_t one_cell_faces(std::size_t n_small, std::size_t n_cover, std::size_t& n_small_multi);
  std::size_t small_faces(std::size_t n_small_multi, std::size_t n_multi);
  void apply_hits(std::size_t m, const int* cell, const float* t);
  void rasterise(const Vec3& c, const int* list, std::size_t n);

  const Shared& sh_;
  // By GridMesh vertex (face): the stamp of the last gathering that met it, and its local id.
  // The stamps count this workspace's gatherings, 1 to 65 535, and start again (the marks
  // cleared) after the last: 16 bits, not 32, in two arrays as long as the mesh in every thread
  // (at 2.15 M vertices, 13 MB less a workspace; the fusion's coarse pass has its own beside).
  std::vector<std::uint16_t> vstamp_, fstamp_;
  std::vector<int> local_;
  std::uint16_t stamp_ = 0;
  // the neighbourhood
  Vec3 centre_;
  std::size_t n_near_ = 0, nl_ = 0, nlf_ = 0, first_large_ = 0;
  std::vector<int> local_vertices_, local_faces_;  // GridMesh ids; faces as 3 local ids each
  std::vector<int> large_local_;                   // the large faces' mesh ids (local first_large_..)
  std::vector<int> fresh_;                         // gather's scratch: the new faces met
  std::vector<float> lx_, ly_, lz_;
  std::vector<int> corner_id_[3];                  // the small faces' corners, corner by corner
  // a member's scratch
  std::vector<unsigned char> inball_;
  std::vector<float> pu_, pv_, ph_;
  std::vector<std::uint32_t> code_, face_flag_;
  std::vector<int> covering_, multi_, single_cell_, hit_list_;
  std::vector<float> single_t_;                    // the heights the one-cell faces give
  std::vector<int> slot_cell_, by_span_;  // small_faces, rasterise: the slots' cells, the faces by span
  std::vector<float> slot_t_;             // and the slots' heights
  std::vector<std::uint32_t> class_;
  std::vector<float> best_abs_, height_;           // the height grid, plus a scratch cell nc
  std::vector<double> height_d_, acc_;
  Eigen::VectorXd z_;
};

void Workspace::gather(int begin, int end, const unsigned char* wanted) {
  const GridMesh& g = sh_.g;
  if (stamp_ == 65535) {  // every mark is of an earlier gathering: clear them and count again
    std::fill(vstamp_.begin(), vstamp_.end(), std::uint16_t{0});
    std::fill(fstamp_.begin(), fstamp_.end(), std::uint16_t{0});
    stamp_ = 0;
  }
  const std::uint16_t stamp = ++stamp_;
  Vec3 lo = g.pts[begin], hi = lo;
  for (int k = begin; k < end; ++k) lo.minimize(g.pts[k]), hi.maximize(g.pts[k]);
  centre_ = 0.5 * (lo + hi);
  // far enough for every wanted member: R beyond the farthest one from the centre (plus 1e-6 R, so
  // that float rounding in the members' own "within R" tests cannot reach past the gathering)
  double farthest = 0;
  int n_wanted = 0, only_one = begin;
  for (int k = begin; k < end; ++k)
    if (!wanted || wanted[sh_.grid.order()[k]])
      farthest = std::max(farthest, (g.pts[k] - centre_).norm()), ++n_wanted, only_one = k;
  Vec3 around = centre_;
  double reach = sh_.r * (1 + 1e-6) + farthest;
  // One wanted member (sparse samples: the fusion's coarse scale on a big mesh, sharing) with a
  // normal: the ball around it, which holds every vertex and face that member can use, in the same
  // relative order (the grid walk's, and the BVH's); the heights do not depend on the order of the
  // faces. A member without a normal keeps the cell's ball: its nearby normal sums over them.
  if (n_wanted == 1 && sh_.normals[sh_.grid.order()[only_one]].sqrnorm() > 0)
    around = g.pts[only_one], reach = sh_.r * (1 + 1e-6);
  local_vertices_.clear();
  local_faces_.clear();
  large_local_.clear();
  auto local_of = [&](int u) {
    if (vstamp_[u] != stamp) {
      vstamp_[u] = stamp;
      local_[u] = static_cast<int>(local_vertices_.size());
      local_vertices_.push_back(u);
    }
    return local_[u];
  };
  sh_.grid.for_each_within(around, reach, [&](int u) { local_of(g.rank[u]); });
  const std::size_t n_near = local_vertices_.size();
  {  // their faces (in raw arrays sized for the most there can be: this loop is hot)
    const int* vf_start = g.vf_start.data();
    const int* vf = g.vf.data();
    const int* tris = g.tris.data();
    std::size_t most = 0;
    for (std::size_t k = 0; k < n_near; ++k)
      most += static_cast<std::size_t>(vf_start[local_vertices_[k] + 1] - vf_start[local_vertices_[k]]);
    local_vertices_.resize(n_near + 3 * most);
    local_faces_.resize(3 * most);
    int* __restrict lv = local_vertices_.data();
    int* __restrict lf = local_faces_.data();
    std::uint16_t* __restrict vstamp = vstamp_.data();
    std::uint16_t* __restrict fstamp = fstamp_.data();
    int* __restrict local = local_.data();
    const unsigned char* __restrict large_face = g.large.data();
    // first the new small faces in the order they are met (a face is met once from each of its
    // corners in the ball: written without a branch on "met before", which is as good as random),
    // then their corners
    fresh_.resize(most);
    int* __restrict fresh = fresh_.data();
    std::size_t n_fresh = 0;
    for (std::size_t k = 0; k < n_near; ++k) {
      const int u = lv[k];
      for (int j = vf_start[u]; j < vf_start[u + 1]; ++j) {
        const int f = vf[j];
        const int was = fstamp[f];
        const int is_new = static_cast<int>(was != stamp) & static_cast<int>(large_face[f] == 0);
        const int mask = -is_new;  // masks, so that the compiler keeps it free of branches
        fstamp[f] = static_cast<std::uint16_t>((stamp & mask) | (was & ~mask));
        fresh[n_fresh] = f;
        n_fresh += static_cast<std::size_t>(is_new);
      }
    }
    int n_lv = static_cast<int>(n_near);
    std::size_t n_lf = 0;
    for (std::size_t c = 0; c < n_fresh; ++c) {
      const int f = fresh[c];
      for (int a = 0; a < 3; ++a) {
        const int w = tris[3 * f + a];
        if (vstamp[w] != stamp) vstamp[w] = stamp, local[w] = n_lv, lv[n_lv++] = w;
        lf[n_lf++] = local[w];
      }
    }
    local_vertices_.resize(static_cast<std::size_t>(n_lv));
    local_faces_.resize(n_lf);
  }
  if (!sh_.bvh.empty())
    sh_.bvh.for_each_within(around, reach, [&](int f) {
      const int gf = g.face_rank[f];
      if (fstamp_[gf] == stamp) return;
      fstamp_[gf] = stamp;
      large_local_.push_back(f);
      for (int a = 0; a < 3; ++a) local_faces_.push_back(local_of(g.tris[3 * gf + a]));
    });
  const std::size_t nl = local_vertices_.size(), nlf = local_faces_.size() / 3;
  const std::size_t first_large = nlf - large_local_.size();
  n_near_ = n_near, nl_ = nl, nlf_ = nlf, first_large_ = first_large;
  lx_.resize(nl), ly_.resize(nl), lz_.resize(nl), inball_.resize(nl);
  for (std::size_t k = 0; k < nl; ++k) {
    const Vec3 d = (g.pts[local_vertices_[k]] - centre_) * sh_.inv_r;
    lx_[k] = static_cast<float>(d[0]), ly_[k] = static_cast<float>(d[1]), lz_[k] = static_cast<float>(d[2]);
  }
  covering_.resize(nlf), multi_.resize(nlf), single_cell_.resize(nlf);
  // the small faces' corner ids, corner by corner, for select_faces
  for (auto& a : corner_id_) a.resize(first_large);
  face_flag_.resize(first_large);
  for (std::size_t f = 0; f < first_large; ++f)
    for (int a = 0; a < 3; ++a) corner_id_[a][f] = local_faces_[3 * f + a];
  single_t_.resize(nlf);
  pu_.resize(nl), pv_.resize(nl), ph_.resize(nl), code_.resize(nl);
}

// n: the area-weighted normal of the candidate faces (those a member at c would test: a corner of
// a small face within R, or a large face passing within R), or left zero when that is zero.
// fallback: the tangential part of the direction to the candidates' lowest-indexed corner (mesh
// numbering), when there is one: it turns with the mesh (a fixed world axis would not, and the
// grid's cells would fall elsewhere on a rotated copy).
void Workspace::nearby_normal(const Vec3& c, const Frame& fr, Vec3& n, Vec3& fallback) {
  const std::size_t nl = nl_, nlf = nlf_, first_large = first_large_;
  const float cx = fr.cx, cy = fr.cy, cz = fr.cz;
  const float* lx = lx_.data();
  const float* ly = ly_.data();
  const float* lz = lz_.data();
  unsigned char* inball = inball_.data();
#pragma omp simd
  for (std::size_t k = 0; k < nl; ++k) {
    const float dx = lx[k] - cx, dy = ly[k] - cy, dz = lz[k] - cz;
    inball[k] = dx * dx + dy * dy + dz * dz <= 1.0f;
  }
  for (std::size_t k = n_near_; k < nl; ++k) inball[k] = 0;  // beyond the reach: never
  const std::vector<int>& order = sh_.grid.order();
  int fallback_vertex = std::numeric_limits<int>::max();
  Vec3 sum(0, 0, 0);
  for (std::size_t f = 0; f < nlf; ++f) {
    const int* t = &local_faces_[3 * f];
    if (f >= first_large ? large_within_r(f, c) : (inball[t[0]] | inball[t[1]] | inball[t[2]]) != 0) {
      const Vec3 p0(lx[t[0]], ly[t[0]], lz[t[0]]), p1(lx[t[1]], ly[t[1]], lz[t[1]]), p2(lx[t[2]], ly[t[2]], lz[t[2]]);
      sum += OpenMesh::cross(p1 - p0, p2 - p0);
      for (int a = 0; a < 3; ++a)  // the candidates' lowest-indexed corner sets the axis
        fallback_vertex = std::min(fallback_vertex, order[local_vertices_[static_cast<std::size_t>(t[a])]]);
    }
  }
  if (sum.norm() > 0) n = sum.normalized();
  if (n.sqrnorm() > 0 && fallback_vertex != std::numeric_limits<int>::max()) {
    const Vec3& pf = sh_.g.pts[sh_.g.rank[fallback_vertex]];  // the mesh's point of that vertex
    Vec3 d = pf - c;
    d -= OpenMesh::dot(d, n) * n;
    if (d.norm() > 1e-12 * (pf - c).norm() && d.norm() > 0) fallback = d.normalized();
  }
}

bool Workspace::frame(int m, Frame& fr) {
  const int vi = sh_.grid.order()[m];
  const Vec3 c = sh_.g.pts[m];
  const Vec3 cl = (c - centre_) * sh_.inv_r;
  fr.cx = static_cast<float>(cl[0]), fr.cy = static_cast<float>(cl[1]), fr.cz = static_cast<float>(cl[2]);
  fr.G = sh_.tab.G;
  Vec3 n = sh_.normals[vi];
  Vec3 fallback(0, 0, 0);
  if (n.sqrnorm() == 0) nearby_normal(c, fr, n, fallback);  // isolated or zero-area fan
  if (!(n.sqrnorm() > 0)) return false;
  const Vec3 xa = tangent_axis(sh_.mesh, Mesh::VertexHandle(vi), n, fallback), ya = OpenMesh::cross(n, xa);
  // projections in cell units (cell i's centre at u = i) and heights in units of R
  const float s = sh_.s;
  fr.xs0 = float(xa[0] / s), fr.xs1 = float(xa[1] / s), fr.xs2 = float(xa[2] / s);
  fr.ys0 = float(ya[0] / s), fr.ys1 = float(ya[1] / s), fr.ys2 = float(ya[2] / s);
  fr.ns0 = float(n[0]), fr.ns1 = float(n[1]), fr.ns2 = float(n[2]);
  const float u0 = 1.0f / s - 0.5f;
  fr.u_off = u0 - (fr.cx * fr.xs0 + fr.cy * fr.xs1 + fr.cz * fr.xs2);
  fr.v_off = u0 - (fr.cx * fr.ys0 + fr.cy * fr.ys1 + fr.cz * fr.ys2);
  return true;
}

// The covering faces, local ids in covering_[0..n_cover): first (0..n_small) the small faces
// whose projected bounding box contains a cell centre, with a corner within R (select_faces, in
// face order), then every large face. Gathered without a branch a face.
std::size_t Workspace::select(std::size_t& n_small) {
  const std::size_t first_large = first_large_, nlf = nlf_;
  select_faces(first_large, corner_id_[0].data(), corner_id_[1].data(), corner_id_[2].data(), code_.data(),
               face_flag_.data());
  int* cov = covering_.data();
  std::size_t n_cover = detail::compact(first_large, face_flag_.data(), 0u, nullptr, cov);
  n_small = n_cover;
  for (std::size_t f = first_large; f < nlf; ++f) cov[n_cover++] = static_cast<int>(f);
  return n_cover;
}

// Most covering faces (all but a few at a million vertices) cover one cell centre: they are tested
// together, vectorised (test_one_cell_faces), and their hits update the height grid in face
// order. Returns n_multi, the faces left for rasterise in multi_[0..n_multi): the small faces that
// cover more than one cell centre, in order, then the large ones.
std::size_t Workspace::one_cell_faces(std::size_t n_small, std::size_t n_cover, std::size_t& n_small_multi) {
  const Tables& tab = sh_.tab;
  const int nc = tab.nc;
  const float tol = 1e-6f;  // in cell units: scale independent
  int* __restrict scell = single_cell_.data();
  float* __restrict st = single_t_.data();
  std::uint32_t* __restrict smulti = face_flag_.data();  // the flags are used up: reused
  test_one_cell_faces(n_small, covering_.data(), corner_id_[0].data(), corner_id_[1].data(), corner_id_[2].data(),
                      code_.data(), pu_.data(), pv_.data(), ph_.data(), tab.cell_lut.data(), tab.G, nc, tol, scell,
                      st, smulti);
  apply_hits(n_small, scell, st);
  int* mul = multi_.data();
  std::size_t n_multi = detail::compact(n_small, smulti, 0u, covering_.data(), mul);
  n_small_multi = n_multi;
  for (std::size_t k = n_small; k < n_cover; ++k) mul[n_multi++] = covering_[k];
  return n_multi;
}

// The hits cell[0..m) (cell nc: none) at heights t into the height grid. The nearest hit wins, of
// two equally near the one above: the result does not depend on the order of the hits.
void Workspace::apply_hits(std::size_t m, const int* cell, const float* t) {
  const int nc = sh_.tab.nc;
  float* __restrict best_abs = best_abs_.data();
  float* __restrict height = height_.data();
  if (hit_list_.size() < m) hit_list_.resize(m);
  int* __restrict hits = hit_list_.data();
  // the hits first (about half): updating the scratch cell for the others would chain every
  // iteration to the last through memory
  const std::size_t n_hit = detail::compact(m, reinterpret_cast<const std::uint32_t*>(cell),
                                            static_cast<std::uint32_t>(nc), nullptr, hits);
  for (std::size_t e = 0; e < n_hit; ++e) {
    const int k = hits[e], cl = cell[k];
    const float t_hit = t[k], abs_t = std::abs(t_hit);
    const float b = best_abs[cl], h = height[cl];
    const bool better = (abs_t < b) | ((abs_t == b) & (t_hit > h));
    best_abs[cl] = better ? abs_t : b;
    height[cl] = better ? t_hit : h;
  }
}

// The small faces multi_[0..n_small_multi) (each covering more than one cell centre), sorted by
// size class (face_classes, a counting sort into by_span_): those within 2 x 2, 3 x 3 and 4 x 4
// cells are tested together (test_faces_2x2 ..) and their hits put in the grid. The faces left
// for rasterise are by_span_[rest..n_multi): the small ones that span more, then the large ones
// (multi_[n_small_multi..n_multi)); returns rest. The grid does not depend on the order in which
// the faces are tested.
std::size_t Workspace::small_faces(std::size_t n_small_multi, std::size_t n_multi) {
  const Tables& tab = sh_.tab;
  const float tol = 1e-6f;  // in cell units: scale independent
  const std::size_t n = n_small_multi;
  if (class_.size() < n) class_.resize(n);
  if (by_span_.size() < n_multi) by_span_.resize(n_multi);
  face_classes(n, multi_.data(), corner_id_[0].data(), corner_id_[1].data(), corner_id_[2].data(), code_.data(),
               class_.data());
  std::size_t end[4] = {0, 0, 0, 0};  // class c's faces: by_span_[end[c - 1]..end[c])
  for (std::size_t k = 0; k < n; ++k) ++end[class_[k]];
  for (int c = 1; c < 4; ++c) end[c] += end[c - 1];
  std::size_t fill[4] = {0, end[0], end[1], end[2]};
  for (std::size_t k = 0; k < n; ++k) by_span_[fill[class_[k]]++] = multi_[k];
  if (slot_cell_.size() < 16 * n) slot_cell_.resize(16 * n), slot_t_.resize(16 * n);
  using Kernel = void (*)(std::size_t, const int*, const int*, const int*, const int*, const std::uint32_t*,
                          const float*, const float*, const float*, const int*, const int*, const int*, int, int,
                          float, int*, float*);
  const Kernel kernel[3] = {test_faces_2x2, test_faces_3x3, test_faces_4x4};
  std::size_t from = 0;
  for (int c = 0; c < 3; ++c) {
    const std::size_t m = end[c] - from;
    kernel[c](m, by_span_.data() + from, corner_id_[0].data(), corner_id_[1].data(), corner_id_[2].data(),
              code_.data(), pu_.data(), pv_.data(), ph_.data(), tab.row_first.data(), tab.row_last.data(),
              tab.row_cell.data(), tab.G, tab.nc, tol, slot_cell_.data(), slot_t_.data());
    apply_hits(static_cast<std::size_t>((c + 2) * (c + 2)) * m, slot_cell_.data(), slot_t_.data());
    from = end[c];
  }
  for (std::size_t k = n; k < n_multi; ++k) by_span_[k] = multi_[k];  // then the large ones
  return end[2];
}

// The faces list[0..n) (the small ones spanning more than 4 x 4 cells, then the large ones)
// into the height grid, face by face, eight rows at a time (face_rows): each cell whose centre
// lies in the face's projected bounding box and whose line meets the face (a large face: only
// when it passes within R of the member at c). The arithmetic of test_one_cell_faces.
void Workspace::rasterise(const Vec3& c, const int* list, std::size_t n) {
  const Tables& tab = sh_.tab;
  const int nc = tab.nc, G = tab.G;
  const std::size_t first_large = first_large_;
  const int* row_first = tab.row_first.data();
  const int* row_last = tab.row_last.data();
  const int* row_cell = tab.row_cell.data();
  const float* pu = pu_.data();
  const float* pv = pv_.data();
  const float* ph = ph_.data();
  const float tol = 1e-6f;  // in cell units: scale independent
  const std::uint32_t* __restrict cd = code_.data();
  std::size_t used = 0;  // slots of slot_cell_, slot_t_ written, put in the grid at the end
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t f = static_cast<std::size_t>(list[k]);
    const int* t = &local_faces_[3 * f];
    int i0, i1, j0, j1;
    face_box(cd[t[0]], cd[t[1]], cd[t[2]], i0, i1, j0, j1);
    if (i0 > i1 || j0 > j1) continue;  // (only a large face can have no cell)
    if (f >= first_large && !large_within_r(f, c)) continue;
    const float x0 = pu[t[0]], x1 = pu[t[1]], x2 = pu[t[2]];
    const float y0 = pv[t[0]], y1 = pv[t[1]], y2 = pv[t[2]];
    const float area2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if (!(std::abs(area2) > 1e-10f)) continue;  // seen edge-on: no line crosses it
    // barycentric coordinates are affine in the cell centre: computed at each row's first cell,
    // then stepped along the row
    const float inv_area2 = 1.0f / area2;
    const float dw0 = (y1 - y2) * inv_area2, dw1 = (y2 - y0) * inv_area2;
    const std::size_t slots = static_cast<std::size_t>(8 * (i1 - i0 + 1));
    for (int jb = j0; jb <= j1; jb += 8) {  // 8 rows at a time
      if (slot_cell_.size() < used + slots) slot_cell_.resize(2 * (used + slots)), slot_t_.resize(2 * (used + slots));
      face_rows(i0, i1, jb, j1, row_first, row_last, row_cell, G, x0, x1, x2, y0, y1, y2, inv_area2, dw0, dw1,
                ph[t[0]], ph[t[1]], ph[t[2]], tol, nc, slot_cell_.data() + used, slot_t_.data() + used);
      used += slots;
    }
  }
  apply_hits(used, slot_cell_.data(), slot_t_.data());
}

void Workspace::heights(int m, const Frame* fr) {
  std::fill(best_abs_.begin(), best_abs_.end(), std::numeric_limits<float>::infinity());
  if (!fr) return;
  // first pass, vectorised, over the local vertices (about half as many as faces): the
  // projection (u, v) and height h of each, and a code for the face tests
  project_vertices(nl_, n_near_, lx_.data(), ly_.data(), lz_.data(), *fr, pu_.data(), pv_.data(), ph_.data(),
                   code_.data());
  std::size_t n_small = 0;
  const std::size_t n_cover = select(n_small);
  std::size_t n_small_multi = 0;
  const std::size_t n_multi = one_cell_faces(n_small, n_cover, n_small_multi);
  const std::size_t rest = small_faces(n_small_multi, n_multi);
  rasterise(sh_.g.pts[m], by_span_.data() + rest, n_multi - rest);
}

void Workspace::moments(float* dst) {
  const int nc = sh_.tab.nc, nm = sh_.tab.nm;
  for (int cell = 0; cell < nc; ++cell)
    height_d_[cell] = best_abs_[cell] == std::numeric_limits<float>::infinity() ? sh_.no_hit
                                                                                : static_cast<double>(height_[cell]);
  const double *w = sh_.tab.weights.data(), *h = height_d_.data();
  double* z = z_.data();
  switch (sh_.tab.K) {
    case 1: moments_product_1(2 * nm, nc, w, h, z); break;
    case 2: moments_product_2(2 * nm, nc, w, h, z); break;
    case 3: moments_product_3(2 * nm, nc, w, h, z); break;
    case 4: moments_product_4(2 * nm, nc, w, h, z); break;
    case 5: moments_product_5(2 * nm, nc, w, h, z); break;
    case 7: moments_product_7(2 * nm, nc, w, h, z); break;
    case 8: moments_product_8(2 * nm, nc, w, h, z); break;
    default: moments_product(2 * nm, nc, w, h, acc_.data(), z);
  }
  for (int m = 0; m < nm; ++m) dst[m] = static_cast<float>(std::hypot(z_[m], z_[nm + m]));
}

// Descriptor sharing (describe.h): vertex i's sample, i itself for a sample. Chosen sequentially in
// index order (an earlier sample within rho with a compatible normal suppresses i), then each
// other vertex takes its nearest compatible sample among all of them (in parallel: each vertex
// writes its own entry; ties to the lower index). The samples are kept by grid cell (side rho)
// in lists, so that a vertex looks at the few samples near it rather than at every vertex.
std::vector<int> shared_samples(const std::vector<Vec3>& pts, const std::vector<Vec3>& normals, double rho) {
  constexpr double kMinCos = 0.95;
  const std::size_t nv = pts.size();
  const double rho2 = rho * rho;
  std::vector<int> rep(nv, -1);
  const detail::PointGrid grid(pts, rho);
  std::vector<int> head(grid.n_cells(), -1), next(nv, -1);  // each cell's samples, newest first
  // sample s's squared distance to vertex i when s may serve i, else -1
  auto serves = [&](std::size_t s, std::size_t i) {
    const double d2 = (pts[s] - pts[i]).sqrnorm();
    return d2 <= rho2 && OpenMesh::dot(normals[s], normals[i]) >= kMinCos ? d2 : -1.0;
  };
  for (std::size_t i = 0; i < nv; ++i) {
    bool covered = false;
    if (normals[i].sqrnorm() > 0)
      grid.for_each_cell_near(pts[i], rho, [&](int c) {
        for (int s = head[static_cast<std::size_t>(c)]; s >= 0 && !covered; s = next[static_cast<std::size_t>(s)])
          covered = serves(static_cast<std::size_t>(s), i) >= 0;
      });
    if (!covered) {
      rep[i] = static_cast<int>(i);
      const auto c = static_cast<std::size_t>(grid.cell_id(pts[i]));
      next[i] = head[c], head[c] = static_cast<int>(i);
    }
  }
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(nv);
#pragma omp parallel for schedule(dynamic, 4096)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    if (rep[i] == i) continue;
    int best = -1;
    double best_d2 = 0;
    grid.for_each_cell_near(pts[i], rho, [&](int c) {
      for (int s = head[static_cast<std::size_t>(c)]; s >= 0; s = next[static_cast<std::size_t>(s)]) {
        const double d2 = serves(static_cast<std::size_t>(s), static_cast<std::size_t>(i));
        if (d2 >= 0 && (best < 0 || d2 < best_d2 || (d2 == best_d2 && s < best))) best = s, best_d2 = d2;
      }
    });
    rep[i] = best;  // found: the sample that suppressed i is one candidate
  }
  return rep;
}

// Does grid cell begin..end-1 (GridMesh vertices) have a member the selection wants?
bool any_wanted(const std::vector<unsigned char>& only, const std::vector<int>& order, int begin, int end) {
  for (int k = begin; k < end; ++k)
    if (only[static_cast<std::size_t>(order[k])]) return true;
  return false;
}

}  // namespace

namespace {

// zernike_descriptors, writing vertex vi's row at row[vi] (-1: not computed) of `out`, which has
// `rows` rows.
std::vector<float> descriptor_rows(const Mesh& mesh, const DescribeOptions& opt, double* radius_used,
                                   const std::vector<unsigned char>* only, const std::vector<std::ptrdiff_t>* row,
                                   std::size_t rows, std::size_t* samples, const std::vector<Vec3>* given_normals) {
  check_options(opt);
  if (mesh.n_faces() == 0) throw InputError("describe: the mesh has no faces");
  const std::size_t nv = mesh.n_vertices(), nf = mesh.n_faces();
  if (only && only->size() != nv) throw OptionError("describe: the vertex selection has the wrong length");
  const double r = radius_of(mesh, opt);
  if (radius_used) *radius_used = r;

  const Tables tab = make_tables(opt.grid, opt.order);
  std::vector<Vec3> pts(nv);
  for (auto v : mesh.vertices()) pts[v.idx()] = mesh.point(v);
  std::vector<int> tris = triangle_indices(mesh);
  const std::vector<int> large = opt.include_large_faces ? large_faces(pts, tris, r) : std::vector<int>();
  const detail::TriangleBVH bvh(pts, tris, large);
  const detail::PointGrid grid(pts, 0.25 * r);
  if (given_normals && given_normals->size() != nv) throw std::logic_error("describe: normals of another mesh");
  std::vector<Vec3> own_normals;
  if (!given_normals) own_normals = vertex_normals(mesh);
  const std::vector<Vec3>& normals = given_normals ? *given_normals : own_normals;
  // sharing: the samples are the vertices `only` wants; the others' rows are copied at the end
  std::vector<int> rep;
  std::vector<unsigned char> sample_flags;
  if (!only && opt.share_spacing > 0) {
    rep = shared_samples(pts, normals, opt.share_spacing * 2.0 * r / opt.grid);
    sample_flags.resize(nv);
    for (std::size_t i = 0; i < nv; ++i) sample_flags[i] = rep[i] == static_cast<int>(i);
    only = &sample_flags;
  }
  if (samples)
    *samples = only ? static_cast<std::size_t>(nv - static_cast<std::size_t>(std::count(only->begin(), only->end(), 0)))
                    : nv;
  const std::vector<int>& order = grid.order();
  // the mesh-order copies serve the large faces only: 36 bytes a vertex less, the points before
  // the grid-order mesh is made, the triangles as it is made (grid_mesh)
  if (large.empty()) std::vector<Vec3>().swap(pts);
  const GridMesh g = grid_mesh(nv, tris, grid, large);
  const Shared sh{mesh, pts, tris, normals, grid, bvh, g, tab, r, 1.0 / r, 2.0f / opt.grid, opt.no_hit_height};

  const int nm = tab.nm;
  std::vector<float> out(rows * static_cast<std::size_t>(nm));
  Progress progress("describe", nv);
  const std::ptrdiff_t n_cells = static_cast<std::ptrdiff_t>(grid.n_cells());
  // by grid cell (see Workspace), each vertex writing its own row only
#pragma omp parallel
  {
    Workspace ws(sh, nv, nf);
#pragma omp for schedule(dynamic, 16)
    for (std::ptrdiff_t cell_id = 0; cell_id < n_cells; ++cell_id) {
      const int begin = grid.cell_begin(cell_id), end = grid.cell_begin(cell_id + 1);
      if (begin == end) continue;
      if (!only || any_wanted(*only, order, begin, end)) {  // else the cell gathers nothing
        ws.gather(begin, end, only ? only->data() : nullptr);
        for (int m = begin; m < end; ++m) {
          const int vi = order[m];
          if (only && !(*only)[static_cast<std::size_t>(vi)]) continue;  // its row stays 0
          Frame fr;
          const bool has_frame = ws.frame(m, fr);
          ws.heights(m, has_frame ? &fr : nullptr);
          const std::ptrdiff_t at = row ? (*row)[static_cast<std::size_t>(vi)] : vi;
          ws.moments(&out[static_cast<std::size_t>(at) * nm]);
        }
      }
      progress.advance(static_cast<std::size_t>(end - begin));
    }
  }
  if (!rep.empty()) {
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(nv);
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i)
      if (rep[i] != i) std::copy_n(&out[static_cast<std::size_t>(rep[i]) * nm], nm, &out[static_cast<std::size_t>(i) * nm]);
  }
  return out;
}

}  // namespace

std::vector<float> zernike_descriptors(const Mesh& mesh, const DescribeOptions& opt,
                                       double* radius_used, const std::vector<unsigned char>* only,
                                       std::size_t* samples) {
  return descriptor_rows(mesh, opt, radius_used, only, nullptr, mesh.n_vertices(), samples, nullptr);
}

namespace {

std::vector<float> rows_of(const Mesh& mesh, const DescribeOptions& opt, const std::vector<unsigned char>& only,
                           const std::vector<Vec3>* normals) {
  if (only.size() != mesh.n_vertices()) throw OptionError("describe: the vertex selection has the wrong length");
  std::vector<std::ptrdiff_t> row(only.size(), -1);
  std::size_t rows = 0;
  for (std::size_t i = 0; i < only.size(); ++i)
    if (only[i]) row[i] = static_cast<std::ptrdiff_t>(rows++);
  return descriptor_rows(mesh, opt, nullptr, &only, &row, rows, nullptr, normals);
}

}  // namespace

std::vector<float> zernike_descriptors_of(const Mesh& mesh, const DescribeOptions& opt,
                                          const std::vector<unsigned char>& only) {
  return rows_of(mesh, opt, only, nullptr);
}

std::vector<float> detail::zernike_descriptors(const Mesh& mesh, const DescribeOptions& opt, std::size_t* samples,
                                               const std::vector<Vec3>& normals) {
  return descriptor_rows(mesh, opt, nullptr, nullptr, nullptr, mesh.n_vertices(), samples, &normals);
}

std::vector<float> detail::zernike_descriptors_of(const Mesh& mesh, const DescribeOptions& opt,
                                                  const std::vector<unsigned char>& only,
                                                  const std::vector<Vec3>& normals) {
  return rows_of(mesh, opt, only, &normals);
}

double describe(Mesh& mesh, const DescribeOptions& opt) { return describe(mesh, opt, {}); }

double describe(Mesh& mesh, const DescribeOptions& opt, const std::function<void()>& before_storing) {
  Timer timer;
  double r = 0;
  std::size_t samples = 0;
  const std::vector<float> d = zernike_descriptors(mesh, opt, &r, nullptr, &samples);
  double paused = 0;
  if (before_storing) {
    Timer pause;
    before_storing();
    paused = pause.seconds();
  }
  const int nm = zernike_count(opt.order);
  auto h = props::get_or_add(mesh, props::zernike);
  const std::ptrdiff_t nv = static_cast<std::ptrdiff_t>(mesh.n_vertices());
  // one small vector a vertex (the property's type): at a million vertices the allocations take
  // ~1 s on one thread; each vertex's own element, so threads do not share any
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < nv; ++i)
    mesh.property(h, Mesh::VertexHandle(static_cast<int>(i))).assign(d.begin() + i * nm, d.begin() + (i + 1) * nm);
  RunRecord rec("describe");
  rec.option("radius", opt.radius)
      .option("absolute_radius", opt.absolute_radius)
      .option("reading", opt.reading == RadiusReading::Radius ? "radius" : "side")
      .option("grid", opt.grid)
      .option("order", opt.order)
      .option("no_hit_height", opt.no_hit_height)
      .option("include_large_faces", opt.include_large_faces)
      .option("share_spacing", opt.share_spacing)
      .result("mesh_scale", mesh_scale(mesh))
      .result("samples", static_cast<long long>(samples))
      .result("radius_used", r)
      .result("descriptor_length", nm);  // no timings: same input, same bytes
  store_run_record(mesh, rec);
  std::ostringstream msg;
  msg << "describe: " << mesh.n_vertices() << " vertices";
  if (samples != mesh.n_vertices()) msg << " (" << samples << " descriptors, shared)";
  msg << ", R = " << r << ", " << timer.seconds() - paused << " s";
  log_info(msg.str());
  return r;
}

}  // namespace meshsal
