// Tests of the smooth stage: range and normalisation, isolated vertices, degenerate triangles,
// the two solvers, and the iteration rule's independence of the mesh resolution.
#include "helpers.h"

#include <meshsal/error.h>
#include <meshsal/properties.h>
#include <meshsal/smooth.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

using namespace meshsal;

namespace {

// A plane grid of side 1 with n x n cells; patches are blocks of side 1/blocks, the foreground
// saliency a checkerboard of the blocks (0 or 1).
Mesh checkerboard_grid(int n, int blocks) {
  Mesh m = test::plane_grid(n);
  auto hp = props::get_or_add(m, props::patch);
  auto hf = props::get_or_add(m, props::saliency_foreground);
  for (auto v : m.vertices()) {
    const Vec3 p = m.point(v);
    const int i = std::min(blocks - 1, static_cast<int>(p[0] * blocks + 1e-9));
    const int j = std::min(blocks - 1, static_cast<int>(p[1] * blocks + 1e-9));
    m.property(hp, v) = j * blocks + i;
    m.property(hf, v) = static_cast<float>((i + j) % 2);
  }
  return m;
}

std::vector<float> saliency_of(const Mesh& m) {
  auto h = props::find(m, props::saliency).value();
  std::vector<float> s;
  for (auto v : m.vertices()) s.push_back(m.property(h, v));
  return s;
}

}  // namespace

TEST_CASE("the iteration rule follows the patch size") {
  CHECK(smoothing_iterations(5, 1) == 2);          // the vase: 15 K vertices, 3000 patches
  CHECK(smoothing_iterations(333, 1) == 108);      // 1 M vertices, 3000 patches
  CHECK(smoothing_iterations(1, 1) == 1);
  // four times the vertices per patch (one subdivision): four times the steps, up to rounding
  CHECK(std::abs(smoothing_iterations(400, 1) - 4 * smoothing_iterations(100, 1)) <= 3);
}

TEST_CASE("both methods map onto [0,1] and keep every value finite") {
  for (auto method : {SmoothMethod::Explicit, SmoothMethod::Implicit}) {
    Mesh m = checkerboard_grid(40, 8);
    SmoothOptions o;
    o.method = method;
    const SmoothResult r = smooth(m, o);
    const std::vector<float> s = saliency_of(m);
    for (float x : s) REQUIRE(std::isfinite(x));
    CHECK(*std::min_element(s.begin(), s.end()) == 0.0f);
    CHECK(*std::max_element(s.begin(), s.end()) == 1.0f);
    CHECK(r.min_value >= 0.0);  // averaging creates no new extrema
    CHECK(r.max_value <= 1.0);
    CHECK(r.min_value > 0.0 + 1e-6 * (method == SmoothMethod::Explicit));  // it did smooth
    CHECK(!run_record(m, "smooth").empty());
  }
}

TEST_CASE("a constant map stays constant, isolated vertices keep their patch value") {
  Mesh m = checkerboard_grid(10, 2);
  auto hf = props::find(m, props::saliency_foreground).value();
  auto hp = props::find(m, props::patch).value();
  for (auto v : m.vertices()) m.property(hf, v) = 0.25f;
  const auto iso = m.add_vertex(Vec3(5, 5, 5));
  m.property(hf, iso) = 0.75f;
  m.property(hp, iso) = 0;
  for (auto method : {SmoothMethod::Explicit, SmoothMethod::Implicit}) {
    SmoothOptions o;
    o.method = method;
    o.normalise = false;
    smooth(m, o);
    const std::vector<float> s = saliency_of(m);
    for (std::size_t i = 0; i + 1 < s.size(); ++i) CHECK(s[i] == Approx(0.25f).epsilon(1e-6));
    CHECK(s.back() == 0.75f);
  }
  SmoothOptions o;
  smooth(m, o);
  const std::vector<float> s = saliency_of(m);
  CHECK(s.back() == 1.0f);
  CHECK(s.front() == 0.0f);
}

TEST_CASE("degenerate triangles give no NaN in the implicit step") {
  Mesh m = checkerboard_grid(12, 3);
  // collapse a few vertices onto their neighbours: zero-area and needle triangles
  for (int k : {14, 15, 40, 41}) m.set_point(Mesh::VertexHandle(k), m.point(Mesh::VertexHandle(k + 1)));
  m.set_point(Mesh::VertexHandle(60), m.point(Mesh::VertexHandle(61)) + Vec3(1e-300, 0, 0));
  for (auto solver : {SmoothSolver::ConjugateGradient, SmoothSolver::Cholesky}) {
    SmoothOptions o;
    o.method = SmoothMethod::Implicit;
    o.solver = solver;
    smooth(m, o);
    for (float x : saliency_of(m)) REQUIRE(std::isfinite(x));
  }
}

TEST_CASE("the implicit step gives the same map with CG and with CHOLMOD") {
  Mesh a = checkerboard_grid(30, 5), b = a;
  SmoothOptions o;
  o.method = SmoothMethod::Implicit;
  o.solver = SmoothSolver::ConjugateGradient;
  smooth(a, o);
  o.solver = SmoothSolver::Cholesky;
  smooth(b, o);
  const std::vector<float> sa = saliency_of(a), sb = saliency_of(b);
  for (std::size_t i = 0; i < sa.size(); ++i) CHECK(sa[i] == Approx(sb[i]).margin(1e-6));
}

TEST_CASE("the smoothing width does not depend on the resolution") {
  // The same checkerboard at two resolutions (coarse vertices are every second fine vertex):
  // the iteration / time rules keep the physical width, so the maps agree at the coarse vertices.
  for (auto method : {SmoothMethod::Explicit, SmoothMethod::Implicit}) {
    Mesh coarse = checkerboard_grid(48, 6), fine = checkerboard_grid(96, 6);
    SmoothOptions o;
    o.method = method;
    smooth(coarse, o);
    smooth(fine, o);
    const std::vector<float> sc = saliency_of(coarse), sf = saliency_of(fine);
    double worst = 0, mean = 0;
    for (int j = 0; j <= 48; ++j)
      for (int i = 0; i <= 48; ++i) {
        const double d = std::abs(sc[j * 49 + i] - sf[(2 * j) * 97 + 2 * i]);
        worst = std::max(worst, d), mean += d;
      }
    mean /= 49.0 * 49.0;
    INFO((method == SmoothMethod::Explicit ? "explicit" : "implicit") << ": max " << worst << ", mean " << mean);
    CHECK(mean < 0.03);
    CHECK(worst < 0.15);
  }
}

TEST_CASE("smooth names the stage to run first and refuses bad options") {
  Mesh m = test::plane_grid(3);
  try {
    smooth(m);
    FAIL("no exception");
  } catch (const MissingPropertyError& e) {
    CHECK(std::string(e.what()).find("meshsal-saliency") != std::string::npos);
  }
  Mesh g = checkerboard_grid(4, 2);
  SmoothOptions bad;
  bad.spread = -1;
  CHECK_THROWS_AS(smooth(g, bad), OptionError);
}

namespace {

// The explicit rule written plainly, from OpenMesh's one-rings: own value, then the neighbours by
// increasing index, each step from the last.
std::vector<double> plain_steps(const Mesh& m, std::vector<double> s, int steps) {
  const std::size_t nv = m.n_vertices();
  std::vector<std::vector<int>> ring(nv);
  for (auto v : m.vertices()) {
    auto& r = ring[static_cast<std::size_t>(v.idx())];
    for (auto u : m.vv_range(v)) r.push_back(u.idx());
    std::sort(r.begin(), r.end());
  }
  std::vector<double> next(nv);
  for (int it = 0; it < steps; ++it) {
    for (std::size_t i = 0; i < nv; ++i) {
      double sum = s[i];
      for (int j : ring[i]) sum += s[static_cast<std::size_t>(j)];
      next[i] = sum / static_cast<double>(1 + ring[i].size());
    }
    s.swap(next);
  }
  return s;
}

std::vector<double> random_values(std::size_t n) {
  std::vector<double> s(n);
  std::uint32_t state = 12345u;
  for (double& x : s) {
    state = state * 1664525u + 1013904223u;
    x = static_cast<double>(state >> 8) / 16777216.0;
  }
  return s;
}

}  // namespace

TEST_CASE("the explicit steps give the bits of the plain rule, on a large mesh renumbered for speed") {
  // explicit_smoothing renumbers meshes of 65536 vertices or more (and 8 steps or more) breadth
  // first; the sums must stay those of the rule in the mesh's own order, bit for bit. An
  // icosphere stores each level's new vertices after the old ones, so neighbours lie far apart.
  const Mesh m = test::icosphere(7);  // 163 842 vertices
  const int nv = static_cast<int>(m.n_vertices());
  REQUIRE(nv >= 65536);
  const std::vector<double> s0 = random_values(m.n_vertices());
  for (int steps : {3, 12}) {  // below and above the renumbering's step threshold
    CAPTURE(steps);
    std::vector<double> s = s0;
    explicit_smoothing(m, s, steps);
    CHECK(s == plain_steps(m, s0, steps));
    CHECK(s != s0);
  }
}

TEST_CASE("the explicit steps read the one-rings of a mesh with boundaries, components and isolated vertices") {
  // explicit_smoothing builds its rows from the halfedge array (not by circulating), unless the
  // mesh has status flags (deleted elements may be in the arrays): both must give the one-rings.
  Mesh m = test::plane_grid(12);  // a boundary all round
  const auto base = static_cast<int>(m.n_vertices());
  const auto a = m.add_vertex(Vec3(3, 0, 0)), b = m.add_vertex(Vec3(4, 0, 0)), c = m.add_vertex(Vec3(3, 1, 0));
  m.add_face(a, b, c);                   // a second component
  m.add_vertex(Vec3(9, 9, 9));           // an isolated vertex
  REQUIRE(m.n_vertices() == static_cast<std::size_t>(base) + 4);
  const std::vector<double> s0 = random_values(m.n_vertices());
  std::vector<double> s = s0;
  explicit_smoothing(m, s, 5);
  CHECK(s == plain_steps(m, s0, 5));
  m.request_face_status();  // the circulating path
  std::vector<double> t = s0;
  explicit_smoothing(m, t, 5);
  CHECK(t == s);
}
