#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include "spatial.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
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

inline float min3(float a, float b, float c) { return a < b ? (a < c ? a : c) : (b < c ? b : c); }
inline float max3(float a, float b, float c) { return a > b ? (a > c ? a : c) : (b > c ? b : c); }
inline float clamp1(float x, float hi) { return x < -1.0f ? -1.0f : (x > hi ? hi : x); }

// The columns lo_u..hi_u and rows lo_v..hi_v of the cells whose centre lies in face f's projected
// bounding box (cell units, centre of cell i at i; lo > hi when there is none). Branch-free so that
// it vectorises: it runs over every local face of every vertex, and most small faces cover none.
struct CellRanges {
  std::vector<int> lo_u, hi_u, lo_v, hi_v;
  std::vector<unsigned char> covers;  ///< lo_u <= hi_u && lo_v <= hi_v
  void resize(std::size_t n) {
    lo_u.resize(n), hi_u.resize(n), lo_v.resize(n), hi_v.resize(n), covers.resize(n);
  }
};
void covered_cells(std::size_t nf, const std::vector<float> (&fx)[3], const std::vector<float> (&fy)[3],
                   const std::vector<float> (&fz)[3], float xs0, float xs1, float xs2, float u_off,
                   float ys0, float ys1, float ys2, float v_off, int G, CellRanges& out) {
  int* __restrict out_lo_u = out.lo_u.data(); int* __restrict out_hi_u = out.hi_u.data();
  int* __restrict out_lo_v = out.lo_v.data(); int* __restrict out_hi_v = out.hi_v.data();
  unsigned char* __restrict out_covers = out.covers.data();
  const float* __restrict x0 = fx[0].data(); const float* __restrict x1 = fx[1].data(); const float* __restrict x2 = fx[2].data();
  const float* __restrict y0 = fy[0].data(); const float* __restrict y1 = fy[1].data(); const float* __restrict y2 = fy[2].data();
  const float* __restrict z0 = fz[0].data(); const float* __restrict z1 = fz[1].data(); const float* __restrict z2 = fz[2].data();
  const float gmax = static_cast<float>(G);
#pragma omp simd
  for (std::size_t f = 0; f < nf; ++f) {
    const float a0 = x0[f] * xs0 + y0[f] * xs1 + z0[f] * xs2 + u_off;
    const float a1 = x1[f] * xs0 + y1[f] * xs1 + z1[f] * xs2 + u_off;
    const float a2 = x2[f] * xs0 + y2[f] * xs1 + z2[f] * xs2 + u_off;
    const float b0 = x0[f] * ys0 + y0[f] * ys1 + z0[f] * ys2 + v_off;
    const float b1 = x1[f] * ys0 + y1[f] * ys1 + z1[f] * ys2 + v_off;
    const float b2 = x2[f] * ys0 + y2[f] * ys1 + z2[f] * ys2 + v_off;
    // clamped to [-1, G] and shifted to >= 0, truncation is floor
    const int iu0 = G + 1 - static_cast<int>(gmax + 1.0f - clamp1(min3(a0, a1, a2), gmax));  // ceil
    const int iu1 = static_cast<int>(clamp1(max3(a0, a1, a2), gmax) + 1.0f) - 1;             // floor
    const int iv0 = G + 1 - static_cast<int>(gmax + 1.0f - clamp1(min3(b0, b1, b2), gmax));
    const int iv1 = static_cast<int>(clamp1(max3(b0, b1, b2), gmax) + 1.0f) - 1;
    const int lo_u = iu0 > 0 ? iu0 : 0, hi_u = iu1 < G - 1 ? iu1 : G - 1;
    const int lo_v = iv0 > 0 ? iv0 : 0, hi_v = iv1 < G - 1 ? iv1 : G - 1;
    out_lo_u[f] = lo_u, out_hi_u[f] = hi_u, out_lo_v[f] = lo_v, out_hi_v[f] = hi_v;
    out_covers[f] = static_cast<unsigned char>((lo_u <= hi_u) & (lo_v <= hi_v));
  }
}

// Per-thread scratch: stamps (the grid cell being processed) mark gathered vertices and faces.
struct Workspace {
  std::vector<int> vstamp, fstamp, local;
  std::vector<float> best_abs, height;
  std::vector<double> height_d;
  Eigen::VectorXd z;
  Workspace(std::size_t nv, std::size_t nf, int cells, int moments)
      : vstamp(nv, -1), fstamp(nf, -1), local(nv), best_abs(cells), height(cells), height_d(cells),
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
  std::vector<int> row_first(G, G), row_last(G, -1), row_cell(G, 0);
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

  // Vertices are processed by grid cell (side R/4): the members of a cell share one gathering of
  // the vertices within R + (cell radius) and of their faces, kept in compact local arrays in
  // units of R, so that each member only tests, projects and rasterises local data.
  const std::size_t n_cells = grid.n_cells();
#pragma omp parallel
  {
    Workspace ws(nv, nf, nc, nm);
    std::vector<int> local_vertices, local_faces;  // global ids; faces as 3 local ids each
    std::vector<int> large_local;                  // faces from the large-face BVH
    std::vector<float> lx, ly, lz, fx[3], fy[3], fz[3];
    std::vector<unsigned char> inball;
    CellRanges ranges;
    std::vector<int> covering;
#pragma omp for schedule(dynamic, 16)
    for (std::ptrdiff_t cell_id = 0; cell_id < static_cast<std::ptrdiff_t>(n_cells); ++cell_id) {
      const int begin = grid.cell_begin(cell_id), end = grid.cell_begin(cell_id + 1);
      if (begin == end) continue;
      const int stamp = static_cast<int>(cell_id);
      Vec3 lo = pts[order[begin]], hi = lo;
      for (int k = begin; k < end; ++k) lo.minimize(pts[order[k]]), hi.maximize(pts[order[k]]);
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
      grid.for_each_within(centre, reach, [&](int u) { local_of(u); });
      const std::size_t n_near = local_vertices.size();  // only these can be within R of a member
      for (std::size_t k = 0; k < n_near; ++k) {
        const int u = local_vertices[k];
        for (int j = vf_start[u]; j < vf_start[u + 1]; ++j) {
          const int f = vf[j];
          if (ws.fstamp[f] == stamp) continue;
          ws.fstamp[f] = stamp;
          for (int a = 0; a < 3; ++a) local_faces.push_back(local_of(tris[3 * f + a]));
        }
      }
      if (!bvh.empty())
        bvh.for_each_within(centre, reach, [&](int f) {
          if (ws.fstamp[f] == stamp) return;
          ws.fstamp[f] = stamp;
          large_local.push_back(f);
          for (int a = 0; a < 3; ++a) local_faces.push_back(local_of(tris[3 * f + a]));
        });
      const std::size_t nl = local_vertices.size(), nlf = local_faces.size() / 3;
      const std::size_t first_large = nlf - large_local.size();
      lx.resize(nl), ly.resize(nl), lz.resize(nl), inball.resize(nl);
      for (std::size_t k = 0; k < nl; ++k) {
        const Vec3 d = (pts[local_vertices[k]] - centre) * inv_r;
        lx[k] = static_cast<float>(d[0]), ly[k] = static_cast<float>(d[1]), lz[k] = static_cast<float>(d[2]);
      }
      // corner coordinates face by face (structure of arrays: the first pass below vectorises)
      for (int a = 0; a < 3; ++a) fx[a].resize(nlf), fy[a].resize(nlf), fz[a].resize(nlf);
      for (std::size_t f = 0; f < nlf; ++f)
        for (int a = 0; a < 3; ++a) {
          const int k = local_faces[3 * f + a];
          fx[a][f] = lx[k], fy[a][f] = ly[k], fz[a][f] = lz[k];
        }
      ranges.resize(nlf);
      covering.resize(nlf);

      for (int m_idx = begin; m_idx < end; ++m_idx) {
        const int vi = order[m_idx];
        const Vec3 c = pts[vi];
        const Vec3 cl = (c - centre) * inv_r;
        const float cx = static_cast<float>(cl[0]), cy = static_cast<float>(cl[1]), cz = static_cast<float>(cl[2]);
#pragma omp simd
        for (std::size_t k = 0; k < nl; ++k) {
          const float dx = lx[k] - cx, dy = ly[k] - cy, dz = lz[k] - cz;
          inball[k] = dx * dx + dy * dy + dz * dz <= 1.0f;
        }
        for (std::size_t k = n_near; k < nl; ++k) inball[k] = 0;  // beyond the reach: never
        auto is_candidate = [&](std::size_t f) {
          if (f >= first_large) {  // a large face: does it pass within R of the vertex?
            const int* t = &tris[3 * large_local[f - first_large]];
            return detail::point_triangle_distance2(c, pts[t[0]], pts[t[1]], pts[t[2]]) <= r * r;
          }
          const int* t = &local_faces[3 * f];
          return (inball[t[0]] | inball[t[1]] | inball[t[2]]) != 0;
        };

        Vec3 n = normals[vi];
        if (n.sqrnorm() == 0) {  // isolated or zero-area fan: the nearby surface's normal
          Vec3 sum(0, 0, 0);
          for (std::size_t f = 0; f < nlf; ++f)
            if (is_candidate(f)) {
              const Vec3 p0(fx[0][f], fy[0][f], fz[0][f]), p1(fx[1][f], fy[1][f], fz[1][f]),
                  p2(fx[2][f], fy[2][f], fz[2][f]);
              sum += OpenMesh::cross(p1 - p0, p2 - p0);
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
          auto project_u = [&](int a, std::size_t f) { return fx[a][f] * xs0 + fy[a][f] * xs1 + fz[a][f] * xs2 + u_off; };
          auto project_v = [&](int a, std::size_t f) { return fx[a][f] * ys0 + fy[a][f] * ys1 + fz[a][f] * ys2 + v_off; };
          // first pass, vectorised: does the face's projected bounding box contain a cell centre?
          covered_cells(nlf, fx, fy, fz, xs0, xs1, xs2, u_off, ys0, ys1, ys2, v_off, G, ranges);
          // the few faces that cover a cell, gathered without a branch a face
          std::size_t n_cover = 0;
          for (std::size_t f = 0; f < nlf; ++f) {
            covering[n_cover] = static_cast<int>(f);
            n_cover += ranges.covers[f];
          }
          for (std::size_t k = 0; k < n_cover; ++k) {
            const std::size_t f = static_cast<std::size_t>(covering[k]);
            if (!is_candidate(f)) continue;
            const int i0 = ranges.lo_u[f], i1 = ranges.hi_u[f], j0 = ranges.lo_v[f], j1 = ranges.hi_v[f];
            const float x0 = project_u(0, f), x1 = project_u(1, f), x2 = project_u(2, f);
            const float y0 = project_v(0, f), y1 = project_v(1, f), y2 = project_v(2, f);
            const float area2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
            if (!(std::abs(area2) > 1e-10f)) continue;  // seen edge-on: no line crosses it
            const float h0 = (fx[0][f] - cx) * ns0 + (fy[0][f] - cy) * ns1 + (fz[0][f] - cz) * ns2;
            const float h1 = (fx[1][f] - cx) * ns0 + (fy[1][f] - cy) * ns1 + (fz[1][f] - cz) * ns2;
            const float h2 = (fx[2][f] - cx) * ns0 + (fy[2][f] - cy) * ns1 + (fz[2][f] - cz) * ns2;
            // barycentric coordinates are affine in the cell centre: step them along each row
            const float inv_area2 = 1.0f / area2;
            const float tol = 1e-6f;  // in cell units: scale independent
            const float dw0 = (y1 - y2) * inv_area2, dw1 = (y2 - y0) * inv_area2;
            for (int j = j0; j <= j1; ++j) {
              const int ilo = std::max(i0, row_first[j]), ihi = std::min(i1, row_last[j]);
              if (ilo > ihi) continue;
              const float qy = static_cast<float>(j), qx = static_cast<float>(ilo);
              float w0 = ((x1 - qx) * (y2 - qy) - (x2 - qx) * (y1 - qy)) * inv_area2;
              float w1 = ((x2 - qx) * (y0 - qy) - (x0 - qx) * (y2 - qy)) * inv_area2;
              int cell = row_cell[j] + (ilo - row_first[j]);
              for (int i = ilo; i <= ihi; ++i, ++cell, w0 += dw0, w1 += dw1) {
                const float w2 = 1.0f - w0 - w1;
                if (w0 < -tol || w1 < -tol || w2 < -tol) continue;
                const float t_hit = w0 * h0 + w1 * h1 + w2 * h2;
                const float abs_t = std::abs(t_hit);
                // nearest hit wins; of two equally near, the one above: independent of face order
                if (abs_t < ws.best_abs[cell] || (abs_t == ws.best_abs[cell] && t_hit > ws.height[cell]))
                  ws.best_abs[cell] = abs_t, ws.height[cell] = t_hit;
              }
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
