#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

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
// a fixed axis when no edge has a tangential part.
Vec3 tangent_axis(const Mesh& mesh, Mesh::VertexHandle v, const Vec3& n) {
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
  Vec3 a = std::abs(n[0]) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  a -= OpenMesh::dot(a, n) * n;
  return a.normalized();
}

inline float clamp1(float x, float hi) { return x < -1.0f ? -1.0f : (x > hi ? hi : x); }

// Per local vertex (coordinates in units of R): its projection u, v in cell units (cell i's centre
// at i), its height h along the normal, and a code for face_covers. The cells whose centre lies
// in a face's projected bounding box are columns lo_u..hi_u, lo_u = max(0, ceil(min u)) and
// hi_u = min(G - 1, floor(max u)), computed in float as below (clamped to [-1, G] and shifted to
// >= 0, truncation is floor); both roundings are monotone, so lo_u is the least of the corners'
// ceil_u and hi_u the greatest of their floor_u. Bits 0-8 of the code hold floor_u + 1, bits 9-17
// floor_v + 1, bit 18 "within R of the vertex", bit 19 (20) ceil_u <= floor_u (the same in v).
// Branch-free so that it vectorises; the arithmetic of u, v, h is that of the exact tests.
void project_vertices(std::size_t nl, std::size_t n_near, const float* __restrict lx,
                      const float* __restrict ly, const float* __restrict lz, float cx, float cy,
                      float cz, float xs0, float xs1, float xs2, float u_off, float ys0, float ys1,
                      float ys2, float v_off, float ns0, float ns1, float ns2, int G,
                      float* __restrict pu, float* __restrict pv, float* __restrict ph,
                      std::uint32_t* __restrict code) {
  const float gmax = static_cast<float>(G);
#pragma omp simd
  for (std::size_t k = 0; k < nl; ++k) {
    const float x = lx[k], y = ly[k], z = lz[k];
    const float dx = x - cx, dy = y - cy, dz = z - cz;
    const float u = x * xs0 + y * xs1 + z * xs2 + u_off;
    const float v = x * ys0 + y * ys1 + z * ys2 + v_off;
    pu[k] = u, pv[k] = v, ph[k] = dx * ns0 + dy * ns1 + dz * ns2;
    const std::uint32_t in = dx * dx + dy * dy + dz * dz <= 1.0f;
    const float cu = clamp1(u, gmax), cv = clamp1(v, gmax);
    const int ce_u = G + 1 - static_cast<int>(gmax + 1.0f - cu), fl_u = static_cast<int>(cu + 1.0f) - 1;
    const int ce_v = G + 1 - static_cast<int>(gmax + 1.0f - cv), fl_v = static_cast<int>(cv + 1.0f) - 1;
    const int lo_u = ce_u > 0 ? ce_u : 0, hi_u = fl_u < G - 1 ? fl_u : G - 1;
    const int lo_v = ce_v > 0 ? ce_v : 0, hi_v = fl_v < G - 1 ? fl_v : G - 1;
    code[k] = static_cast<std::uint32_t>(hi_u + 1) | static_cast<std::uint32_t>(hi_v + 1) << 9 |
              in << 18 | static_cast<std::uint32_t>(lo_u <= hi_u) << 19 |
              static_cast<std::uint32_t>(lo_v <= hi_v) << 20;
  }
  for (std::size_t k = n_near; k < nl; ++k) code[k] &= ~(1u << 18);  // beyond the reach: never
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
  const std::uint32_t in_u = ((d & 0x1FFu) != 0) | ((o >> 19) & 1u);
  const std::uint32_t in_v = ((d & (0x1FFu << 9)) != 0) | ((o >> 20) & 1u);
  return (o >> 18) & in_u & in_v & 1u;
}

// Per-thread scratch: stamps (the grid cell being processed) mark gathered vertices and faces.
struct Workspace {
  std::vector<int> vstamp, fstamp, local;
  std::vector<float> best_abs, height;
  std::vector<double> height_d;
  Eigen::VectorXd z;
  Workspace(std::size_t nv, std::size_t nf, int cells, int moments)
      : vstamp(nv, -1), fstamp(nf, -1), local(nv), best_abs(cells + 1), height(cells + 1), height_d(cells),
        z(2 * moments) {}
};

}  // namespace

std::vector<float> zernike_descriptors(const Mesh& mesh, const DescribeOptions& opt,
                                       double* radius_used) {
  check_options(opt);
  if (mesh.n_faces() == 0) throw InputError("describe: the mesh has no faces");
  const std::size_t nv = mesh.n_vertices(), nf = mesh.n_faces();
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
    int next = 0;
    for (std::size_t k = 0; k < nv; ++k) rank[order[k]] = static_cast<int>(k), g_pts[k] = pts[order[k]];
    for (std::size_t k = 0; k < nv; ++k) {
      const int u = order[k];
      g_vf_start[k + 1] = g_vf_start[k] + (vf_start[u + 1] - vf_start[u]);
      for (int j = vf_start[u]; j < vf_start[u + 1]; ++j) {
        const int f = vf[j];
        if (face_rank[f] < 0) {
          face_rank[f] = next++;
          for (int a = 0; a < 3; ++a) g_tris[3 * face_rank[f] + a] = rank[tris[3 * f + a]];
        }
        g_vf[g_vf_start[k] + (j - vf_start[u])] = face_rank[f];
      }
    }
    for (std::size_t f = 0; f < nf; ++f)  // faces without a vertex cannot be met; keep them apart
      if (face_rank[f] < 0) face_rank[f] = next++;
    std::vector<int>().swap(vf), std::vector<int>().swap(vf_start);
  }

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
    std::vector<int> covering, multi, single_cell;
    std::vector<float> single[9];  // x0 x1 x2 y0 y1 y2 h0 h1 h2 of the one-cell faces
#pragma omp for schedule(dynamic, 16)
    for (std::ptrdiff_t cell_id = 0; cell_id < static_cast<std::ptrdiff_t>(n_cells); ++cell_id) {
      const int begin = grid.cell_begin(cell_id), end = grid.cell_begin(cell_id + 1);
      if (begin == end) continue;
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
        int n_lv = static_cast<int>(n_near);
        std::size_t n_lf = 0;
        for (std::size_t k = 0; k < n_near; ++k) {
          const int u = lv[k];
          for (int j = g_vf_start[u]; j < g_vf_start[u + 1]; ++j) {
            const int f = g_vf[j];
            if (fstamp[f] == stamp) continue;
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
      covering.resize(nlf), multi.resize(nlf), single_cell.resize(nlf);
      for (auto& a : single) a.resize(nlf);
      pu.resize(nl), pv.resize(nl), ph.resize(nl), code.resize(nl);

      for (int m_idx = begin; m_idx < end; ++m_idx) {
        const int vi = order[m_idx];
        const Vec3 c = g_pts[m_idx];
        const Vec3 cl = (c - centre) * inv_r;
        const float cx = static_cast<float>(cl[0]), cy = static_cast<float>(cl[1]), cz = static_cast<float>(cl[2]);
        auto large_is_candidate = [&](std::size_t f) {  // a large face: does it pass within R?
          const int* t = &tris[3 * large_local[f - first_large]];
          return detail::point_triangle_distance2(c, pts[t[0]], pts[t[1]], pts[t[2]]) <= r * r;
        };

        Vec3 n = normals[vi];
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
            }
          }
          if (sum.norm() > 0) n = sum.normalized();
        }
        float* dst = &out[static_cast<std::size_t>(vi) * nm];
        std::fill(ws.best_abs.begin(), ws.best_abs.end(), std::numeric_limits<float>::infinity());
        if (n.sqrnorm() > 0) {
          const Vec3 xa = tangent_axis(mesh, Mesh::VertexHandle(vi), n), ya = OpenMesh::cross(n, xa);
          // projections in cell units (cell i's centre at u = i) and heights in units of R
          const float xs0 = float(xa[0] / s), xs1 = float(xa[1] / s), xs2 = float(xa[2] / s);
          const float ys0 = float(ya[0] / s), ys1 = float(ya[1] / s), ys2 = float(ya[2] / s);
          const float ns0 = float(n[0]), ns1 = float(n[1]), ns2 = float(n[2]);
          const float u0 = 1.0f / s - 0.5f;
          const float u_off = u0 - (cx * xs0 + cy * xs1 + cz * xs2);
          const float v_off = u0 - (cx * ys0 + cy * ys1 + cz * ys2);
          // first pass, vectorised, over the local vertices (about half as many as faces): the
          // projection (u, v) and height h of each, and a code for the face test below
          project_vertices(nl, n_near, lx.data(), ly.data(), lz.data(), cx, cy, cz, xs0, xs1, xs2,
                           u_off, ys0, ys1, ys2, v_off, ns0, ns1, ns2, G, pu.data(), pv.data(),
                           ph.data(), code.data());
          // the few candidate faces whose projected bounding box contains a cell centre,
          // gathered without a branch a face
          std::size_t n_cover = 0;
          {
            const std::uint32_t* __restrict cd = code.data();
            const int* __restrict lf = local_faces.data();
            int* __restrict cov = covering.data();
            for (std::size_t f = 0; f < first_large; ++f) {
              const std::uint32_t c0 = cd[lf[3 * f]], c1 = cd[lf[3 * f + 1]], c2 = cd[lf[3 * f + 2]];
              cov[n_cover] = static_cast<int>(f);
              n_cover += face_covers(c0, c1, c2);
            }
            for (std::size_t f = first_large; f < nlf; ++f) cov[n_cover++] = static_cast<int>(f);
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
          std::size_t n_single = 0, n_multi = 0;
          {
            float* __restrict sx0 = single[0].data(); float* __restrict sx1 = single[1].data();
            float* __restrict sx2 = single[2].data(); float* __restrict sy0 = single[3].data();
            float* __restrict sy1 = single[4].data(); float* __restrict sy2 = single[5].data();
            float* __restrict sh0 = single[6].data(); float* __restrict sh1 = single[7].data();
            float* __restrict sh2 = single[8].data();
            int* __restrict scell = single_cell.data();
            int* __restrict mul = multi.data();
            for (std::size_t k = 0; k < n_cover; ++k) {
              const std::size_t f = static_cast<std::size_t>(covering[k]);
              const int* t = &local_faces[3 * f];
              int i0, i1, j0, j1;
              face_cells(t, i0, i1, j0, j1);
              const bool one = (i0 == i1) & (j0 == j1) & (f < first_large);
              const bool in_disk = (i0 >= row_first[j0]) & (i0 <= row_last[j0]);  // row G: empty
              const std::size_t o = n_single;
              sx0[o] = pu[t[0]], sx1[o] = pu[t[1]], sx2[o] = pu[t[2]];
              sy0[o] = pv[t[0]], sy1[o] = pv[t[1]], sy2[o] = pv[t[2]];
              sh0[o] = ph[t[0]], sh1[o] = ph[t[1]], sh2[o] = ph[t[2]];
              scell[o] = i0 | j0 << 16;
              n_single += one & in_disk;
              mul[n_multi] = static_cast<int>(f);
              n_multi += !one;
            }
            // each one-cell face's line test (the arithmetic of the general case below with
            // ilo = i0, j = j0): the height it gives, or NaN when it is not hit
            const float nan = std::numeric_limits<float>::quiet_NaN();
#pragma omp simd
            for (std::size_t o = 0; o < n_single; ++o) {
              const float x0 = sx0[o], x1 = sx1[o], x2 = sx2[o], y0 = sy0[o], y1 = sy1[o], y2 = sy2[o];
              const float qx = static_cast<float>(scell[o] & 0xFFFF), qy = static_cast<float>(scell[o] >> 16);
              const float area2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
              const float inv_area2 = 1.0f / area2;
              const float w0 = ((x1 - qx) * (y2 - qy) - (x2 - qx) * (y1 - qy)) * inv_area2;
              const float w1 = ((x2 - qx) * (y0 - qy) - (x0 - qx) * (y2 - qy)) * inv_area2;
              const float w2 = 1.0f - w0 - w1;
              const float t_hit = w0 * sh0[o] + w1 * sh1[o] + w2 * sh2[o];
              const bool hit = (std::abs(area2) > 1e-10f) & !((w0 < -tol) | (w1 < -tol) | (w2 < -tol));
              sx0[o] = hit ? t_hit : nan;
            }
            for (std::size_t o = 0; o < n_single; ++o) {
              const int i = scell[o] & 0xFFFF, j = scell[o] >> 16;
              const int cell = row_cell[j] + (i - row_first[j]);
              const float t_hit = sx0[o], abs_t = std::abs(t_hit);  // NaN: no update
              const float b = best_abs[cell], h = height[cell];
              const bool better = (abs_t < b) | ((abs_t == b) & (t_hit > h));
              best_abs[cell] = better ? abs_t : b;
              height[cell] = better ? t_hit : h;
            }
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
        ws.z.noalias() = weights * Eigen::Map<const Eigen::VectorXd>(ws.height_d.data(), nc);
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
  for (auto v : mesh.vertices())
    mesh.property(h, v).assign(d.begin() + static_cast<std::ptrdiff_t>(v.idx()) * nm,
                               d.begin() + static_cast<std::ptrdiff_t>(v.idx() + 1) * nm);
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
