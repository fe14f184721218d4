// Tests of the baselines module (meshsal/baselines.h): the discrete mean curvature on closed forms,
// Lee 2005 on a sphere (flat) and on a bumpy sphere (the bumps are salient), rotation invariance,
// thread-count independence and messy meshes.
#include "helpers.h"

#include <meshsal/baselines.h>
#include <meshsal/error.h>
#include <meshsal/metrics.h>
#include <meshsal/properties.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace meshsal;

namespace {

const Vec3 kBumps[] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
constexpr double kBumpWidth = 0.12;  // radians

double angle_to_bump(const Vec3& p) {
  double best = 10;
  for (const Vec3& b : kBumps) best = std::min(best, std::acos(std::clamp(OpenMesh::dot(p.normalized(), b), -1.0, 1.0)));
  return best;
}

/// Unit icosphere with six Gaussian bumps (height 0.12, width 0.12 rad) at the octahedron's corners.
Mesh bumpy_sphere(int levels) {
  Mesh m = test::icosphere(levels);
  for (auto v : m.vertices()) {
    const Vec3 p = m.point(v).normalized();
    const double a = angle_to_bump(p);
    m.point(v) = p * (1.0 + 0.12 * std::exp(-a * a / (2 * kBumpWidth * kBumpWidth)));
  }
  return m;
}

}  // namespace

TEST_CASE("mean curvature: 1/r on a sphere, 0 on a plane including its boundary") {
  const Mesh s = test::icosphere(4, 2.0);
  for (double h : mean_curvature(s)) CHECK(h == Approx(0.5).epsilon(0.03));
  const Mesh p = test::plane_grid(10);
  for (double h : mean_curvature(p)) CHECK(std::abs(h) < 1e-9);
}

TEST_CASE("lee2005 on a sphere: constant curvature gives a flat map") {
  // Criterion: every scale's centre-surround range is below flat_tolerance (1 %) of the mean |H|,
  // so no scale has contrast and the map is 0 everywhere. (Without the tolerance, the min-max
  // normalisation would blow up the discretisation's ~0.1 % ripple to [0,1].)
  Mesh m = test::icosphere(5);
  const BaselineResult r = lee2005(m);
  CHECK(r.flat_scales == 5);
  const auto h = props::find(m, props::saliency).value();
  for (auto v : m.vertices()) CHECK(m.property(h, v) == 0.0f);
}

TEST_CASE("lee2005 on a bumpy sphere: the bumps are the salient part") {
  Mesh m = bumpy_sphere(5);
  const BaselineResult r = lee2005(m);
  CHECK(r.flat_scales == 0);
  const auto h = props::find(m, props::saliency).value();
  std::vector<double> s, in_bump;
  double sum_in = 0, sum_out = 0, n_in = 0, n_out = 0;
  for (auto v : m.vertices()) {
    const double x = m.property(h, v);
    REQUIRE(x >= 0.0);
    REQUIRE(x <= 1.0);
    const bool bump = angle_to_bump(m.point(v)) < 2.5 * kBumpWidth;
    s.push_back(x), in_bump.push_back(bump);
    (bump ? sum_in : sum_out) += x, (bump ? n_in : n_out) += 1;
  }
  // Criterion: the mean saliency on the bumps is at least 3x the rest, and at least 90 % of the
  // top 5 % vertices lie on a bump (which covers ~ 26 % of the sphere).
  CHECK(sum_in / n_in > 3.0 * (sum_out / n_out));
  std::vector<std::size_t> idx(s.size());
  std::iota(idx.begin(), idx.end(), std::size_t(0));
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return s[a] > s[b] || (s[a] == s[b] && a < b); });
  const std::size_t top = s.size() / 20;
  std::size_t hits = 0;
  for (std::size_t i = 0; i < top; ++i) hits += in_bump[idx[i]] > 0;
  CHECK(double(hits) >= 0.9 * double(top));
  CHECK(lcc(s, in_bump) > 0.3);
}

TEST_CASE("lee2005 and curvature: rotation invariant, any thread count gives the same map") {
  const Mesh m = bumpy_sphere(4);
  const std::vector<double> a = lee2005_map(m);
  const Mesh t = test::transformed(m, 11, 3.0, Vec3(1, -2, 5));
  const std::vector<double> b = lee2005_map(t);
  CHECK(lcc(a, b) > 0.95);  // the balls hold few vertices at this resolution: not exact
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const std::vector<double> one = lee2005_map(m);
  omp_set_num_threads(3);
  const std::vector<double> three = lee2005_map(m);
  omp_set_num_threads(threads);
  CHECK(one == three);
  CHECK(one == a);
#endif
}

TEST_CASE("baselines on messy meshes: boundary, isolated vertex, degenerate face") {
  Mesh m = test::plane_grid(30);
  // lift a bump, add an isolated vertex and a zero-area sliver
  for (auto v : m.vertices()) {
    const Vec3 p = m.point(v);
    const double d2 = (p[0] - 0.5) * (p[0] - 0.5) + (p[1] - 0.5) * (p[1] - 0.5);
    m.point(v)[2] = 0.1 * std::exp(-d2 / 0.01);
  }
  m.add_vertex(Vec3(5, 5, 5));
  const auto a = m.add_vertex(Vec3(2, 0, 0)), b = m.add_vertex(Vec3(3, 0, 0)), c = m.add_vertex(Vec3(4, 0, 0));
  m.add_face(a, b, c);
  for (double h : mean_curvature(m)) REQUIRE(std::isfinite(h));
  for (int which = 0; which < 2; ++which) {
    Mesh k = m;
    if (which == 0) lee2005(k);
    else curvature_saliency(k);
    const auto h = props::find(k, props::saliency).value();
    float hi = 0;
    for (auto v : k.vertices()) {
      const float x = k.property(h, v);
      REQUIRE(std::isfinite(x));
      REQUIRE(x >= 0.0f);
      REQUIRE(x <= 1.0f);
      hi = std::max(hi, x);
    }
    CHECK(hi == 1.0f);
    CHECK(k.property(h, Mesh::VertexHandle(31 * 31)) == 0.0f);  // the isolated vertex
    CHECK(!run_record(k, "smooth").empty());
  }
  Mesh empty;
  empty.add_vertex(Vec3(0, 0, 0));
  CHECK_THROWS_AS(lee2005(empty), InputError);
  Lee2005Options bad;
  bad.scales.clear();
  CHECK_THROWS_AS(lee2005(m, bad), OptionError);
}
