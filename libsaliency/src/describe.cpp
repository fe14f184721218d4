#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include "simd.h"
#include "spatial.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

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
    const std::uint32_t c0 = code[a], c1 = code[b], c2 = code[c];
    const int i0 = std::min(std::min(corner_lo(c0, 0), corner_lo(c1, 0)), corner_lo(c2, 0));
    const int i1 = std::max(std::max(corner_hi(c0, 0), corner_hi(c1, 0)), corner_hi(c2, 0));
    const int j0 = std::min(std::min(corner_lo(c0, 9), corner_lo(c1, 9)), corner_lo(c2, 9));
    const int j1 = std::max(std::max(corner_hi(c0, 9), corner_hi(c1, 9)), corner_hi(c2, 9));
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

// The moments: res = w h for the column-major rows x cols weights w, summed as Eigen's
// column-major matrix-vector product sums without FMA (so the results are its bits): columns in
// blocks (16 when there are 128 or more columns and the rows take < 32000 bytes), each block's
// products summed in column order from zero, then added to the result. Vectorised across rows.
MESHSAL_WIDE_CLONES
void moments_product(int rows, int cols, const double* __restrict w, const double* __restrict h,
                     double* __restrict acc, double* __restrict res) {
  const int block = cols < 128 ? cols : (rows * static_cast<int>(sizeof(double)) < 32000 ? 16 : 4);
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

// Per-thread scratch: stamps (the grid cell being processed) mark gathered vertices and faces.
struct Workspace {
  std::vector<int> vstamp, fstamp, local;
  std::vector<float> best_abs, height;
  std::vector<double> height_d, acc;
  Eigen::VectorXd z;
  Workspace(std::size_t nv, std::size_t nf, int cells, int moments)
      : vstamp(nv, -1), fstamp(nf, -1), local(nv), best_abs(cells + 1), height(cells + 1), height_d(cells),
        acc(2 * moments), z(2 * moments) {}
};

}  // namespace

std::vector<float> zernike_descriptors(const Mesh& mesh, const DescribeOptions& opt,
                                       double* radius_used, const std::vector<unsigned char>* only) {
  check_options(opt);
  if (mesh.n_faces() == 0) throw InputError("describe: the mesh has no faces");
  const std::size_t nv = mesh.n_vertices(), nf = mesh.n_faces();
  if (only && only->size() != nv) throw OptionError("describe: the vertex selection has the wrong length");
  const double scale = mesh_scale(mesh);
  double r = opt.absolute_radius > 0 ? opt.absolute_radius : opt.radius * scale;
  if (opt.reading == RadiusReading::Side) r *= 0.5;  // the square's half side
  if (!(r > 0) || !std::isfinite(r))
    throw InputError("describe: the mesh has no extent (all vertices coincide)");
  if (radius_used) *radius_used = r;

  const ZernikeBasis basis = zernike_basis(opt.grid, opt.order);
  const int nc = basis.n_cells(), nm = basis.n_moments(), G = opt.grid;
  // real parts of the weights in rows 0..nm-1, imaginary parts below: moments = weights · heights
  Eigen::MatrixXd weights(2 * nm, nc);
  for (int m = 0; m < nm; ++m)
    for (int c = 0; c < nc; ++c) {
      weights(m, c) = basis.weight[static_cast<std::size_t>(m) * nc + c].real();
      weights(nm + m, c) = basis.weight[static_cast<std::size_t>(m) * nc + c].imag();
    }
  // the disk's cells row by row: row j uses columns row_first[j]..row_last[j], numbered from
  // row_cell[j] (cells are numbered row-major, as in the basis)
  std::vector<int> row_first(G + 1, G), row_last(G + 1, -1), row_cell(G + 1, 0);  // row G: empty
  for (int c = nc - 1; c >= 0; --c) {
    const int j = basis.cell_index[c] / G, i = basis.cell_index[c] % G;
    row_first[j] = std::min(row_first[j], i), row_last[j] = std::max(row_last[j], i);
    row_cell[j] = c;
  }

  std::vector<int> cell_lut(static_cast<std::size_t>(G + 1) * (G + 1), -1);  // (j, i) -> disk cell
  for (int c = 0; c < nc; ++c)
    cell_lut[static_cast<std::size_t>(basis.cell_index[c] / G) * (G + 1) + basis.cell_index[c] % G] = c;

  std::vector<Vec3> pts(nv);
  for (auto v : mesh.vertices()) pts[v.idx()] = mesh.point(v);
  const std::vector<int> tris = triangle_indices(mesh);
  std::vector<int> vf_start(nv + 1, 0), vf;
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++vf_start[tris[3 * f + k] + 1];
  for (std::size_t i = 0; i < nv; ++i) vf_start[i + 1] += vf_start[i];
  vf.resize(vf_start[nv]);
  {
    std::vector<int> fill(vf_start.begin(), vf_start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) vf[fill[tris[3 * f + k]]++] = static_cast<int>(f);
  }
  std::vector<int> large;
  if (opt.include_large_faces) {
    const double r2 = r * r;
    for (std::size_t f = 0; f < nf; ++f) {
      const Vec3 &a = pts[tris[3 * f]], &b = pts[tris[3 * f + 1]], &c = pts[tris[3 * f + 2]];
      if ((a - b).sqrnorm() > r2 || (b - c).sqrnorm() > r2 || (c - a).sqrnorm() > r2)
        large.push_back(static_cast<int>(f));
    }
  }
  const detail::TriangleBVH bvh(pts, tris, large);
  const detail::PointGrid grid(pts, 0.25 * r);
  const std::vector<Vec3> normals = vertex_normals(mesh);

  std::vector<float> out(nv * static_cast<std::size_t>(nm));
  const double inv_r = 1.0 / r;
  const float s = 2.0f / G;
  const double no_hit = opt.no_hit_height;
  const std::vector<int>& order = grid.order();
  Progress progress("describe", nv);

  // The gathering below walks vertices and faces by neighbourhood: renumber them in grid order
  // (vertex k is order[k]; faces in the order they are first met from their vertices) so that it
  // reads memory in order. Each vertex keeps its faces in the same order, so the local arrays are
  // the same, in the same order, as with the mesh's numbering.
  std::vector<int> rank(nv), face_rank(nf, -1), g_tris(3 * nf), g_vf_start(nv + 1, 0), g_vf(vf.size());
  std::vector<Vec3> g_pts(nv);
  {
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
    for (std::ptrdiff_t k = 0; k < n_v; ++k) rank[order[k]] = static_cast<int>(k), g_pts[k] = pts[order[k]];
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t f = 0; f < n_f; ++f)
      first[f] = std::min({rank[tris[3 * f]], rank[tris[3 * f + 1]], rank[tris[3 * f + 2]]});
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t k = 0; k < n_v; ++k) {
      const int u = order[k];
      int own = 0;
      for (int j = vf_start[u]; j < vf_start[u + 1]; ++j) own += first[vf[j]] == k && !met_before(u, j);
      start[k + 1] = own;
      g_vf_start[k + 1] = vf_start[u + 1] - vf_start[u];
    }
    for (std::size_t k = 0; k < nv; ++k) start[k + 1] += start[k], g_vf_start[k + 1] += g_vf_start[k];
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
      for (int a = 0; a < 3; ++a) g_tris[3 * face_rank[f] + a] = rank[tris[3 * f + a]];
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t k = 0; k < n_v; ++k) {
      const int u = order[k];
      for (int j = vf_start[u]; j < vf_start[u + 1]; ++j) g_vf[g_vf_start[k] + (j - vf_start[u])] = face_rank[vf[j]];
    }
    std::vector<int>().swap(vf), std::vector<int>().swap(vf_start);
  }
  // Large faces are gathered from the BVH only, and tested by their distance to the vertex. Found
  // through a nearby vertex they would land among the small faces, whose test is "a corner within
  // R", and which faces a vertex sees would depend on how the (axis-aligned) grouping below
  // cut the mesh: on the bundled bunny 6 % of the descriptors changed under a rotation.
  std::vector<unsigned char> g_large(nf, 0);
  for (int f : large) g_large[face_rank[f]] = 1;

  // Vertices are processed by grid cell (side R/4): the members of a cell share one gathering of
  // the vertices within R + (cell radius) and of their faces, kept in compact local arrays in
  // units of R, so that each member only tests, projects and rasterises local data.
  const std::size_t n_cells = grid.n_cells();
#pragma omp parallel
  {
    Workspace ws(nv, nf, nc, nm);
    std::vector<int> local_vertices, local_faces;  // global ids; faces as 3 local ids each
    std::vector<int> large_local;                  // faces from the large-face BVH
    std::vector<float> lx, ly, lz;
    std::vector<unsigned char> inball;
    std::vector<float> pu, pv, ph;
    std::vector<std::uint32_t> code;
    std::vector<int> covering, multi, single_cell, hit_list;
    std::vector<float> single_t;     // the heights the one-cell faces give
    std::vector<int> corner_id[3];   // the small faces' corners, corner by corner
    std::vector<std::uint32_t> face_flag;
#pragma omp for schedule(dynamic, 16)
    for (std::ptrdiff_t cell_id = 0; cell_id < static_cast<std::ptrdiff_t>(n_cells); ++cell_id) {
      const int begin = grid.cell_begin(cell_id), end = grid.cell_begin(cell_id + 1);
      if (begin == end) continue;
      if (only) {  // a cell without a wanted member gathers nothing
        bool any = false;
        for (int k = begin; k < end && !any; ++k) any = (*only)[static_cast<std::size_t>(order[k])] != 0;
        if (!any) {
          progress.advance(static_cast<std::size_t>(end - begin));
          continue;
        }
      }
      const int stamp = static_cast<int>(cell_id);
      Vec3 lo = g_pts[begin], hi = lo;
      for (int k = begin; k < end; ++k) lo.minimize(g_pts[k]), hi.maximize(g_pts[k]);
      const Vec3 centre = 0.5 * (lo + hi);
      const double reach = r + 0.5 * (hi - lo).norm();
      local_vertices.clear();
      local_faces.clear();
      large_local.clear();
      auto local_of = [&](int u) {
        if (ws.vstamp[u] != stamp) {
          ws.vstamp[u] = stamp;
          ws.local[u] = static_cast<int>(local_vertices.size());
          local_vertices.push_back(u);
        }
        return ws.local[u];
      };
      grid.for_each_within(centre, reach, [&](int u) { local_of(rank[u]); });
      const std::size_t n_near = local_vertices.size();  // only these can be within R of a member
      {  // their faces (in raw arrays sized for the most there can be: this loop is hot)
        std::size_t most = 0;
        for (std::size_t k = 0; k < n_near; ++k)
          most += static_cast<std::size_t>(g_vf_start[local_vertices[k] + 1] - g_vf_start[local_vertices[k]]);
        local_vertices.resize(n_near + 3 * most);
        local_faces.resize(3 * most);
        int* __restrict lv = local_vertices.data();
        int* __restrict lf = local_faces.data();
        int* __restrict vstamp = ws.vstamp.data();
        int* __restrict fstamp = ws.fstamp.data();
        int* __restrict local = ws.local.data();
        const unsigned char* __restrict large_face = g_large.data();
        int n_lv = static_cast<int>(n_near);
        std::size_t n_lf = 0;
        for (std::size_t k = 0; k < n_near; ++k) {
          const int u = lv[k];
          for (int j = g_vf_start[u]; j < g_vf_start[u + 1]; ++j) {
            const int f = g_vf[j];
            if (fstamp[f] == stamp || large_face[f]) continue;
            fstamp[f] = stamp;
            for (int a = 0; a < 3; ++a) {
              const int w = g_tris[3 * f + a];
              if (vstamp[w] != stamp) vstamp[w] = stamp, local[w] = n_lv, lv[n_lv++] = w;
              lf[n_lf++] = local[w];
            }
          }
        }
        local_vertices.resize(static_cast<std::size_t>(n_lv));
        local_faces.resize(n_lf);
      }
      if (!bvh.empty())
        bvh.for_each_within(centre, reach, [&](int f) {
          const int g = face_rank[f];
          if (ws.fstamp[g] == stamp) return;
          ws.fstamp[g] = stamp;
          large_local.push_back(f);
          for (int a = 0; a < 3; ++a) local_faces.push_back(local_of(g_tris[3 * g + a]));
        });
      const std::size_t nl = local_vertices.size(), nlf = local_faces.size() / 3;
      const std::size_t first_large = nlf - large_local.size();
      lx.resize(nl), ly.resize(nl), lz.resize(nl), inball.resize(nl);
      for (std::size_t k = 0; k < nl; ++k) {
        const Vec3 d = (g_pts[local_vertices[k]] - centre) * inv_r;
        lx[k] = static_cast<float>(d[0]), ly[k] = static_cast<float>(d[1]), lz[k] = static_cast<float>(d[2]);
      }
      covering.resize(nlf), multi.resize(nlf), single_cell.resize(nlf), hit_list.resize(nlf);
      // the small faces' corner ids, corner by corner, for select_faces
      for (auto& a : corner_id) a.resize(first_large);
      face_flag.resize(first_large);
      for (std::size_t f = 0; f < first_large; ++f)
        for (int a = 0; a < 3; ++a) corner_id[a][f] = local_faces[3 * f + a];
      single_t.resize(nlf);
      pu.resize(nl), pv.resize(nl), ph.resize(nl), code.resize(nl);

      for (int m_idx = begin; m_idx < end; ++m_idx) {
        const int vi = order[m_idx];
        if (only && !(*only)[static_cast<std::size_t>(vi)]) continue;  // its row stays 0
        const Vec3 c = g_pts[m_idx];
        const Vec3 cl = (c - centre) * inv_r;
        const float cx = static_cast<float>(cl[0]), cy = static_cast<float>(cl[1]), cz = static_cast<float>(cl[2]);
        auto large_is_candidate = [&](std::size_t f) {  // a large face: does it pass within R?
          const int* t = &tris[3 * large_local[f - first_large]];
          return detail::point_triangle_distance2(c, pts[t[0]], pts[t[1]], pts[t[2]]) <= r * r;
        };

        Vec3 n = normals[vi];
        Vec3 fallback(0, 0, 0);
        int fallback_vertex = std::numeric_limits<int>::max();
        if (n.sqrnorm() == 0) {  // isolated or zero-area fan: the nearby surface's normal
#pragma omp simd
          for (std::size_t k = 0; k < nl; ++k) {
            const float dx = lx[k] - cx, dy = ly[k] - cy, dz = lz[k] - cz;
            inball[k] = dx * dx + dy * dy + dz * dz <= 1.0f;
          }
          for (std::size_t k = n_near; k < nl; ++k) inball[k] = 0;  // beyond the reach: never
          Vec3 sum(0, 0, 0);
          for (std::size_t f = 0; f < nlf; ++f) {
            const int* t = &local_faces[3 * f];
            if (f >= first_large ? large_is_candidate(f)
                                 : (inball[t[0]] | inball[t[1]] | inball[t[2]]) != 0) {
              const Vec3 p0(lx[t[0]], ly[t[0]], lz[t[0]]), p1(lx[t[1]], ly[t[1]], lz[t[1]]),
                  p2(lx[t[2]], ly[t[2]], lz[t[2]]);
              sum += OpenMesh::cross(p1 - p0, p2 - p0);
              for (int a = 0; a < 3; ++a)  // the candidates' lowest-indexed corner sets the axis
                fallback_vertex = std::min(fallback_vertex, order[local_vertices[static_cast<std::size_t>(t[a])]]);
            }
          }
          if (sum.norm() > 0) n = sum.normalized();
          if (n.sqrnorm() > 0 && fallback_vertex != std::numeric_limits<int>::max()) {
            // the tangential part of the direction to that corner: it turns with the mesh (a fixed
            // world axis would not, and the grid's cells would fall elsewhere on a rotated copy)
            Vec3 d = pts[fallback_vertex] - c;
            d -= OpenMesh::dot(d, n) * n;
            if (d.norm() > 1e-12 * (pts[fallback_vertex] - c).norm() && d.norm() > 0) fallback = d.normalized();
          }
        }
        float* dst = &out[static_cast<std::size_t>(vi) * nm];
        std::fill(ws.best_abs.begin(), ws.best_abs.end(), std::numeric_limits<float>::infinity());
        if (n.sqrnorm() > 0) {
          const Vec3 xa = tangent_axis(mesh, Mesh::VertexHandle(vi), n, fallback), ya = OpenMesh::cross(n, xa);
          // projections in cell units (cell i's centre at u = i) and heights in units of R
          const float xs0 = float(xa[0] / s), xs1 = float(xa[1] / s), xs2 = float(xa[2] / s);
          const float ys0 = float(ya[0] / s), ys1 = float(ya[1] / s), ys2 = float(ya[2] / s);
          const float ns0 = float(n[0]), ns1 = float(n[1]), ns2 = float(n[2]);
          const float u0 = 1.0f / s - 0.5f;
          const float u_off = u0 - (cx * xs0 + cy * xs1 + cz * xs2);
          const float v_off = u0 - (cx * ys0 + cy * ys1 + cz * ys2);
          // first pass, vectorised, over the local vertices (about half as many as faces): the
          // projection (u, v) and height h of each, and a code for the face test below
          const Frame fr{cx, cy, cz, xs0, xs1, xs2, u_off, ys0, ys1, ys2, v_off, ns0, ns1, ns2, G};
          project_vertices(nl, n_near, lx.data(), ly.data(), lz.data(), fr, pu.data(), pv.data(), ph.data(),
                           code.data());
          // the few candidate faces whose projected bounding box contains a cell centre,
          // gathered without a branch a face
          std::size_t n_cover = 0, n_small = 0;
          {
            select_faces(first_large, corner_id[0].data(), corner_id[1].data(), corner_id[2].data(), code.data(),
                         face_flag.data());
            int* __restrict cov = covering.data();
            const std::uint32_t* __restrict flag = face_flag.data();
            std::size_t f = 0;
            for (; f < first_large; ++f) {  // without a branch a face
              cov[n_cover] = static_cast<int>(f);
              n_cover += flag[f];
            }
            n_small = n_cover;
            for (f = first_large; f < nlf; ++f) cov[n_cover++] = static_cast<int>(f);
          }
          float* __restrict best_abs = ws.best_abs.data();
          float* __restrict height = ws.height.data();
          const float tol = 1e-6f;  // in cell units: scale independent
          // the cell's line meets the face at height t: nearest hit wins; of two equally near, the
          // one above (independent of face order). Branch-free: `use` is false for no cell.
          auto update = [&](int cell, bool use, float w0, float w1, float h0, float h1, float h2) {
            const float w2 = 1.0f - w0 - w1;
            const float t_hit = w0 * h0 + w1 * h1 + w2 * h2;
            const float abs_t = std::abs(t_hit);
            const float b = best_abs[cell], h = height[cell];
            const bool inside = !((w0 < -tol) | (w1 < -tol) | (w2 < -tol));
            const bool better = use & inside & ((abs_t < b) | ((abs_t == b) & (t_hit > h)));
            best_abs[cell] = better ? abs_t : b;
            height[cell] = better ? t_hit : h;
          };
          const std::uint32_t* __restrict cd = code.data();
          // the cells whose centre lies in a face's projected bounding box, from its corners' codes
          auto face_cells = [&](const int* t, int& i0, int& i1, int& j0, int& j1) {
            const std::uint32_t c0 = cd[t[0]], c1 = cd[t[1]], c2 = cd[t[2]];
            i0 = std::min({corner_lo(c0, 0), corner_lo(c1, 0), corner_lo(c2, 0)});
            i1 = std::max({corner_hi(c0, 0), corner_hi(c1, 0), corner_hi(c2, 0)});
            j0 = std::min({corner_lo(c0, 9), corner_lo(c1, 9), corner_lo(c2, 9)});
            j1 = std::max({corner_hi(c0, 9), corner_hi(c1, 9), corner_hi(c2, 9)});
          };
          // Most faces (all but a few at a million vertices) cover one cell centre: they are
          // tested together, vectorised; the others (and the large faces) one by one below.
          std::size_t n_multi = 0;
          {
            int* __restrict scell = single_cell.data();
            float* __restrict st = single_t.data();
            std::uint32_t* __restrict smulti = face_flag.data();  // the flags are used up: reused
            test_one_cell_faces(n_small, covering.data(), corner_id[0].data(), corner_id[1].data(),
                                corner_id[2].data(), cd, pu.data(), pv.data(), ph.data(), cell_lut.data(), G,
                                nc, tol, scell, st, smulti);
            // the hits (about half): updating the scratch cell for the others would chain every
            // iteration to the last through memory
            int* __restrict hits = hit_list.data();
            std::size_t n_hit = 0;
            for (std::size_t k = 0; k < n_small; ++k) {
              hits[n_hit] = static_cast<int>(k);
              n_hit += scell[k] != nc;
            }
            for (std::size_t e = 0; e < n_hit; ++e) {
              const int k = hits[e], cell = scell[k];
              const float t_hit = st[k], abs_t = std::abs(t_hit);
              const float b = best_abs[cell], h = height[cell];
              const bool better = (abs_t < b) | ((abs_t == b) & (t_hit > h));
              best_abs[cell] = better ? abs_t : b;
              height[cell] = better ? t_hit : h;
            }
            int* __restrict mul = multi.data();
            for (std::size_t k = 0; k < n_small; ++k) {
              mul[n_multi] = covering[k];
              n_multi += smulti[k];
            }
            for (std::size_t k = n_small; k < n_cover; ++k) mul[n_multi++] = covering[k];
          }
          for (std::size_t k = 0; k < n_multi; ++k) {
            const std::size_t f = static_cast<std::size_t>(multi[k]);
            const int* t = &local_faces[3 * f];
            int i0, i1, j0, j1;
            face_cells(t, i0, i1, j0, j1);
            if (f >= first_large && (i0 > i1 || j0 > j1 || !large_is_candidate(f))) continue;
            const float x0 = pu[t[0]], x1 = pu[t[1]], x2 = pu[t[2]];
            const float y0 = pv[t[0]], y1 = pv[t[1]], y2 = pv[t[2]];
            const float area2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
            if (!(std::abs(area2) > 1e-10f)) continue;  // seen edge-on: no line crosses it
            const float h0 = ph[t[0]], h1 = ph[t[1]], h2 = ph[t[2]];
            // barycentric coordinates are affine in the cell centre: step them along each row
            const float inv_area2 = 1.0f / area2;
            const float dw0 = (y1 - y2) * inv_area2, dw1 = (y2 - y0) * inv_area2;
            auto row_start = [&](int j, int ilo, float& w0, float& w1) {
              const float qy = static_cast<float>(j), qx = static_cast<float>(ilo);
              w0 = ((x1 - qx) * (y2 - qy) - (x2 - qx) * (y1 - qy)) * inv_area2;
              w1 = ((x2 - qx) * (y0 - qy) - (x0 - qx) * (y2 - qy)) * inv_area2;
            };
            if (i1 - i0 <= 1 && j1 - j0 <= 1) {  // at most 2 x 2 cells: no branch
              for (int dj = 0; dj < 2; ++dj) {
                const int j = j0 + dj;  // row G is an empty sentinel
                const int ilo = std::max(i0, row_first[j]), ihi = std::min(i1, row_last[j]);
                const bool row = j <= j1;
                float w0, w1;
                row_start(j, ilo, w0, w1);
                const bool use_a = row & (ilo <= ihi), use_b = row & (ilo + 1 <= ihi);
                const int cell_a = use_a ? row_cell[j] + (ilo - row_first[j]) : nc;
                const int cell_b = use_b ? cell_a + 1 : nc;  // cell nc: scratch
                update(cell_a, use_a, w0, w1, h0, h1, h2);
                update(cell_b, use_b, w0 + dw0, w1 + dw1, h0, h1, h2);
              }
              continue;
            }
            for (int j = j0; j <= j1; ++j) {
              const int ilo = std::max(i0, row_first[j]), ihi = std::min(i1, row_last[j]);
              if (ilo > ihi) continue;
              float w0, w1;
              row_start(j, ilo, w0, w1);
              int cell = row_cell[j] + (ilo - row_first[j]);
              for (int i = ilo; i <= ihi; ++i, ++cell, w0 += dw0, w1 += dw1)
                update(cell, true, w0, w1, h0, h1, h2);
            }
          }
        }
        for (int cell = 0; cell < nc; ++cell)
          ws.height_d[cell] = ws.best_abs[cell] == std::numeric_limits<float>::infinity()
                                  ? no_hit
                                  : static_cast<double>(ws.height[cell]);
        moments_product(2 * nm, nc, weights.data(), ws.height_d.data(), ws.acc.data(), ws.z.data());
        for (int m = 0; m < nm; ++m) dst[m] = static_cast<float>(std::hypot(ws.z[m], ws.z[nm + m]));
      }
      progress.advance(static_cast<std::size_t>(end - begin));
    }
  }
  return out;
}

double describe(Mesh& mesh, const DescribeOptions& opt) {
  Timer timer;
  double r = 0;
  const std::vector<float> d = zernike_descriptors(mesh, opt, &r);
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
      .result("mesh_scale", mesh_scale(mesh))
      .result("radius_used", r)
      .result("descriptor_length", nm);  // no timings: same input, same bytes
  store_run_record(mesh, rec);
  std::ostringstream msg;
  msg << "describe: " << mesh.n_vertices() << " vertices, R = " << r << ", " << timer.seconds() << " s";
  log_info(msg.str());
  return r;
}

}  // namespace meshsal
