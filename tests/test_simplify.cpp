// Saliency-guided simplification (meshsal/simplify.h) and meshsal-simplify.
#include "helpers.h"

#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>
#include <meshsal/simplify.h>

#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sys/stat.h>
#include <vector>

using namespace meshsal;
using namespace meshsal::test;

namespace {

using Tri = std::array<int, 3>;

Tri canonical(Tri t) {  // rotate so that the smallest index comes first (orientation kept)
  while (t[0] != std::min({t[0], t[1], t[2]})) t = {t[1], t[2], t[0]};
  return t;
}

// The output's faces as triples of input file vertices, in face order.
std::vector<Tri> faces_in_input_indices(const Mesh& out, const SimplifyResult& r) {
  auto hs = *props::find(out, props::source_vertex);
  std::vector<Tri> faces;
  for (auto f : out.faces()) {
    Tri t{};
    int k = 0;
    for (auto v : out.fv_range(f)) t[k++] = r.kept[out.property(hs, v)];
    faces.push_back(canonical(t));
  }
  return faces;
}

// A sphere with a little deterministic noise (so that no two collapses cost the same).
Mesh bumpy_sphere(int levels) {
  Mesh m = icosphere(levels);
  for (auto v : m.vertices()) {
    const Vec3 p = m.point(v);
    const double bump = 1.0 + 0.02 * std::sin(7 * p[0] + 3 * p[1]) * std::cos(5 * p[2] - 2 * p[0]);
    m.set_point(v, p * bump);
  }
  return m;
}

void set_map(Mesh& m, const std::function<float(const Vec3&)>& f) {
  auto h = props::get_or_add(m, props::saliency);
  for (auto v : m.vertices()) m.property(h, v) = f(m.point(v));
}

double face_area(const Mesh& m, Mesh::FaceHandle f) {
  auto it = m.cfv_iter(f);
  const Vec3 a = m.point(*it), b = m.point(*++it), c = m.point(*++it);
  return 0.5 * ((b - a) % (c - a)).norm();
}

std::size_t boundary_edges(const Mesh& m) {
  std::size_t n = 0;
  for (auto e : m.edges()) n += m.is_boundary(e);
  return n;
}

bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

}  // namespace

TEST_CASE("simplify: face counts as asked, by count and by ratio") {
  for (int target : {2000, 1001, 300, 50}) {
    Mesh m = bumpy_sphere(4);  // 5120 faces, closed: face counts stay even
    SimplifyOptions o;
    o.faces = target;
    o.saliency_weight = 0.0;
    const SimplifyResult r = simplify(m, o);
    INFO("target " << target);
    CHECK(r.target_faces == target);
    CHECK(static_cast<int>(m.n_faces()) == r.output_faces);
    CHECK(r.output_faces <= target);
    CHECK(r.output_faces >= target - 1);
    CHECK(r.reached);
  }
  Mesh m = bumpy_sphere(4);  // 5120 faces
  SimplifyOptions o;
  o.ratio = 0.05;  // round(256) faces
  o.saliency_weight = 0.0;
  const SimplifyResult r = simplify(m, o);
  CHECK(r.target_faces == 256);
  CHECK((r.output_faces == 256 || r.output_faces == 255));
  // an open mesh: a boundary collapse removes one face, so any count is reachable
  Mesh g = plane_grid(30);  // 1800 faces
  o = SimplifyOptions{};
  o.faces = 333;
  o.saliency_weight = 0.0;
  CHECK(simplify(g, o).output_faces >= 332);
  CHECK(g.n_faces() <= 333);
}

TEST_CASE("simplify: the output is manifold, closed where the input was, with positive areas") {
  Mesh m = bumpy_sphere(5);
  set_map(m, [](const Vec3& p) { return float(0.5 + 0.5 * p[1]); });
  SimplifyOptions o;
  o.ratio = 0.02;
  const SimplifyResult r = simplify(m, o);
  REQUIRE(r.output_faces > 0);
  CHECK(m.n_vertices() == static_cast<std::size_t>(r.output_vertices));
  CHECK(boundary_edges(m) == 0);
  const long euler = long(m.n_vertices()) - long(m.n_edges()) + long(m.n_faces());
  CHECK(euler == 2);  // still a sphere
  double min_area = std::numeric_limits<double>::infinity();
  for (auto f : m.faces()) min_area = std::min(min_area, face_area(m, f));
  CHECK(min_area > 0.0);
  for (auto v : m.vertices()) CHECK(m.is_manifold(v));
  // every kept vertex is an input vertex at its input position (halfedge collapses move none)
  Mesh in = bumpy_sphere(5);
  for (int i = 0; i < r.output_vertices; ++i)
    CHECK((m.point(Mesh::VertexHandle(i)) - in.point(Mesh::VertexHandle(r.kept[i]))).norm() == 0.0);
  // and no face turned over: each output face faces away from the centre, as the sphere's do
  for (auto f : m.faces()) {
    auto it = m.cfv_iter(f);
    const Vec3 a = m.point(*it), b = m.point(*++it), c = m.point(*++it);
    CHECK((((b - a) % (c - a)) | (a + b + c)) > 0.0);
  }
}

TEST_CASE("simplify: W = 0 is OpenMesh's plain quadric decimation, face for face") {
  auto check_same = [](Mesh input, int target) {
    Mesh ref = input;
    // the reference: DecimaterT with ModQuadricT (priority) and ModNormalFlippingT
    ref.request_vertex_status();
    ref.request_edge_status();
    ref.request_halfedge_status();
    ref.request_face_status();
    ref.request_face_normals();
    ref.update_face_normals();
    std::vector<Tri> expected;
    {
      OpenMesh::Decimater::DecimaterT<Mesh> dec(ref);
      OpenMesh::Decimater::ModQuadricT<Mesh>::Handle hq;
      OpenMesh::Decimater::ModNormalFlippingT<Mesh>::Handle hn;
      dec.add(hq);
      dec.add(hn);
      REQUIRE(dec.initialize());
      dec.decimate_to_faces(0, static_cast<std::size_t>(target));
    }
    for (auto f : ref.faces()) {
      if (ref.status(f).deleted()) continue;
      Tri t{};
      int k = 0;
      for (auto v : ref.fv_range(f)) t[k++] = v.idx();
      expected.push_back(canonical(t));
    }
    Mesh m = input;
    SimplifyOptions o;
    o.faces = target;
    o.saliency_weight = 0.0;
    const SimplifyResult r = simplify(m, o);
    const std::vector<Tri> got = faces_in_input_indices(m, r);
    REQUIRE(got.size() == expected.size());
    CHECK(got == expected);
  };
  SECTION("a bumpy sphere") { check_same(bumpy_sphere(4), 600); }
  SECTION("the bundled bunny (open, 8000 vertices)") {
    Mesh bunny;
    read_mesh(bundled_mesh(), bunny);
    check_same(bunny, 1500);
  }
  SECTION("a map present but W = 0 changes nothing") {
    Mesh s = bumpy_sphere(4);
    set_map(s, [](const Vec3& p) { return float(p[2] > 0); });
    check_same(s, 800);
  }
}

TEST_CASE("simplify: the salient half of a sphere keeps clearly more vertices") {
  // map 1 on z > 0, 0 on z < 0 (the equator vertices, z = 0, count as neither half)
  auto halves = [](double w, double ratio) {
    Mesh m = icosphere(5);  // 10242 vertices
    set_map(m, [](const Vec3& p) { return float(p[2] > 0); });
    Mesh in = m;
    SimplifyOptions o;
    o.ratio = ratio;
    o.saliency_weight = w;
    const SimplifyResult r = simplify(m, o);
    int top = 0, bottom = 0;
    for (int s : r.kept) {
      const double z = in.point(Mesh::VertexHandle(s))[2];
      top += z > 1e-9, bottom += z < -1e-9;
    }
    // the map follows the kept vertices
    auto h = *props::find(m, props::saliency);
    for (int i = 0; i < r.output_vertices; ++i)
      CHECK(m.property(h, Mesh::VertexHandle(i)) ==
            float(in.point(Mesh::VertexHandle(r.kept[i]))[2] > 0));
    return std::make_pair(top, bottom);
  };
  const auto [top0, bottom0] = halves(0.0, 0.1);
  const auto [top, bottom] = halves(10.0, 0.1);
  UNSCOPED_INFO("W = 0: " << top0 << " / " << bottom0 << ", W = 10: " << top << " / " << bottom);
  // measured: W = 0: 515 / 505, W = 10: 734 / 292 (2.5 times); asserted: within 20 % at W = 0,
  // and at least twice as many at W = 10
  CHECK(std::abs(top0 - bottom0) <= 0.2 * (top0 + bottom0) / 2);
  CHECK(top >= 2 * bottom);
}

TEST_CASE("simplify: --keep-boundary keeps every boundary vertex") {
  Mesh g = plane_grid(40);
  for (auto v : g.vertices()) {  // a gentle bump, so that the quadrics are not all zero
    Vec3 p = g.point(v);
    p[2] = 0.1 * std::sin(6 * p[0]) * std::sin(5 * p[1]);
    g.set_point(v, p);
  }
  std::set<int> boundary;
  for (auto v : g.vertices())
    if (g.is_boundary(v)) boundary.insert(v.idx());
  const std::size_t edges = boundary_edges(g);
  SimplifyOptions o;
  o.ratio = 0.1;
  o.saliency_weight = 0.0;
  o.keep_boundary = true;
  Mesh m = g;
  const SimplifyResult r = simplify(m, o);
  CHECK(r.locked == static_cast<int>(boundary.size()));
  const std::set<int> kept(r.kept.begin(), r.kept.end());
  for (int b : boundary) CHECK(kept.count(b) == 1);
  CHECK(boundary_edges(m) == edges);
  // without it, the boundary is simplified too
  Mesh m2 = g;
  o.keep_boundary = false;
  simplify(m2, o);
  CHECK(boundary_edges(m2) < edges);
}

TEST_CASE("simplify: a non-manifold spot stays where it is, and reads back the same") {
  // two spheres touching at one vertex: the second's faces use the first's vertex there
  Mesh a = icosphere(3), b = icosphere(3);
  const int na = static_cast<int>(a.n_vertices());
  const Vec3 top = a.point(Mesh::VertexHandle(0));
  const Vec3 shift = top * 2.0;  // b's antipode of its vertex 0 lands on a's vertex 0
  const std::string obj = temp_dir() + "/simplify_pinch.obj";
  {
    std::ofstream f(obj);
    for (auto v : a.vertices()) f << "v " << a.point(v)[0] << " " << a.point(v)[1] << " " << a.point(v)[2] << "\n";
    // b's vertex whose point is -top becomes a's vertex 0
    int pinch = -1;
    for (auto v : b.vertices())
      if ((b.point(v) + top).norm() < 1e-9) pinch = v.idx();
    REQUIRE(pinch >= 0);
    std::vector<int> id(b.n_vertices());
    int next = na;
    for (auto v : b.vertices()) {
      if (v.idx() == pinch) {
        id[v.idx()] = 0;
        continue;
      }
      const Vec3 p = b.point(v) + shift;
      f << "v " << p[0] << " " << p[1] << " " << p[2] << "\n";
      id[v.idx()] = next++;
    }
    for (auto fa : a.faces()) {
      f << "f";
      for (auto v : a.fv_range(fa)) f << " " << v.idx() + 1;
      f << "\n";
    }
    for (auto fb : b.faces()) {
      f << "f";
      for (auto v : b.fv_range(fb)) f << " " << id[v.idx()] + 1;
      f << "\n";
    }
  }
  Mesh m;
  ReadReport rep;
  read_mesh(obj, m, &rep);
  REQUIRE(rep.duplicated_vertices > 0);
  const std::size_t copies_in = m.n_vertices() - source_vertex_count(m);
  SimplifyOptions o;
  o.ratio = 0.1;
  o.saliency_weight = 0.0;
  const SimplifyResult r = simplify(m, o);
  CHECK(std::find(r.kept.begin(), r.kept.end(), 0) != r.kept.end());  // the pinch is kept
  CHECK(m.n_vertices() - source_vertex_count(m) == copies_in);        // and still a spot
  CHECK(r.kept.size() == source_vertex_count(m));
  CHECK(r.locked >= 2);
  // written as a file (each output vertex once, the spot folded) and read back: the same mesh
  const std::string ply = temp_dir() + "/simplify_pinch.ply";
  write_ply(m, ply, PlyExport{});
  Mesh back;
  read_mesh(ply, back, &rep);
  CHECK(back.n_vertices() == m.n_vertices());
  CHECK(back.n_faces() == m.n_faces());
  CHECK(source_vertex_count(back) == source_vertex_count(m));
}

TEST_CASE("simplify: bad options, impossible targets and bad maps are refused") {
  Mesh base = icosphere(2);  // 320 faces
  auto run = [&](const SimplifyOptions& o) {
    Mesh m = base;
    simplify(m, o);
  };
  SimplifyOptions o;
  o.saliency_weight = 0.0;
  o.faces = 321;
  CHECK_THROWS_WITH(run(o), Catch::Contains("exceeds the mesh's 320 faces"));
  CHECK_THROWS_AS(run(o), InputError);
  o.faces = -1;
  CHECK_THROWS_AS(run(o), OptionError);
  o.faces = 0;
  for (double ratio : {0.0, -0.5, 1.5, std::nan("")}) {
    o.ratio = ratio;
    CHECK_THROWS_AS(run(o), OptionError);
  }
  o.ratio = 1.0;
  Mesh same = base;
  CHECK(simplify(same, o).output_faces == 320);  // ratio 1: nothing to do
  o.ratio = 0.5;
  for (double w : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    o.saliency_weight = w;
    CHECK_THROWS_AS(run(o), OptionError);
  }
  o.saliency_weight = 10.0;  // the map is needed now
  CHECK_THROWS_AS(run(o), MissingPropertyError);
  CHECK_THROWS_WITH(run(o), Catch::Contains("meshsal.saliency"));
  set_map(base, [](const Vec3& p) { return float(p[0]); });
  CHECK_NOTHROW(run(o));
  base.property(*props::find(base, props::saliency), Mesh::VertexHandle(7)) = std::nanf("");
  CHECK_THROWS_AS(run(o), InputError);
  CHECK_THROWS_WITH(run(o), Catch::Contains("not finite"));
  o.saliency_weight = 0.0;  // a carried map is checked too
  CHECK_THROWS_AS(run(o), InputError);
  // an unreachable target: as far as the constraints allow, with reached = false
  Mesh small = icosphere(1);
  o = SimplifyOptions{};
  o.saliency_weight = 0.0;
  o.faces = 1;
  const SimplifyResult r = simplify(small, o);
  CHECK_FALSE(r.reached);
  CHECK(r.output_faces >= 4);
}

// ---- the executable ------------------------------------------------------------------------------

namespace {
const std::string kQuiet = " 2>/dev/null";
std::string simplify_app() { return app("meshsal-simplify"); }
}  // namespace

#define MESHSAL_REQUIRE_APP()                                                              \
  do {                                                                                     \
    if (!file_exists(simplify_app())) {                                                    \
      WARN("SKIPPED: " << simplify_app() << " is not built (cmake --build build --target " \
                       "meshsal-simplify)");                                               \
      return;                                                                              \
    }                                                                                      \
  } while (0)

TEST_CASE("meshsal-simplify: a .om with a map, to every output format") {
  MESHSAL_REQUIRE_APP();
  Mesh m = bumpy_sphere(4);
  set_map(m, [](const Vec3& p) { return float(p[2] > 0); });
  const std::string om = temp_dir() + "/simplify_in.om";
  write_mesh(m, om);
  std::string out;
  const std::string base = simplify_app() + " " + om + " ";
  for (const char* ext : {"obj", "off", "ply", "om"}) {
    const std::string path = temp_dir() + "/simplify_out." + ext;
    INFO(ext);
    REQUIRE(run_command(base + path + " --faces 1000" + kQuiet, &out) == 0);
    CHECK(out.empty());  // stdout only carries mesh bytes when OUTPUT is -
    Mesh r;
    read_mesh(path, r);
    CHECK(r.n_faces() <= 1000);
    CHECK(r.n_faces() >= 999);
    if (std::string(ext) == "om" || std::string(ext) == "ply") {
      // .om: the map itself; .ply: the map as quality (read back by meshsal's reader? positions
      // only), so check the .om's values and the .ply's header
      if (std::string(ext) == "om") {
        auto h = props::find(r, props::saliency);
        REQUIRE(h);
        CHECK(!run_record(r, "simplify").empty());
      } else {
        std::ifstream f(path, std::ios::binary);
        std::string header;
        std::getline(f, header, '\0');
        CHECK_THAT(header.substr(0, 400), Catch::Contains("property float quality"));
      }
    }
  }
  // - : .om bytes on stdout, the same as the file
  std::string piped;
  REQUIRE(run_command(base + "- --faces 1000" + kQuiet, &piped) == 0);
  std::ifstream f(temp_dir() + "/simplify_out.om", std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  CHECK(piped == file);
  // the guided result differs from the plain one
  std::string plain;
  REQUIRE(run_command(base + "- --faces 1000 --saliency-weight 0" + kQuiet, &plain) == 0);
  CHECK(plain != piped);
}

TEST_CASE("meshsal-simplify: computes the map with the whole job when the input has none") {
  MESHSAL_REQUIRE_APP();
  const std::string out = temp_dir() + "/simplify_bunny.om";
  std::string err;
  REQUIRE(run_command(simplify_app() + " " + bundled_mesh() + " " + out + " --ratio 0.1 -v 2>&1 >/dev/null",
                      &err) == 0);
  CHECK_THAT(err, Catch::Contains("computing it"));
  Mesh r;
  read_mesh(out, r);
  CHECK(props::find(r, props::saliency));
  CHECK(r.n_faces() <= 1591);
  CHECK(r.n_faces() >= 1589);
}

TEST_CASE("meshsal-simplify: bad input and impossible targets, one line and the exit code") {
  MESHSAL_REQUIRE_APP();
  Mesh m = icosphere(2);  // 320 faces
  set_map(m, [](const Vec3& p) { return float(p[0]); });
  const std::string om = temp_dir() + "/simplify_bad_in.om";
  write_mesh(m, om);
  m.property(*props::find(m, props::saliency), Mesh::VertexHandle(3)) = std::nanf("");
  const std::string nan_om = temp_dir() + "/simplify_nan.om";
  write_mesh(m, nan_om);
  const std::string out = temp_dir() + "/simplify_bad_out.obj";
  std::string err;
  auto code = [&](const std::string& args) {
    return run_command(simplify_app() + " " + args + " 2>&1 >/dev/null", &err);
  };
  auto one_line = [&] {
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    CHECK_THAT(err, Catch::StartsWith("meshsal-simplify: "));
  };
  CHECK(code(om + " " + out + " --faces 0") == 64);
  CHECK_THAT(err, Catch::Contains("--faces must be at least 1"));
  one_line();
  CHECK(code(om + " " + out + " --ratio 1.5") == 64);
  CHECK_THAT(err, Catch::Contains("--ratio must be between 0 and 1"));
  one_line();
  CHECK(code(om + " " + out + " --ratio 0") == 64);
  CHECK_THAT(err, Catch::Contains("--ratio must be a positive number"));
  one_line();
  CHECK(code(om + " " + out + " --faces 10 --ratio 0.5") == 64);
  one_line();
  CHECK(code(om + " " + out + " --saliency-weight -1") == 64);
  one_line();
  CHECK(code(om + " " + temp_dir() + "/simplify_bad.txt") == 64);
  CHECK_THAT(err, Catch::Contains("OUTPUT must end in .obj, .off, .ply or .om"));
  one_line();
  CHECK(code(om + " " + out + " --faces 321") == 65);
  CHECK_THAT(err, Catch::Contains("exceeds the mesh's 320 faces"));
  one_line();
  CHECK(code(nan_om + " " + out) == 65);
  CHECK_THAT(err, Catch::Contains("meshsal.saliency"));
  one_line();
  const std::string garbage = temp_dir() + "/simplify_garbage.obj";
  write_text(garbage, "this is not a mesh\n");
  CHECK(code(garbage + " " + out) == 65);
  one_line();
  CHECK(code(temp_dir() + "/simplify_absent.obj " + out) == 74);
  one_line();
  CHECK_FALSE(file_exists(out));  // nothing written by any refused run
}

TEST_CASE("simplify: a stale meshsal.source_vertex (a mesh edited after reading) is ignored") {
  Mesh m = bumpy_sphere(3);
  auto hs = props::get_or_add(m, props::source_vertex);
  for (auto v : m.vertices()) m.property(hs, v) = 0;  // not what the contract says
  m.property(props::get_or_add(m, props::source_vertex_count)) = 10;
  SimplifyOptions o;
  o.faces = 200;
  o.saliency_weight = 0.0;
  const SimplifyResult r = simplify(m, o);
  CHECK(r.output_faces >= 199);
  CHECK(r.output_faces <= 200);
  CHECK(r.locked == 0);
  CHECK(source_vertex_count(m) == m.n_vertices());
}
