#include "helpers.h"

#include "../libsaliency/src/segment_graph.h"

#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>
#include <meshsal/segment.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <random>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace meshsal;

namespace {

std::vector<int> ids(const Mesh& mesh, const props::Property<int, props::Entity::Vertex>& p) {
  const auto h = props::require(mesh, p, "test");
  std::vector<int> out(mesh.n_vertices());
  for (auto v : mesh.vertices()) out[v.idx()] = mesh.property(h, v);
  return out;
}

bool on_face(const Mesh& mesh, Mesh::VertexHandle v) { return !mesh.is_isolated(v); }

// Number of connected pieces of each id over the mesh edges (vertices on no face ignored).
std::map<int, int> pieces_per_id(const Mesh& mesh, const std::vector<int>& id) {
  std::vector<int> seen(mesh.n_vertices(), 0);
  std::map<int, int> pieces;
  for (auto s : mesh.vertices()) {
    if (seen[s.idx()] || !on_face(mesh, s)) continue;
    ++pieces[id[s.idx()]];
    std::vector<Mesh::VertexHandle> stack{s};
    seen[s.idx()] = 1;
    while (!stack.empty()) {
      const auto v = stack.back();
      stack.pop_back();
      for (auto u : mesh.vv_range(v))
        if (!seen[u.idx()] && id[u.idx()] == id[s.idx()]) seen[u.idx()] = 1, stack.push_back(u);
    }
  }
  return pieces;
}

// The stage's invariants: ids contiguous from 0, every patch inside one segment, every segment
// and every patch connected. Returns {segments, patches}.
std::pair<int, int> check_partition(const Mesh& mesh) {
  const std::vector<int> seg = ids(mesh, props::segment), patch = ids(mesh, props::patch);
  const int n_seg = *std::max_element(seg.begin(), seg.end()) + 1;
  const int n_patch = *std::max_element(patch.begin(), patch.end()) + 1;
  std::vector<int> seg_used(n_seg, 0), patch_used(n_patch, 0), segment_of_patch(n_patch, -1);
  bool nested = true;
  for (std::size_t v = 0; v < seg.size(); ++v) {
    REQUIRE(seg[v] >= 0);
    REQUIRE(patch[v] >= 0);
    seg_used[seg[v]] = patch_used[patch[v]] = 1;
    if (segment_of_patch[patch[v]] < 0) segment_of_patch[patch[v]] = seg[v];
    nested = nested && segment_of_patch[patch[v]] == seg[v];
  }
  CHECK(nested);
  CHECK(std::count(seg_used.begin(), seg_used.end(), 0) == 0);
  CHECK(std::count(patch_used.begin(), patch_used.end(), 0) == 0);
  int disconnected = 0;
  for (const auto& [id, n] : pieces_per_id(mesh, seg)) disconnected += n > 1;
  for (const auto& [id, n] : pieces_per_id(mesh, patch)) disconnected += n > 1;
  CHECK(disconnected == 0);
  return {n_seg, n_patch};
}

// An independent evaluation of the k-way Ncut with the stage's documented affinity.
double test_ncut(const Mesh& mesh, const std::vector<int>& label, double eta = 0.5) {
  const std::vector<Vec3> n = vertex_normals(mesh);
  double mean = 0;
  for (auto e : mesh.edges()) mean += (n[e.v0().idx()] - n[e.v1().idx()]).sqrnorm();
  mean /= mesh.n_edges();
  std::map<int, double> cut, vol;
  for (auto e : mesh.edges()) {
    const int a = e.v0().idx(), b = e.v1().idx();
    const double w = std::exp(-eta * (n[a] - n[b]).sqrnorm() / mean);
    vol[label[a]] += w, vol[label[b]] += w;
    if (label[a] != label[b]) cut[label[a]] += w, cut[label[b]] += w;
  }
  double sum = 0;
  for (const auto& [l, v] : vol) sum += cut[l] / v;
  return sum;
}

// Edge-path distances from vertex s (edge-length Dijkstra); infinite where s does not reach.
std::vector<double> edge_distances(const Mesh& mesh, int s) {
  std::vector<double> d(mesh.n_vertices(), std::numeric_limits<double>::infinity());
  using E = std::pair<double, int>;
  std::priority_queue<E, std::vector<E>, std::greater<E>> q;
  d[static_cast<std::size_t>(s)] = 0, q.emplace(0.0, s);
  while (!q.empty()) {
    auto [dv, v] = q.top();
    q.pop();
    if (dv > d[static_cast<std::size_t>(v)]) continue;
    for (auto u : mesh.vv_range(Mesh::VertexHandle(v))) {
      const double du = dv + (mesh.point(u) - mesh.point(Mesh::VertexHandle(v))).norm();
      if (du < d[static_cast<std::size_t>(u.idx())]) d[static_cast<std::size_t>(u.idx())] = du, q.emplace(du, u.idx());
    }
  }
  return d;
}

// The baseline: geodesic Voronoi cells of `parts` farthest-point seeds, the first at vertex 0.
std::vector<int> voronoi_baseline(const Mesh& mesh, int parts) {
  const std::size_t n = mesh.n_vertices();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> label(n, 0);
  int seed = 0;
  for (int i = 0; i < parts; ++i) {
    const std::vector<double> d = edge_distances(mesh, seed);
    for (std::size_t v = 0; v < n; ++v)
      if (d[v] < dist[v]) dist[v] = d[v], label[v] = i;
    seed = static_cast<int>(std::max_element(dist.begin(), dist.end()) - dist.begin());
  }
  return label;
}

Mesh described(const std::string& path) {
  Mesh mesh;
  read_mesh(path, mesh);
  describe(mesh);
  return mesh;
}

// The surface of [-1,1]³, each side an n × n grid of squares: six flat parts meeting at creases.
Mesh cube(int n) {
  Mesh m;
  std::map<std::tuple<int, int, int>, Mesh::VertexHandle> index;
  auto vertex = [&](int x, int y, int z) {
    auto it = index.find({x, y, z});
    if (it != index.end()) return it->second;
    auto v = m.add_vertex(Vec3(2.0 * x / n - 1, 2.0 * y / n - 1, 2.0 * z / n - 1));
    return index[{x, y, z}] = v;
  };
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side <= n; side += n)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          Mesh::VertexHandle q[4];
          const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; ++c) {
            int p[3];
            p[a] = side, p[(a + 1) % 3] = i + du[c], p[(a + 2) % 3] = j + dv[c];
            q[c] = vertex(p[0], p[1], p[2]);
          }
          if (side == 0) std::swap(q[1], q[3]);  // outward normals
          m.add_face(q[0], q[1], q[2]);
          m.add_face(q[0], q[2], q[3]);
        }
  return m;
}

std::string om_bytes(const Mesh& mesh) {
  std::ostringstream out;
  write_mesh(mesh, out);
  return out.str();
}

}  // namespace

TEST_CASE("segments and patches nest, are connected and near the requested counts on real meshes") {
  for (const char* name : {"psb_361_vase.off", "psb_181_hand.off"}) {
    const std::string path = test::shared_mesh(name);
    MESHSAL_REQUIRE_DATA(path);
    INFO(name);
    Mesh mesh = described(path);
    const SegmentResult r = segment(mesh);
    const auto [n_seg, n_patch] = check_partition(mesh);
    CHECK(n_seg == r.segments);
    CHECK(n_patch == r.patches);
    // "roughly 80": empty clusters vanish, non-tiny disconnected pieces become segments
    CHECK(r.segments >= 60);
    CHECK(r.segments <= 100);
    // the budget is met exactly unless the minimum of 3 per segment raises it
    CHECK(r.patches >= 3000);
    CHECK(r.patches <= 3000 + 3 * r.segments);
    // every segment has at least 3 patches
    const std::vector<int> seg = ids(mesh, props::segment), patch = ids(mesh, props::patch);
    std::vector<std::set<int>> patches_of(n_seg);
    for (std::size_t v = 0; v < seg.size(); ++v) patches_of[seg[v]].insert(patch[v]);
    for (const auto& s : patches_of) CHECK(s.size() >= 3);
    CHECK(r.ncut == Approx(test_ncut(mesh, seg)).epsilon(1e-9));
    CHECK(run_record(mesh, "segment").find("\"ncut\"") != std::string::npos);
  }
}

// Farthest-point sampling by its definition, one full Dijkstra (edge lengths) per seed over the
// vertices on faces: the first seed is the vertex farthest from the lowest one on a face, then a
// vertex not reached yet (another component; the lowest id) or else the one farthest from every
// seed; each vertex is labelled by its nearest seed (an equal distance keeps the earlier seed).
// Ties between equal distances are left to chance here, so it is only compared on meshes whose
// distances do not tie (real coordinates).
std::vector<int> voronoi_by_definition(const Mesh& mesh, int parts) {
  const int n = static_cast<int>(mesh.n_vertices());
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::vector<int> on_face;
  for (auto v : mesh.vertices())
    if (!mesh.is_isolated(v)) on_face.push_back(v.idx());
  const std::vector<double> from_first = edge_distances(mesh, on_face[0]);
  int seed = on_face[0];
  for (int v : on_face)
    if (from_first[v] > from_first[seed] && from_first[v] < inf) seed = v;
  std::vector<double> dist(n, inf);
  std::vector<int> label(n, -1);
  for (int i = 0; i < parts; ++i) {
    const std::vector<double> d = edge_distances(mesh, seed);
    for (int v : on_face)
      if (d[v] < dist[v]) dist[v] = d[v], label[v] = i;
    int next = -1;
    for (int v : on_face)
      if (dist[v] == inf) {
        next = v;
        break;
      }
    if (next < 0) {
      next = on_face[0];
      for (int v : on_face)
        if (dist[v] > dist[next]) next = v;
    }
    seed = next;
  }
  return label;
}

TEST_CASE("the geodesic Voronoi cells are those of farthest-point sampling by its definition") {
  // the bundled bunny, a moved copy of it (a second component) and a vertex on no face
  Mesh mesh;
  read_mesh(test::bundled_mesh(), mesh);
  const Mesh copy = test::transformed(mesh, 7, 0.8, Vec3(3, 0, 0));
  const int n = static_cast<int>(mesh.n_vertices());
  for (auto v : copy.vertices()) mesh.add_vertex(copy.point(v));
  for (auto f : copy.faces()) {
    std::vector<Mesh::VertexHandle> vs;
    for (auto v : copy.fv_range(f)) vs.push_back(Mesh::VertexHandle(v.idx() + n));
    mesh.add_face(vs);
  }
  mesh.add_vertex(Vec3(0, 5, 0));
  for (int parts : {2, 37, 300}) {
    const std::vector<int> got = geodesic_voronoi(mesh, parts), want = voronoi_by_definition(mesh, parts);
    REQUIRE(got.size() == want.size());
    int differ = 0;
    for (std::size_t v = 0; v < got.size(); ++v) differ += got[v] != want[v];
    INFO(parts << " parts");
    CHECK(differ == 0);
    CHECK(got.back() == -1);
    CHECK(*std::max_element(got.begin(), got.end()) == parts - 1);
  }
}

// The sweeps of a large region run in Morton order of its points (segment_graph.cpp); every
// choice between nodes is made in the caller's numbering, so the seeds, distances and cells are
// those of the sweep in the mesh's order: on the bunny with a moved copy of it (two components)
// and an isolated vertex, in a numbering scrambled as a subdivided mesh's is, and on a grid,
// whose equal distances tie everywhere.
TEST_CASE("farthest-point sampling in memory order gives the seeds and cells of the mesh's order") {
  Mesh bunny;
  read_mesh(test::bundled_mesh(), bunny);
  const Mesh copy = test::transformed(bunny, 3, 1.3, Vec3(0, 4, 0));
  Mesh two;
  const int n = static_cast<int>(bunny.n_vertices());
  std::vector<int> shuffled(2 * static_cast<std::size_t>(n));  // scrambled vertex ids
  std::iota(shuffled.begin(), shuffled.end(), 0);
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(11));
  std::vector<Vec3> pts(shuffled.size());
  for (auto v : bunny.vertices()) pts[static_cast<std::size_t>(shuffled[v.idx()])] = bunny.point(v);
  for (auto v : copy.vertices()) pts[static_cast<std::size_t>(shuffled[v.idx() + n])] = copy.point(v);
  for (const Vec3& p : pts) two.add_vertex(p);
  for (const Mesh* m : std::initializer_list<const Mesh*>{&bunny, &copy})
    for (auto f : m->faces()) {
      std::vector<Mesh::VertexHandle> vs;
      for (auto v : m->fv_range(f)) vs.push_back(Mesh::VertexHandle(shuffled[v.idx() + (m == &copy ? n : 0)]));
      two.add_face(vs);
    }
  two.add_vertex(Vec3(0, 9, 0));
  const Mesh grid = test::plane_grid(60);
  for (const Mesh* mesh : std::initializer_list<const Mesh*>{&two, &grid}) {
    const detail::VertexGraph g = detail::build_vertex_graph(*mesh, SegmentOptions{});
    std::vector<int> on_face(g.n()), nodes;
    for (int v = 0; v < g.n(); ++v) {
      on_face[v] = g.isolated(v) ? -1 : 0;
      if (!g.isolated(v)) nodes.push_back(v);
    }
    std::vector<int> comp_of(g.n(), -1), first_comp;  // the first component alone: a region
    detail::connected_pieces(g, on_face, comp_of);
    for (int v : nodes)
      if (comp_of[v] == 0) first_comp.push_back(v);
    std::vector<int> region_of(g.n(), -1);
    for (int v : first_comp) region_of[v] = 0;
    for (int parts : {1, 5, 120, 900}) {
      for (int which = 0; which < 2; ++which) {
        const std::vector<int>& vs = which == 0 ? nodes : first_comp;
        const std::vector<int>& labels = which == 0 ? on_face : region_of;
        std::vector<detail::SeedNode> a = detail::seed_nodes(labels), b = a;
        // the edge lengths, or the supervertices' crease metric
        const detail::EdgeCost cost{parts == 120 ? 10.0 : -1.0};
        const std::vector<int> sa = detail::farthest_point_seeds(g, cost, vs, 0, parts, a, 1 << 30);
        const std::vector<int> sb = detail::farthest_point_seeds(g, cost, vs, 0, parts, b, 0);
        INFO((mesh == &grid ? "grid" : "two bunnies") << ", " << parts << " parts, region " << which);
        CHECK(sa == sb);
        int differ = 0;
        for (int v = 0; v < g.n(); ++v)
          differ += a[v].dist != b[v].dist || a[v].nearest != b[v].nearest || a[v].region != b[v].region;
        CHECK(differ == 0);
      }
    }
  }
}

TEST_CASE("the discretisation's row argmax of X·R is Eigen's with ties too") {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  std::uniform_int_distribution<int> small(-2, 2);
  for (auto [n, k] : std::vector<std::pair<int, int>>{{1, 1}, {3, 2}, {7, 3}, {8, 4}, {9, 5}, {17, 6},
                                                      {40, 13}, {1500, 80}, {1503, 81}}) {
    for (bool ties : {false, true}) {  // small integers: many rows with equal largest entries
      Eigen::MatrixXd X(n, k), R(k, k);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < k; ++j) X(i, j) = ties ? small(rng) : normal(rng);
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j) R(i, j) = ties ? small(rng) : normal(rng);
      const Eigen::MatrixXd P = X * R;
      std::vector<int> got(static_cast<std::size_t>(n), -1);
      detail::product_row_argmax(X.data(), n, k, R.data(), got.data());
      int differ = 0;
      for (int i = 0; i < n; ++i) {
        Eigen::Index want;
        P.row(i).maxCoeff(&want);
        differ += got[static_cast<std::size_t>(i)] != static_cast<int>(want);
      }
      INFO(n << " x " << k << (ties ? ", small integers" : ""));
      CHECK(differ == 0);
    }
  }
}

TEST_CASE("the segments are a better normalized cut than geodesic Voronoi cells") {
  struct Case {
    const char* name;
    int segments;
  };
  for (const Case c : {Case{"psb_361_vase.off", 80}, Case{"psb_181_hand.off", 80},
                       Case{"psb_181_hand.off", 10}, Case{"psb_281_armadillo.off", 40}}) {
    const std::string path = test::shared_mesh(c.name);
    MESHSAL_REQUIRE_DATA(path);
    INFO(c.name << ", " << c.segments << " segments");
    Mesh mesh = described(path);
    SegmentOptions o;
    o.segments = c.segments;
    o.patches = 500;
    const SegmentResult r = segment(mesh, o);
    const double voronoi = test_ncut(mesh, voronoi_baseline(mesh, r.segments));
    INFO("Ncut " << r.ncut << ", Voronoi " << voronoi);
    CHECK(r.ncut < 0.9 * voronoi);
    // the library's evaluation is the documented formula
    CHECK(ncut_value(mesh, voronoi_baseline(mesh, r.segments)) == Approx(voronoi).epsilon(1e-9));
  }
}

TEST_CASE("both eigensolve methods give valid segments and beat the baseline") {
  const std::string path = test::shared_mesh("psb_181_hand.off");
  MESHSAL_REQUIRE_DATA(path);
  Mesh base = described(path);
  const double voronoi = test_ncut(base, voronoi_baseline(base, 40));
  for (SegmentMethod m : {SegmentMethod::Direct, SegmentMethod::Multilevel}) {
    Mesh mesh = base;
    SegmentOptions o;
    o.method = m;
    o.segments = 40;
    o.patches = 400;
    o.supervertices = 1500;
    const SegmentResult r = segment(mesh, o);
    INFO("method " << static_cast<int>(m) << ": Ncut " << r.ncut << ", Voronoi(40) " << voronoi);
    check_partition(mesh);
    CHECK((r.coarse_nodes > 0) == (m == SegmentMethod::Multilevel));
    CHECK(r.segments >= 30);
    CHECK(r.segments <= 50);
    CHECK(r.ncut < 0.9 * voronoi * r.segments / 40.0 + 1e-9);
  }
}

TEST_CASE("the segments follow a shape's parts") {
  SECTION("a cube cut into 6 segments: one per side") {
    // Check: on each side, ≥ 95 % of the vertices off the creases share one segment, and the six
    // sides' majority segments are distinct.
    const int n = 14;
    Mesh mesh = cube(n);
    describe(mesh);
    SegmentOptions o;
    o.segments = 6;
    o.patches = 60;
    const SegmentResult r = segment(mesh, o);
    check_partition(mesh);
    CHECK(r.segments == 6);
    const std::vector<int> seg = ids(mesh, props::segment);
    std::set<int> majorities;
    for (int a = 0; a < 3; ++a)
      for (double side : {-1.0, 1.0}) {
        std::map<int, int> votes;
        int total = 0;
        for (auto v : mesh.vertices()) {
          const Vec3 p = mesh.point(v);
          bool interior = std::abs(p[a] - side) < 1e-9;
          for (int b = 0; b < 3; ++b) interior = interior && (b == a || std::abs(p[b]) < 1 - 1e-9);
          if (interior) ++votes[seg[v.idx()]], ++total;
        }
        const auto best = std::max_element(votes.begin(), votes.end(),
                                           [](auto& x, auto& y) { return x.second < y.second; });
        CHECK(best->second >= 0.95 * total);
        majorities.insert(best->first);
      }
    CHECK(majorities.size() == 6);
  }
  SECTION("the dumbbell: its two spheres and its bar never share a segment") {
    // The helper's dumbbell leaves its parts unstitched: three components, each cut on its own.
    Mesh mesh = test::dumbbell(3);
    describe(mesh);
    SegmentOptions o;
    o.segments = 12;
    o.patches = 120;
    const SegmentResult r = segment(mesh, o);
    check_partition(mesh);
    CHECK(r.components == 3);
    const std::vector<int> seg = ids(mesh, props::segment);
    std::map<int, std::set<int>> parts_of_segment;  // part: 0 left sphere, 1 bar, 2 right sphere
    for (auto v : mesh.vertices()) {
      const double x = mesh.point(v)[0], y = mesh.point(v)[1], z = mesh.point(v)[2];
      const bool bar = std::abs(x) < 2 - std::sqrt(1 - 0.09) + 1e-9 && std::hypot(y, z) < 0.3 + 1e-9;
      parts_of_segment[seg[v.idx()]].insert(bar ? 1 : (x < 0 ? 0 : 2));
    }
    for (const auto& [s, parts] : parts_of_segment) CHECK(parts.size() == 1);
    // the spheres are 2.8 times the bar's area together; each sphere gets several segments
    CHECK(parts_of_segment.size() >= 6);
  }
}

TEST_CASE("the ids do not depend on the run or the thread count") {
  std::string path = test::shared_mesh("psb_181_hand.off");
  Mesh base;
  if (path.empty()) base = test::dumbbell(4);
  else read_mesh(path, base);
  describe(base);
  SegmentOptions o;
  o.segments = 30;
  o.patches = 600;
  o.multilevel_above = 2000;  // the multilevel path as well as the patches' parallel loop
  o.supervertices = 1000;
  Mesh a = base, b = base, c = base;
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
#endif
  segment(a, o);
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
  segment(b, o);
  segment(c, o);
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  CHECK(ids(a, props::segment) == ids(b, props::segment));
  CHECK(ids(a, props::patch) == ids(b, props::patch));
  CHECK(om_bytes(b) == om_bytes(c));
  CHECK(om_bytes(a) == om_bytes(b));
}

TEST_CASE("a SegmentPlan made before describe, its Ncut on another thread, gives segment()'s bytes") {
  const Mesh base = test::dumbbell(4);
  SegmentOptions o;
  o.segments = 12;
  o.patches = 300;
  o.multilevel_above = 500;  // the multilevel path (supervertices, coarse graph)
  o.supervertices = 200;
  Mesh a = base;
  describe(a);
  segment(a, o);
  Mesh b = base;
  SegmentPlan plan(b, o);
  std::thread ncut([&plan] { plan.ncut(); });
  describe(b);  // the mesh changes (a property added) while the Ncut runs
  ncut.join();
  plan.ncut();  // a second call does nothing
  segment(b, plan);
  CHECK(om_bytes(a) == om_bytes(b));
  // used again, on a copy of the mesh: the same ids
  Mesh c = base;
  describe(c);
  segment(c, plan);
  CHECK(om_bytes(c) == om_bytes(a));
  // a plan made and used in one go (the Ncut inside segment) is segment() too
  Mesh d = base;
  describe(d);
  SegmentPlan in_turn(d, o);
  segment(d, in_turn);
  CHECK(om_bytes(d) == om_bytes(a));
  // another mesh, the descriptors missing, bad options, no faces
  Mesh other = test::dumbbell(3);
  describe(other);
  CHECK_THROWS_AS(segment(other, plan), InputError);
  Mesh bare = base;
  CHECK_THROWS_AS(segment(bare, plan), MissingPropertyError);
  SegmentOptions bad = o;
  bad.patches = 0;
  CHECK_THROWS_AS(SegmentPlan(base, bad), OptionError);
  Mesh points;
  points.add_vertex(Vec3(0, 0, 0));
  points.add_vertex(Vec3(1, 0, 0));
  CHECK_THROWS_AS(SegmentPlan(points, o), InputError);
  SegmentPlan moved = std::move(in_turn);
  CHECK_THROWS_AS(segment(d, in_turn), std::logic_error);  // NOLINT(bugprone-use-after-move): what is tested
  CHECK_THROWS_AS(in_turn.ncut(), std::logic_error);       // NOLINT(bugprone-use-after-move)
}

TEST_CASE("several components, isolated vertices and stray triangles all get valid ids") {
  Mesh mesh = test::icosphere(3);
  Mesh other = test::transformed(test::icosphere(2), 7, 0.5, Vec3(3, 0, 0));
  std::vector<Mesh::VertexHandle> map;
  for (auto v : other.vertices()) map.push_back(mesh.add_vertex(other.point(v)));
  for (auto f : other.faces()) {
    std::vector<Mesh::VertexHandle> fv;
    for (auto v : other.fv_range(f)) fv.push_back(map[v.idx()]);
    mesh.add_face(fv);
  }
  // a stray triangle far away, and two vertices on no face
  auto t0 = mesh.add_vertex(Vec3(0, 5, 0)), t1 = mesh.add_vertex(Vec3(0.1, 5, 0)),
       t2 = mesh.add_vertex(Vec3(0, 5.1, 0));
  mesh.add_face(t0, t1, t2);
  const auto lone = mesh.add_vertex(Vec3(0, 0, 1.2));  // nearest surface point: the big sphere's top
  mesh.add_vertex(Vec3(3, 0, 0.55));
  describe(mesh);
  const SegmentResult r = segment(mesh, SegmentOptions{});
  CHECK(r.components == 3);
  check_partition(mesh);
  const std::vector<int> seg = ids(mesh, props::segment), patch = ids(mesh, props::patch);
  // the stray triangle is a segment of its own with one patch per vertex (fewer than the minimum)
  CHECK(seg[t0.idx()] == seg[t1.idx()]);
  CHECK(seg[t0.idx()] == seg[t2.idx()]);
  CHECK(std::count(seg.begin(), seg.end(), seg[t0.idx()]) == 3);
  CHECK(std::set<int>{patch[t0.idx()], patch[t1.idx()], patch[t2.idx()]}.size() == 3);
  // the components never share a segment
  std::set<int> big, small;
  for (int v = 0; v < 642; ++v) big.insert(seg[v]);
  for (int v = 642; v < 642 + 162; ++v) small.insert(seg[v]);
  for (int s : small) CHECK(big.count(s) == 0);
  // the isolated vertex takes the ids of the vertex nearest to it: (0, 0, 1) is a vertex of the
  // icosphere
  int top = -1;
  for (auto v : mesh.vertices())
    if ((mesh.point(v) - Vec3(0, 0, 1)).norm() < 1e-9) top = v.idx();
  REQUIRE(top >= 0);
  CHECK(seg[lone.idx()] == seg[top]);
  CHECK(patch[lone.idx()] == patch[top]);
}

TEST_CASE("meshes smaller than the requested counts are clamped") {
  SECTION("a 42-vertex sphere with the default 80 segments and 3000 patches") {
    Mesh mesh = test::icosphere(1);
    describe(mesh);
    segment(mesh);
    const auto [n_seg, n_patch] = check_partition(mesh);
    CHECK(n_seg <= 42);
    CHECK(n_patch <= 42);
    CHECK(n_patch >= n_seg);
  }
  SECTION("a single triangle") {
    Mesh mesh;
    mesh.add_face(mesh.add_vertex(Vec3(0, 0, 0)), mesh.add_vertex(Vec3(1, 0, 0)),
                  mesh.add_vertex(Vec3(0, 1, 0)));
    describe(mesh);
    const SegmentResult r = segment(mesh);
    check_partition(mesh);
    CHECK(r.segments >= 1);
    CHECK(r.segments <= 3);
    CHECK(r.patches == 3);
  }
  SECTION("a flat grid, where every affinity is 1") {
    Mesh mesh = test::plane_grid(20);
    describe(mesh);
    SegmentOptions o;
    o.segments = 4;
    o.patches = 40;
    const SegmentResult r = segment(mesh, o);
    check_partition(mesh);
    CHECK(r.segments >= 3);
    CHECK(r.segments <= 6);
  }
}

TEST_CASE("bad input and options are refused clearly") {
  Mesh mesh = test::icosphere(2);
  try {
    segment(mesh);
    FAIL("no exception");
  } catch (const MissingPropertyError& e) {
    CHECK(e.property() == "meshsal.zernike");
    CHECK(std::string(e.what()).find("meshsal-describe") != std::string::npos);
  }
  describe(mesh);
  SegmentOptions o;
  o.segments = 0;
  CHECK_THROWS_AS(segment(mesh, o), OptionError);
  o = SegmentOptions{};
  o.min_fragment = 2;
  CHECK_THROWS_AS(segment(mesh, o), OptionError);
  o = SegmentOptions{};
  o.diagonal_offset = 0;
  CHECK_THROWS_AS(segment(mesh, o), OptionError);
  CHECK_THROWS_AS(ncut_value(mesh, std::vector<int>(3, 0)), InputError);
}

TEST_CASE("meshsal-segment writes the properties and a coloured PLY") {
  const std::string exe = test::app("meshsal-segment"), describe_exe = test::app("meshsal-describe");
  if (!std::ifstream(exe) || !std::ifstream(describe_exe)) {
    WARN("SKIPPED: meshsal-segment or meshsal-describe is not built");
    return;
  }
  const std::string dir = test::temp_dir();
  const std::string in = dir + "/seg_in.om", out = dir + "/seg_out.om", ply = dir + "/seg.ply";
  Mesh mesh = test::icosphere(3);
  write_mesh(mesh, in);
  std::string msg;
  CHECK(test::run_command(exe + " " + in + " " + out + " 2>&1", &msg) == 65);
  CHECK(msg.find("meshsal-describe") != std::string::npos);
  REQUIRE(test::run_command(describe_exe + " " + in + " " + in) == 0);
  REQUIRE(test::run_command(exe + " --segments 8 --patches 50 --ply " + ply + " --color-by patch " +
                            in + " " + out) == 0);
  Mesh result;
  read_mesh(out, result);
  const auto [n_seg, n_patch] = check_partition(result);
  CHECK(n_seg >= 6);
  CHECK(n_patch >= 50);
  CHECK(props::find(result, props::zernike).has_value());
  std::ifstream f(ply, std::ios::binary);
  std::string header(200, '\0');
  f.read(&header[0], 200);
  CHECK(header.find("property uchar red") != std::string::npos);
}

TEST_CASE("vertex_rings are the one-rings in circulation order, for any thread count") {
  Mesh m = test::icosphere(5);  // 10 242 vertices: several of the parallel loop's chunks
  const auto a = m.add_vertex(Vec3(3, 0, 0)), b = m.add_vertex(Vec3(4, 0, 0)), c = m.add_vertex(Vec3(3, 1, 0));
  m.add_face(a, b, c);          // a second component
  m.add_vertex(Vec3(9, 9, 9));  // an isolated vertex
  std::vector<int> start, ring;
  vertex_rings(m, start, ring);
  REQUIRE(start.size() == m.n_vertices() + 1);
  for (auto v : m.vertices()) {
    std::vector<int> want;
    for (auto u : m.vv_range(v)) want.push_back(u.idx());
    const std::vector<int> got(ring.begin() + start[static_cast<std::size_t>(v.idx())],
                               ring.begin() + start[static_cast<std::size_t>(v.idx()) + 1]);
    CHECK(got == want);
  }
  CHECK(start.back() == static_cast<int>(ring.size()));
  CHECK(start[m.n_vertices()] - start[m.n_vertices() - 1] == 0);  // the isolated vertex
  std::vector<int> start1, ring1;
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
#endif
  vertex_rings(m, start1, ring1);
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  CHECK(start1 == start);
  CHECK(ring1 == ring);
}
