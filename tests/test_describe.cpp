// The Zernike descriptor: basis, closed-form moments, invariances, messy meshes.
#include "helpers.h"

#include "../libsaliency/src/compact.h"
#include "../libsaliency/src/given_normals.h"

#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <map>

using namespace meshsal;
using namespace meshsal::test;

namespace {
int moment_index(const ZernikeBasis& b, int p, int q) {
  for (int m = 0; m < b.n_moments(); ++m)
    if (b.p[m] == p && b.q[m] == q) return m;
  return -1;
}
double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b, std::size_t row, int n) {
  double d = 0;
  for (int k = 0; k < n; ++k) d = std::max(d, double(std::abs(a[row * n + k] - b[row * n + k])));
  return d;
}
}  // namespace

TEST_CASE("the basis: 25 moments at order 8, 208 disk cells at 16 x 16") {
  CHECK(zernike_count(8) == 25);
  CHECK(zernike_count(0) == 1);
  const ZernikeBasis b = zernike_basis(16, 8);
  CHECK(b.n_cells() == 208);
  CHECK(b.n_moments() == 25);
  // R_p^q(1) = 1 for every valid (p, q)
  for (int m = 0; m < b.n_moments(); ++m) CHECK(zernike_radial(b.p[m], b.q[m], 1.0) == Approx(1.0));
  CHECK(zernike_radial(4, 2, 0.5) == Approx(4 * 0.0625 - 3 * 0.25));  // 4ρ⁴ − 3ρ²
}

TEST_CASE("the basis is orthogonal on the disk grid within the discretisation error") {
  // <V_pq, V_p'q'> = (p+1)/π Σ V_pq conj(V_p'q') ΔA should be δ; on a 16 x 16 grid the error of
  // this midpoint rule is largest for the highest orders, near the rim. Measured: 0.265 over all
  // pairs, 0.162 up to order 4.
  const ZernikeBasis b = zernike_basis(16, 8);
  const double dA = (2.0 / 16) * (2.0 / 16);
  double worst = 0, worst_low = 0;
  for (int m = 0; m < b.n_moments(); ++m)
    for (int n = 0; n < b.n_moments(); ++n) {
      std::complex<double> s = 0;
      for (int c = 0; c < b.n_cells(); ++c) {
        const double rho = std::hypot(b.cell_x[c], b.cell_y[c]), th = std::atan2(b.cell_y[c], b.cell_x[c]);
        const auto vm = std::polar(zernike_radial(b.p[m], b.q[m], rho), b.q[m] * th);
        const auto vn = std::polar(zernike_radial(b.p[n], b.q[n], rho), b.q[n] * th);
        s += vm * std::conj(vn) * dA;
      }
      s *= (b.p[m] + 1) / M_PI;
      const double err = std::abs(s - (m == n ? 1.0 : 0.0));
      worst = std::max(worst, err);
      if (b.p[m] <= 4 && b.p[n] <= 4) worst_low = std::max(worst_low, err);
    }
  CHECK(worst < 0.3);
  CHECK(worst_low < 0.2);
  // finer grids converge: the error is a discretisation error, not a wrong basis
  const ZernikeBasis f = zernike_basis(64, 4);
  std::vector<double> ones(f.n_cells(), 1.0);
  CHECK(std::abs(f.moments(ones)[0]) == Approx(1.0).epsilon(0.01));
}

TEST_CASE("known moments: a constant height and a tilted plane") {
  const ZernikeBasis b = zernike_basis(16, 8);
  const double c = 0.7;
  std::vector<double> h(b.n_cells(), c);
  auto z = b.moments(h);
  // z00 = (1/π) Σ c ΔA = c · 208 / 64 / π exactly on this grid (≈ c)
  CHECK(std::abs(z[moment_index(b, 0, 0)]) == Approx(c * 208.0 / 64.0 / M_PI).epsilon(1e-12));
  CHECK(std::abs(z[moment_index(b, 0, 0)]) == Approx(c).epsilon(0.04));
  for (int m = 0; m < b.n_moments(); ++m)
    if (b.q[m] % 4 != 0) CHECK(std::abs(z[m]) < 1e-12);  // the grid's 4-fold symmetry
  // h = a x: z11 = a/2 in the continuum; every even-q moment vanishes (h is odd in x)
  const double a = 0.3;
  for (int k = 0; k < b.n_cells(); ++k) h[k] = a * b.cell_x[k];
  z = b.moments(h);
  CHECK(std::abs(z[moment_index(b, 1, 1)]) == Approx(a / 2).epsilon(0.1));  // measured 0.160
  for (int m = 0; m < b.n_moments(); ++m)
    if (b.q[m] % 2 == 0) CHECK(std::abs(z[m]) < 1e-12);
}

TEST_CASE("a flat patch has (near) zero descriptors away from its boundary") {
  Mesh m = plane_grid(60);
  DescribeOptions opt;
  opt.absolute_radius = 0.05;
  const auto d = zernike_descriptors(m, opt);
  const int n = zernike_count(opt.order);
  std::size_t inner = 0;
  for (auto v : m.vertices()) {
    const Vec3 p = m.point(v);
    if (std::min({p[0], p[1], 1 - p[0], 1 - p[1]}) < 0.06) continue;
    ++inner;
    for (int k = 0; k < n; ++k) CHECK(d[v.idx() * n + k] < 1e-6f);
  }
  CHECK(inner > 2000);
}

TEST_CASE("every vertex of a finely tessellated sphere gets (nearly) the same descriptor") {
  Mesh m = icosphere(6);  // 40 962 vertices, about 40 within the default radius
  const DescribeOptions opt;
  const auto d = zernike_descriptors(m, opt);
  const int n = zernike_count(opt.order);
  const std::size_t nv = m.n_vertices();
  std::vector<double> median(n);
  for (int k = 0; k < n; ++k) {
    std::vector<double> col(nv);
    for (std::size_t v = 0; v < nv; ++v) col[v] = d[v * n + k];
    std::nth_element(col.begin(), col.begin() + nv / 2, col.end());
    median[k] = col[nv / 2];
  }
  double norm = 0;
  for (double x : median) norm += x * x;
  norm = std::sqrt(norm);
  std::size_t close = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    double e = 0;
    for (int k = 0; k < n; ++k) e += (d[v * n + k] - median[k]) * (d[v * n + k] - median[k]);
    close += std::sqrt(e) / norm <= 0.05;
  }
  // Measured: 98 % of the vertices within 3.2 % of the median descriptor. The others have a cell
  // at the rim whose line meets the sphere in a triangle with no vertex within r: the reference
  // rule makes it a no-hit cell (height 1.5 instead of about -0.03), see docs/method.md.
  CHECK(double(close) / double(nv) >= 0.97);
}

namespace {
// Descriptors of `m` against those of two rotated, translated and scaled copies: the fraction of
// vertices whose 25 moduli all agree within 1e-5, and the largest difference.
void check_rigid_invariance(const Mesh& m) {
  const DescribeOptions opt;
  const auto d0 = zernike_descriptors(m, opt);
  const int n = zernike_count(opt.order);
  for (unsigned seed : {1u, 2u}) {
    const Mesh t = transformed(m, seed, seed == 1 ? 3.7 : 0.021, Vec3(10, -4, 2.5));
    const auto d1 = zernike_descriptors(t, opt);
    std::size_t close = 0;
    double worst = 0;
    for (std::size_t v = 0; v < m.n_vertices(); ++v) {
      const double d = max_abs_diff(d0, d1, v, n);
      close += d <= 1e-5;
      worst = std::max(worst, d);
    }
    // The frame turns with the mesh (its axis comes from an edge, or for an isolated vertex from
    // the lowest-indexed corner of its candidate faces) and the candidate faces do not depend on
    // the frame or on how the vertices are grouped, so only float rounding differs. Rounding can
    // still flip a discrete choice (a line through a shared edge, two hits at equal |t|), which
    // moves a modulus by ~1e-5 at most. Measured on every mesh in ../shared/data/meshes and the
    // bunny: all vertices within 1e-5 but 1 of fandisk's 6 475 (2.1e-5).
    INFO("vertices within 1e-5: " << close << " of " << m.n_vertices() << ", largest difference " << worst);
    CHECK(double(close) / double(m.n_vertices()) >= 0.999);
    CHECK(worst <= 1e-4);
  }
}
}  // namespace

TEST_CASE("descriptors do not change when the bundled bunny is rotated, translated and scaled") {
  // a coarse mesh (edges about as long as r): many faces count as large ones
  Mesh m;
  read_mesh(bundled_mesh(), m);
  check_rigid_invariance(m);
}

TEST_CASE("descriptors do not change when real meshes are rotated, translated and scaled") {
  for (const char* name : {"psb_181_hand.off", "fandisk.obj", "stanford_bunny.obj"}) {
    const std::string path = shared_mesh(name);
    MESHSAL_REQUIRE_DATA(path);
    INFO(name);
    Mesh m;
    read_mesh(path, m);
    check_rigid_invariance(m);  // stanford_bunny: 1 113 isolated vertices
  }
}

TEST_CASE("an isolated vertex's descriptor turns with the mesh") {
  // a bumpy grid and isolated vertices just above it: their frame comes from the nearby surface
  Mesh m = plane_grid(24);
  for (auto v : m.vertices()) {
    Vec3 p = m.point(v);
    p[2] = 0.05 * std::sin(9 * p[0]) * std::cos(7 * p[1]);
    m.set_point(v, p);
  }
  std::vector<Mesh::VertexHandle> iso;
  for (double x : {0.31, 0.52, 0.77}) iso.push_back(m.add_vertex(Vec3(x, 0.43, 0.08)));
  DescribeOptions opt;
  opt.absolute_radius = 0.1;
  const int n = zernike_count(opt.order);
  const auto d0 = zernike_descriptors(m, opt);
  const Mesh t = transformed(m, 3u, 2.0, Vec3(1, 2, 3));
  DescribeOptions topt = opt;
  topt.absolute_radius = 0.2;  // the copy is scaled by 2
  const auto d1 = zernike_descriptors(t, topt);
  for (auto v : iso) {
    CHECK(d0[std::size_t(v.idx()) * n + 2] > 1e-3f);  // it sees the bumps
    CHECK(max_abs_diff(d0, d1, std::size_t(v.idx()), n) <= 1e-5);
  }
}

TEST_CASE("the same descriptors for any thread count, and for the side reading") {
  Mesh m;
  read_mesh(bundled_mesh(), m);
  DescribeOptions opt;
  omp_set_num_threads(1);
  const auto d1 = zernike_descriptors(m, opt);
  omp_set_num_threads(2);
  const auto d2 = zernike_descriptors(m, opt);
  CHECK(d1 == d2);
  DescribeOptions side = opt;
  side.reading = RadiusReading::Side;
  side.radius = 2 * opt.radius;
  CHECK(zernike_descriptors(m, side) == d1);
}

TEST_CASE("isolated vertices, zero-area faces and boundaries give finite descriptors") {
  Mesh m = plane_grid(10);
  const auto far = m.add_vertex(Vec3(50, 50, 50));        // isolated, far from everything
  const auto on = m.add_vertex(Vec3(0.55, 0.45, 0.0));    // isolated, lying on the surface
  const auto a = m.add_vertex(Vec3(2, 0, 0)), b = m.add_vertex(Vec3(3, 0, 0)),
             c = m.add_vertex(Vec3(4, 0, 0));
  m.add_face(a, b, c);                                    // a zero-area face
  DescribeOptions opt;
  opt.radius = 0.05;
  const auto d = zernike_descriptors(m, opt);
  const int n = zernike_count(opt.order);
  for (float x : d) REQUIRE(std::isfinite(x));
  // nothing within reach: every cell at the no-hit height, the moments of a constant 1.5
  const ZernikeBasis basis = zernike_basis(opt.grid, opt.order);
  const auto constant = basis.moments(std::vector<double>(basis.n_cells(), 1.5));
  for (int k = 0; k < n; ++k) CHECK(d[far.idx() * n + k] == Approx(std::abs(constant[k])).margin(1e-6));
  // an isolated vertex on the surface takes the surface's normal and sees it flat
  CHECK(d[on.idx() * n] < 1e-5f);
}

namespace {
// Vertex v's descriptor from the definition in describe.h, in double: the frame (the normalised
// sum of the incident faces' unnormalised normals; the x axis along the tangential part of the
// edge to the lowest-indexed neighbour), each disk cell's height the nearest crossing (smallest
// |t|, of two equally near the one above) of the line through its centre with a triangle that has
// a corner within R (the mesh must have no edge longer than R), no_hit_height where none is.
std::vector<double> reference_descriptor(const Mesh& m, Mesh::VertexHandle v, const DescribeOptions& opt,
                                         const ZernikeBasis& basis) {
  const double R = opt.absolute_radius;
  const Vec3 c = m.point(v);
  Vec3 n(0, 0, 0);
  for (auto f : m.vf_range(v)) {
    std::vector<Vec3> p;
    for (auto u : m.fv_range(f)) p.push_back(m.point(u));
    n += OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
  }
  n.normalize();
  int lowest = -1;
  for (auto u : m.vv_range(v))
    if (lowest < 0 || u.idx() < lowest) lowest = u.idx();
  Vec3 xa = m.point(Mesh::VertexHandle(lowest)) - c;
  xa = (xa - OpenMesh::dot(xa, n) * n).normalized();
  const Vec3 ya = OpenMesh::cross(n, xa);
  std::vector<double> h(static_cast<std::size_t>(basis.n_cells()), opt.no_hit_height);
  std::vector<double> best(h.size(), std::numeric_limits<double>::infinity());
  for (auto f : m.faces()) {
    double u[3], w[3], t[3];
    bool near = false;
    int k = 0;
    for (auto x : m.fv_range(f)) {
      const Vec3 d = m.point(x) - c;
      near = near || d.norm() <= R;
      u[k] = OpenMesh::dot(d, xa) / R, w[k] = OpenMesh::dot(d, ya) / R, t[k] = OpenMesh::dot(d, n) / R;
      ++k;
    }
    if (!near) continue;
    const double area2 = (u[1] - u[0]) * (w[2] - w[0]) - (u[2] - u[0]) * (w[1] - w[0]);
    for (int cell = 0; cell < basis.n_cells(); ++cell) {
      const double qx = basis.cell_x[cell], qy = basis.cell_y[cell];
      const double b0 = ((u[1] - qx) * (w[2] - qy) - (u[2] - qx) * (w[1] - qy)) / area2;
      const double b1 = ((u[2] - qx) * (w[0] - qy) - (u[0] - qx) * (w[2] - qy)) / area2;
      const double b2 = 1 - b0 - b1;
      if (std::min({b0, b1, b2}) < -1e-6) continue;
      const double th = b0 * t[0] + b1 * t[1] + b2 * t[2];
      const auto ci = static_cast<std::size_t>(cell);
      if (std::abs(th) < best[ci] || (std::abs(th) == best[ci] && th > h[ci])) best[ci] = std::abs(th), h[ci] = th;
    }
  }
  std::vector<double> d;
  for (const auto& z : basis.moments(h)) d.push_back(std::abs(z));
  return d;
}
}  // namespace

TEST_CASE("the heights are the nearest crossings along the cells' lines, whatever the faces' size in cells") {
  // A wavy height field over the unit square at R = 0.15 (cells 0.019 across), tessellated from
  // 10 x 10 (faces about five cells across) to 160 x 160 (a third of a cell): the describe stage
  // sorts the faces by the cells they span and tests each kind its own way (one cell, up to 2 x 2,
  // 3 x 3, 4 x 4, wider); every kind must give the definition's heights.
  DescribeOptions opt;
  opt.absolute_radius = 0.15;
  const ZernikeBasis basis = zernike_basis(opt.grid, opt.order);
  const int nm = zernike_count(opt.order);
  for (int n : {10, 14, 20, 30, 60, 160}) {
    Mesh m = plane_grid(n);
    for (auto v : m.vertices()) {
      Vec3 p = m.point(v);
      p[2] = 0.05 * std::sin(5 * p[0] + 1) * std::cos(4 * p[1]);
      m.set_point(v, p);
    }
    const auto d = zernike_descriptors(m, opt);
    int checked = 0;
    double worst = 0;
    for (auto v : m.vertices()) {
      const Vec3 p = m.point(v);
      if (std::max(std::abs(p[0] - 0.5), std::abs(p[1] - 0.5)) > 0.12 || v.idx() % 3 != 0) continue;
      const auto ref = reference_descriptor(m, v, opt, basis);
      for (int k = 0; k < nm; ++k)
        worst = std::max(worst, std::abs(ref[static_cast<std::size_t>(k)] - d[static_cast<std::size_t>(v.idx() * nm + k)]));
      ++checked;
    }
    INFO("grid " << n << ": " << checked << " vertices, largest difference " << worst);
    CHECK(checked >= 3);
    CHECK(worst < 1e-4);
  }
}

TEST_CASE("large triangles are seen although none of their vertices is within r") {
  // one big square made of two triangles, and an isolated vertex in its middle
  Mesh m;
  auto v0 = m.add_vertex(Vec3(0, 0, 0)), v1 = m.add_vertex(Vec3(10, 0, 0)),
       v2 = m.add_vertex(Vec3(10, 10, 0)), v3 = m.add_vertex(Vec3(0, 10, 0));
  m.add_face(v0, v1, v2);
  m.add_face(v0, v2, v3);
  const auto mid = m.add_vertex(Vec3(4, 5, 0));
  DescribeOptions opt;
  opt.absolute_radius = 0.5;
  const int n = zernike_count(opt.order);
  const auto extended = zernike_descriptors(m, opt);
  CHECK(extended[mid.idx() * n] < 1e-6f);  // flat: heights 0
  opt.include_large_faces = false;         // the reference rule: no vertex within r, no surface
  const auto reference = zernike_descriptors(m, opt);
  CHECK(reference[mid.idx() * n] == Approx(1.5 * 208.0 / 64.0 / M_PI).epsilon(1e-5));
}

TEST_CASE("describe stores the property and a record, and refuses bad options") {
  Mesh m = icosphere(2);
  const double r = describe(m);
  CHECK(r == Approx(0.015 * mesh_scale(m)));
  auto h = props::require(m, props::zernike, "t");
  CHECK(m.property(h, Mesh::VertexHandle(0)).size() == 25);
  CHECK_THAT(run_record(m, "describe"), Catch::Contains("\"grid\":16"));
  CHECK_THAT(run_record(m, "describe"), Catch::Contains("\"share_spacing\":0"));
  CHECK_THAT(run_record(m, "describe"), Catch::Contains("\"samples\":" + std::to_string(m.n_vertices())));
  DescribeOptions bad;
  bad.grid = 1;
  CHECK_THROWS_AS(describe(m, bad), OptionError);
  bad = DescribeOptions();
  bad.radius = -1;
  CHECK_THROWS_AS(describe(m, bad), OptionError);
}

namespace {
// The sharing contract (describe.h): every vertex's row is its own exact descriptor (a sample) or
// the exact descriptor of another vertex within rho whose normal is within the cosine bound.
// Returns the number of vertices that are not their own sample's row (shared ones).
std::size_t check_sharing(const Mesh& m, const DescribeOptions& opt, std::size_t samples) {
  DescribeOptions exact_opt = opt;
  exact_opt.share_spacing = 0;
  double r = 0;
  const auto exact = zernike_descriptors(m, exact_opt, &r);
  const auto shared = zernike_descriptors(m, opt);
  const int n = zernike_count(opt.order);
  const double rho = opt.share_spacing * 2.0 * r / opt.grid;
  const std::vector<Vec3> normals = vertex_normals(m);
  std::map<std::vector<float>, std::vector<int>> by_row;  // exact rows -> vertices
  for (auto v : m.vertices())
    by_row[std::vector<float>(exact.begin() + v.idx() * n, exact.begin() + (v.idx() + 1) * n)].push_back(v.idx());
  std::size_t not_own = 0, bad = 0;
  for (auto v : m.vertices()) {
    const std::vector<float> row(shared.begin() + v.idx() * n, shared.begin() + (v.idx() + 1) * n);
    const auto it = by_row.find(row);
    bool ok = false, own = false;
    if (it != by_row.end())
      for (int u : it->second) {
        own = own || u == v.idx();
        ok = ok || u == v.idx() ||
             ((m.point(Mesh::VertexHandle(u)) - m.point(v)).norm() <= rho * (1 + 1e-9) &&
              OpenMesh::dot(normals[std::size_t(u)], normals[std::size_t(v.idx())]) >= 0.95);
      }
    not_own += !own;
    bad += !ok;
  }
  INFO("vertices " << m.n_vertices() << ", samples " << samples << ", rows not their own " << not_own);
  CHECK(bad == 0);
  CHECK(samples + not_own <= m.n_vertices());  // a sample's row is its own
  return not_own;
}
}  // namespace

TEST_CASE("descriptor sharing: each vertex takes the descriptor of a nearby sample with a similar normal") {
  Mesh m = icosphere(5);  // 10 242 vertices, edges ~0.035, R = 0.052: a cell is 0.0065
  DescribeOptions opt;
  opt.share_spacing = 8;  // rho = 0.052: about 7 vertices a sample
  std::size_t samples = 0;
  const auto d = zernike_descriptors(m, opt, nullptr, nullptr, &samples);
  CHECK(samples > 500);
  CHECK(samples < m.n_vertices() / 3);
  CHECK(check_sharing(m, opt, samples) >= m.n_vertices() / 2);
  // the same for any thread count
  omp_set_num_threads(1);
  const auto d1 = zernike_descriptors(m, opt);
  omp_set_num_threads(2);
  CHECK(d1 == d);
}

TEST_CASE("descriptor sharing does not cross a crease, and changes nothing where vertices are far apart") {
  // a dense grid folded by 90 degrees at x = 0.5, one side bumpy: across the fold the normals
  // differ, so no vertex may take a sample from the other side however close
  Mesh m = plane_grid(80);
  for (auto v : m.vertices()) {
    Vec3 p = m.point(v);
    p = p[0] <= 0.5 ? Vec3(p[0], p[1], 0.01 * std::sin(30 * p[1]))
                    : Vec3(0.5, p[1], p[0] - 0.5);
    m.set_point(v, p);
  }
  DescribeOptions opt;
  opt.absolute_radius = 0.1;
  opt.share_spacing = 2;  // rho = 0.025, two edges of the grid
  std::size_t samples = 0;
  zernike_descriptors(m, opt, nullptr, nullptr, &samples);
  CHECK(check_sharing(m, opt, samples) > m.n_vertices() / 2);
  // the bundled bunny's vertices are farther apart than one cell: the exact descriptors
  Mesh b;
  read_mesh(bundled_mesh(), b);
  DescribeOptions one;
  one.share_spacing = 1;
  std::size_t all = 0;
  const auto shared = zernike_descriptors(b, one, nullptr, nullptr, &all);
  CHECK(all == b.n_vertices());
  CHECK(shared == zernike_descriptors(b, DescribeOptions{}));
  DescribeOptions bad;
  bad.share_spacing = -1;
  CHECK_THROWS_AS(zernike_descriptors(b, bad), OptionError);
}

TEST_CASE("shared descriptors do not change when a dense mesh is rotated, translated and scaled") {
  Mesh m = icosphere(5);
  for (auto v : m.vertices()) m.set_point(v, m.point(v) * (1 + 0.1 * std::sin(5 * m.point(v)[0])));
  DescribeOptions opt;
  opt.share_spacing = 8;
  const auto d0 = zernike_descriptors(m, opt);
  const int n = zernike_count(opt.order);
  const Mesh t = transformed(m, 4u, 0.3, Vec3(1, -2, 5));
  const auto d1 = zernike_descriptors(t, opt);
  std::size_t close = 0;
  for (std::size_t v = 0; v < m.n_vertices(); ++v) close += max_abs_diff(d0, d1, v, n) <= 1e-4;
  // distances and angles only: rounding can flip a choice at the bounds, rarely
  INFO("vertices within 1e-4: " << close << " of " << m.n_vertices());
  CHECK(double(close) / double(m.n_vertices()) >= 0.99);
}

TEST_CASE("compaction keeps the passing elements in order, at every length and on every path") {
  // compact() takes the AVX-512 path where the CPU has it; compact_scalar is the definition
  std::vector<std::uint32_t> key(100);
  std::vector<int> values(100);
  unsigned state = 12345;
  for (std::size_t k = 0; k < key.size(); ++k) {
    state = state * 1103515245u + 12345u;
    key[k] = (state >> 16) % 3;  // skip 1: about a third fails
    values[k] = static_cast<int>(state >> 8);
  }
  for (std::size_t n : {0, 1, 15, 16, 17, 31, 32, 33, 64, 99, 100})
    for (const int* v : {static_cast<const int*>(nullptr), static_cast<const int*>(values.data())}) {
      std::vector<int> expect;
      for (std::size_t k = 0; k < n; ++k)
        if (key[k] != 1u) expect.push_back(v ? v[k] : static_cast<int>(k));
      std::vector<int> out(n + 1, -7), ref(n + 1, -7);
      const std::size_t m = detail::compact(n, key.data(), 1u, v, out.data());
      const std::size_t m_ref = detail::compact_scalar(n, key.data(), 1u, v, 0, ref.data());
      INFO("n = " << n << (v ? ", values" : ", indices"));
      REQUIRE(m == expect.size());
      REQUIRE(m_ref == expect.size());
      CHECK(std::equal(expect.begin(), expect.end(), out.begin()));
      CHECK(std::equal(expect.begin(), expect.end(), ref.begin()));
      CHECK(out[n] == -7);  // nothing written past n
    }
}

TEST_CASE("past 65 535 gatherings in a thread (its 16-bit stamps start again), the rows computed alone") {
  // A row of 65 535 small triangles 3 R apart along x, each a grid cell of its own, then one more
  // triangle B just off the row's first, T0: the grid numbers cells x first, so B's cell comes
  // last. T0's gathering, the first, also meets B's vertices; on one thread B's gathering is the
  // 65 536th, whose stamp is the first's again, so it must not find T0's marks (they are cleared).
  // B's descriptor (T0 lies 0.3 R above B's plane, in its disk) must be the one it gets alone.
  // (The layout leans on the point grid's numbering, x first, and its cells of R/4, widened until
  // there are at most ~4 a point: 0.5625 R here, so that B's row is a row of cells of its own;
  // leaving the clearing out fails 3 of these checks.)
  Mesh m;
  auto triangle = [&](const Vec3& a, double size) {
    const auto v0 = m.add_vertex(a), v1 = m.add_vertex(a + Vec3(size, 0, 0)), v2 = m.add_vertex(a + Vec3(0, size, 0));
    m.add_face(v0, v1, v2);
  };
  triangle(Vec3(0, 0, 0.3), 0.3);  // T0
  for (int k = 1; k < 65535; ++k) triangle(Vec3(3.0 * k, 0, 0.3), 0.01);
  triangle(Vec3(0, 0.6, 0), 0.3);  // B
  DescribeOptions o;
  o.absolute_radius = 1.0;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const std::vector<float> all = zernike_descriptors(m, o);
  omp_set_num_threads(threads);
  const std::size_t nv = m.n_vertices(), d = all.size() / nv;
  const std::vector<std::size_t> asked = {0, 1, 2, nv - 3, nv - 2, nv - 1};  // T0's and B's corners
  std::vector<unsigned char> only(nv, 0);
  for (std::size_t i : asked) only[i] = 1;
  const std::vector<float> alone = zernike_descriptors_of(m, o, only);
  REQUIRE(alone.size() == asked.size() * d);
  for (std::size_t k = 0; k < asked.size(); ++k) {
    CAPTURE(asked[k]);
    const auto row = all.begin() + static_cast<std::ptrdiff_t>(asked[k] * d);
    CHECK(std::equal(row, row + static_cast<std::ptrdiff_t>(d), alone.begin() + static_cast<std::ptrdiff_t>(k * d)));
  }
  const auto b_row = all.begin() + static_cast<std::ptrdiff_t>((nv - 3) * d);
  CHECK(std::any_of(b_row + 1, b_row + static_cast<std::ptrdiff_t>(d), [](float x) { return x != 0; }));
}

TEST_CASE("the variants that take the vertex normals give the public functions' bits") {
  Mesh m;
  read_mesh(bundled_mesh(), m);
  const std::vector<Vec3> n = vertex_normals(m);
  DescribeOptions o;
  o.radius = 0.06;  // the fusion's coarse scale
  std::vector<unsigned char> only(m.n_vertices(), 0);
  for (std::size_t i = 0; i < only.size(); i += 7) only[i] = 1;
  CHECK(detail::zernike_descriptors_of(m, o, only, n) == zernike_descriptors_of(m, o, only));
  std::size_t a = 0, b = 0;
  o.share_spacing = 3;
  CHECK(detail::zernike_descriptors(m, o, &a, n) == zernike_descriptors(m, o, nullptr, nullptr, &b));
  CHECK(a == b);
  CHECK(detail::mean_curvature(m, n) == mean_curvature(m));
  // normals of another mesh are a programming error, not a result
  CHECK_THROWS_AS(detail::mean_curvature(m, std::vector<Vec3>(3)), std::logic_error);
  CHECK_THROWS_AS(detail::zernike_descriptors_of(m, o, only, std::vector<Vec3>(3)), std::logic_error);
}

TEST_CASE("every order's moments are the first of a higher order's, bit for bit (the register sums and the plain loop)") {
  // Orders 0-9 take the register sums of 1-8 lanes of eight (moments_product_regs), orders 10 and
  // up the plain loop; the moments come p by p, and each one's sum is the same operations in the
  // same order either way, so a lower order's descriptor is the start of a higher one's.
  Mesh m = icosphere(3);
  for (auto v : m.vertices()) {  // bumps, so that the heights vary
    const Vec3 p = m.point(v);
    m.set_point(v, p * (1.0 + 0.08 * std::sin(5 * p[0]) * std::cos(4 * p[1] + p[2])));
  }
  DescribeOptions high;
  high.order = 12;
  high.radius = 0.2;
  const std::vector<float> ref = zernike_descriptors(m, high);
  const int n_high = zernike_count(high.order);
  for (int order = 0; order <= 11; ++order) {
    DescribeOptions o = high;
    o.order = order;
    const std::vector<float> d = zernike_descriptors(m, o);
    const int n = zernike_count(order);
    bool prefix = true;
    for (std::size_t i = 0; i < m.n_vertices() && prefix; ++i)
      for (int k = 0; k < n; ++k) prefix = prefix && d[i * n + k] == ref[i * n_high + k];
    INFO("order " << order);
    CHECK(prefix);
  }
}

TEST_CASE("describe with a pause before storing: called once, the same descriptors, nothing stored when it throws") {
  Mesh a = icosphere(2), b = a, c = a;
  describe(a);
  int calls = 0;
  bool stored_before = true;
  describe(b, {}, [&] {
    ++calls;
    stored_before = props::find(b, props::zernike).has_value();
  });
  CHECK(calls == 1);
  CHECK_FALSE(stored_before);
  const auto ha = props::find(a, props::zernike).value(), hb = props::find(b, props::zernike).value();
  bool same = true;
  for (auto v : a.vertices()) same = same && a.property(ha, v) == b.property(hb, v);
  CHECK(same);
  CHECK_THROWS_AS(describe(c, {}, [] { throw std::runtime_error("stop"); }), std::runtime_error);
  CHECK_FALSE(props::find(c, props::zernike).has_value());
}
