// Tests of meshsal/viewpoint.h and meshsal-viewpoint: the best view of a cube with one salient
// face, closed-form projected areas, determinism for any thread count, distinct --top views, the
// executable's JSON and its refusals.
#include "helpers.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>
#include <meshsal/render.h>
#include <meshsal/viewpoint.h>

#include <omp.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

using namespace meshsal;
namespace fs = std::filesystem;

namespace {

/// The cube [-1, 1]³, each face an n x n grid of squares (two triangles each), outward normals.
/// welded: faces share their border vertices (one closed manifold); else each face has its own.
Mesh grid_cube(int n, bool welded) {
  Mesh m;
  std::map<std::array<long, 3>, Mesh::VertexHandle> seen;
  auto vertex = [&](const Vec3& p) -> Mesh::VertexHandle {
    const std::array<long, 3> key = {std::lround(p[0] * 1e6), std::lround(p[1] * 1e6), std::lround(p[2] * 1e6)};
    if (welded) {
      auto it = seen.find(key);
      if (it != seen.end()) return it->second;
    }
    const auto v = m.add_vertex(p);
    if (welded) seen[key] = v;
    return v;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      Vec3 normal(0, 0, 0), u(0, 0, 0), w(0, 0, 0);
      normal[axis] = sign;
      u[(axis + 1) % 3] = 1;
      w = normal % u;  // u × w = normal: counter-clockwise seen from outside
      w = -w;
      std::vector<Mesh::VertexHandle> grid;
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
          grid.push_back(vertex(normal + (2.0 * i / n - 1) * u + (2.0 * j / n - 1) * w));
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const auto a = grid[j * (n + 1) + i], b = grid[j * (n + 1) + i + 1];
          const auto c = grid[(j + 1) * (n + 1) + i + 1], d = grid[(j + 1) * (n + 1) + i];
          m.add_face(a, b, c);
          m.add_face(a, c, d);
        }
    }
  return m;
}

/// 1 on the vertices of the cube's face whose outward normal is `normal`, 0 elsewhere. Welded,
/// the neighbouring faces' triangles along its border share its border vertices (a strip of
/// partial values, 2/3 of the map's integral beside the face's 4 at n = 12); `n` unwelded: only
/// the face's own vertices (grid_cube adds the faces' vertices face by face).
std::vector<double> face_map(const Mesh& m, const Vec3& normal, int unwelded_n = 0) {
  std::vector<double> map(m.n_vertices(), 0.0);
  if (unwelded_n > 0) {
    const std::size_t block = static_cast<std::size_t>(unwelded_n + 1) * (unwelded_n + 1);
    int face = 0;  // grid_cube's order: +x, -x, +y, -y, +z, -z
    for (int axis = 0; axis < 3; ++axis)
      if (std::abs(normal[axis]) > 0.5) face = 2 * axis + (normal[axis] > 0 ? 0 : 1);
    for (std::size_t i = face * block; i < (face + 1) * block; ++i) map[i] = 1.0;
    return map;
  }
  for (auto v : m.vertices())
    if (std::abs((m.point(v) | normal) - 1.0) < 1e-9) map[v.idx()] = 1.0;
  return map;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// ---- a small JSON reader: enough to check that the output is well formed -------------------------

struct Json {
  enum Kind { Null, Bool, Number, String, Array, Object } kind = Null;
  double number = 0;
  std::string text;
  std::vector<Json> items;
  std::vector<std::pair<std::string, Json>> members;
  const Json& operator[](const std::string& key) const {
    for (const auto& m : members)
      if (m.first == key) return m.second;
    FAIL("JSON object has no key " << key);
    return *this;
  }
  bool has(const std::string& key) const {
    for (const auto& m : members)
      if (m.first == key) return true;
    return false;
  }
  Vec3 vec3() const {
    REQUIRE(kind == Array);
    REQUIRE(items.size() == 3);
    return Vec3(items[0].number, items[1].number, items[2].number);
  }
};

struct JsonParser {
  const std::string& s;
  std::size_t i = 0;
  void ws() {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  }
  bool eat(char c) {
    ws();
    if (i < s.size() && s[i] == c) return ++i, true;
    return false;
  }
  std::string string() {
    if (!eat('"')) throw std::runtime_error("expected a string at " + std::to_string(i));
    std::string out;
    while (i < s.size() && s[i] != '"') {
      if (s[i] == '\\') {
        ++i;
        if (i >= s.size()) break;
        if (s[i] == 'u') i += 4, out += '?';
        else out += s[i];
        ++i;
      } else {
        if (static_cast<unsigned char>(s[i]) < 0x20) throw std::runtime_error("control character in a string");
        out += s[i++];
      }
    }
    if (i >= s.size()) throw std::runtime_error("unterminated string");
    ++i;
    return out;
  }
  Json value() {
    ws();
    if (i >= s.size()) throw std::runtime_error("unexpected end");
    Json j;
    const char c = s[i];
    if (c == '{') {
      ++i;
      j.kind = Json::Object;
      if (eat('}')) return j;
      do {
        std::string key = string();
        if (!eat(':')) throw std::runtime_error("expected ':'");
        j.members.emplace_back(key, value());
      } while (eat(','));
      if (!eat('}')) throw std::runtime_error("expected '}' at " + std::to_string(i));
    } else if (c == '[') {
      ++i;
      j.kind = Json::Array;
      if (eat(']')) return j;
      do j.items.push_back(value());
      while (eat(','));
      if (!eat(']')) throw std::runtime_error("expected ']' at " + std::to_string(i));
    } else if (c == '"') {
      j.kind = Json::String, j.text = string();
    } else if (s.compare(i, 4, "null") == 0) {
      i += 4;
    } else if (s.compare(i, 4, "true") == 0 || s.compare(i, 5, "false") == 0) {
      j.kind = Json::Bool, i += s[i] == 't' ? 4 : 5;
    } else {
      // JSON's number grammar: -? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?
      const std::size_t start = i;
      if (s[i] == '-') ++i;
      auto digits = [&] {
        const std::size_t d = i;
        while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
        return i > d;
      };
      if (i < s.size() && s[i] == '0') ++i;
      else if (!digits()) throw std::runtime_error("bad number at " + std::to_string(start));
      if (i < s.size() && s[i] == '.') {
        ++i;
        if (!digits()) throw std::runtime_error("bad fraction at " + std::to_string(start));
      }
      if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
        ++i;
        if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
        if (!digits()) throw std::runtime_error("bad exponent at " + std::to_string(start));
      }
      j.kind = Json::Number, j.number = std::stod(s.substr(start, i - start));
    }
    return j;
  }
};

/// Parses one JSON document (the whole text, trailing whitespace allowed); fails the test if it is
/// not well formed.
Json parse_json(const std::string& text) {
  JsonParser p{text};
  Json j;
  try {
    j = p.value();
    p.ws();
    if (p.i != text.size()) throw std::runtime_error("trailing characters at " + std::to_string(p.i));
  } catch (const std::exception& e) {
    FAIL("not well-formed JSON (" << e.what() << "): " << text);
  }
  return j;
}

void check_view_json(const Json& v) {
  REQUIRE(v.kind == Json::Object);
  for (const char* key : {"eye", "up", "visible_saliency", "visible_fraction", "azimuth", "elevation"})
    REQUIRE(v.has(key));
  const Vec3 eye = v["eye"].vec3(), up = v["up"].vec3();
  CHECK(eye.norm() == Approx(1.0).margin(1e-9));
  CHECK(up.norm() == Approx(1.0).margin(1e-9));
  CHECK(std::abs(eye | up) < 1e-9);
  CHECK(v["visible_saliency"].kind == Json::Number);
}

std::string write_cube_om(const std::string& name, const Vec3& salient) {
  Mesh m = grid_cube(8, true);
  const std::vector<double> map = face_map(m, salient);
  OpenMesh::VPropHandleT<float> h;
  m.add_property(h, "meshsal.saliency_chain");
  m.property(h).set_persistent(true);
  OpenMesh::VPropHandleT<int> hi;
  m.add_property(hi, "meshsal.segment");
  m.property(hi).set_persistent(true);
  for (auto v : m.vertices()) m.property(h, v) = static_cast<float>(map[v.idx()]), m.property(hi, v) = 1;
  const std::string path = test::temp_dir() + "/" + name;
  write_mesh(m, path);
  return path;
}

}  // namespace

TEST_CASE("a cube whose map is 1 on one face is seen face-on (within 10 degrees)", "[viewpoint]") {
  for (bool welded : {true, false}) {
    const Mesh cube = grid_cube(12, welded);
    for (const Vec3& normal : {Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(-1, 0, 0)}) {
      const ViewpointResult r = best_views(cube, face_map(cube, normal, welded ? 0 : 12));
      REQUIRE(r.views.size() == 1);
      INFO("welded " << welded << ", face " << normal << ", eye " << r.views[0].eye);
      CHECK(angle_degrees(r.views[0].eye, normal) <= 10.0);
      // face-on, the salient face's projected area is its area, 4: all of it is visible (welded:
      // and a little of the border strips, whose integral is 2/3)
      CHECK(r.total_saliency == Approx(welded ? 4.0 + 2.0 / 3 : 4.0));
      CHECK(r.views[0].visible_saliency == Approx(4.0).epsilon(0.03));
    }
  }
}

TEST_CASE("the visible saliency of a constant map is the projected area", "[viewpoint]") {
  const Mesh cube = grid_cube(6, true);
  const std::vector<double> ones(cube.n_vertices(), 1.0);
  ViewpointOptions o;
  o.resolution = 256;
  const std::vector<Vec3> eyes = {Vec3(1, 0, 0), Vec3(0, 0, -1), Vec3(1, 1, 1), Vec3(1, 1, 0)};
  const std::vector<double> v = visible_saliency(cube, ones, eyes, o);
  // the cube's shadow: a face (4), a face, a hexagon of area 4·√3, a rectangle 2 x 2√2
  CHECK(v[0] == Approx(4.0).epsilon(0.02));
  CHECK(v[1] == Approx(4.0).epsilon(0.02));
  CHECK(v[2] == Approx(4.0 * std::sqrt(3.0)).epsilon(0.02));
  CHECK(v[3] == Approx(4.0 * std::sqrt(2.0)).epsilon(0.02));
  // a map scaled by 3 scores 3 times as much; a zero map scores 0 everywhere
  std::vector<double> threes(cube.n_vertices(), 3.0), zeros(cube.n_vertices(), 0.0);
  CHECK(visible_saliency(cube, threes, {eyes[2]}, o)[0] == Approx(3 * v[2]).epsilon(1e-12));
  CHECK(visible_saliency(cube, zeros, {eyes[2]}, o)[0] == 0.0);
  // non-finite values count as 0
  std::vector<double> nans = ones;
  for (auto& x : nans) x = std::nan("");
  CHECK(visible_saliency(cube, nans, {eyes[0]}, o)[0] == 0.0);
}

TEST_CASE("visible vertices are those in front", "[viewpoint]") {
  const Mesh cube = grid_cube(6, true);
  ViewpointOptions o;
  o.resolution = 256;
  const std::vector<std::uint8_t> seen = visible_vertices(cube, Vec3(1, 0, 0), o);
  std::size_t front = 0, back = 0, front_total = 0;
  for (auto v : cube.vertices()) {
    const double x = cube.point(v)[0];
    if (x > 1 - 1e-9) front += seen[v.idx()], ++front_total;
    if (x < -1 + 1e-9 && std::abs(cube.point(v)[1]) < 0.99 && std::abs(cube.point(v)[2]) < 0.99)
      back += seen[v.idx()];
  }
  CHECK(front == front_total);
  CHECK(back == 0);
}

TEST_CASE("cameras follow meshsal::render's convention", "[viewpoint]") {
  for (UpAxis up : kUpAxes) {
    for (const Vec3& e : fibonacci_sphere(50)) {
      const View v = view_of(e, up);
      CHECK(angle_degrees(v.eye, e) < 1e-6);
      CHECK(v.up.norm() == Approx(1.0));
      CHECK(std::abs(v.up | v.eye) < 1e-12);
      CHECK(((v.up % v.eye) - v.right).norm() < 1e-12);  // right = up × eye
      CHECK((v.up | up_vector(up)) >= -1e-12);            // the projection of the up axis
      CHECK(v.elevation >= -90.0);
      CHECK(v.elevation <= 90.0);
      const RenderOptions ro = render_options_for(v, RenderOptions{}, up);
      CHECK(ro.views == 1);
      CHECK(ro.azimuth == v.azimuth);
    }
    // looking along the up axis: azimuth 0, up is -F (from above) or +F (from below)
    const View top = view_of(up_vector(up), up);
    CHECK(top.azimuth == 0.0);
    CHECK(top.elevation == 90.0);
    CHECK(std::abs(top.up | top.eye) < 1e-12);
  }
  // the default front camera: eye +z, up +y, right +x
  const View front = view_of(Vec3(0, 0, 1));
  CHECK((front.up - Vec3(0, 1, 0)).norm() < 1e-12);
  CHECK((front.right - Vec3(1, 0, 0)).norm() < 1e-12);
  const std::vector<Vec3> f = fibonacci_sphere(500);
  REQUIRE(f.size() == 500);
  for (const Vec3& d : f) CHECK(d.norm() == Approx(1.0));
}

TEST_CASE("the same bits with 1 and 2 threads", "[viewpoint]") {
  Mesh bunny;
  read_mesh(test::bundled_mesh(), bunny);
  // a map with a few bumps: the distance to two points
  std::vector<double> map(bunny.n_vertices());
  const Vec3 a = bunny.point(Mesh::VertexHandle(0)), b = bunny.point(Mesh::VertexHandle(4000));
  for (auto v : bunny.vertices())
    map[v.idx()] = std::exp(-((bunny.point(v) - a).sqrnorm() + 0.5 * (bunny.point(v) - b).sqrnorm()) * 100);
  ViewpointOptions o;
  o.candidates = 200;
  o.top = 3;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const ViewpointResult one = best_views(bunny, map, o);
  omp_set_num_threads(2);
  const ViewpointResult two = best_views(bunny, map, o);
  omp_set_num_threads(threads);
  REQUIRE(one.views.size() == two.views.size());
  REQUIRE(one.evaluations == two.evaluations);
  for (std::size_t k = 0; k < one.views.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      CHECK(same_bits(one.views[k].eye[i], two.views[k].eye[i]));
      CHECK(same_bits(one.views[k].up[i], two.views[k].up[i]));
    }
    CHECK(same_bits(one.views[k].visible_saliency, two.views[k].visible_saliency));
  }
}

TEST_CASE("the top views are pairwise at least min_angle apart, best first", "[viewpoint]") {
  Mesh bunny;
  read_mesh(test::bundled_mesh(), bunny);
  const std::vector<double> map = height_map(bunny, UpAxis::PosY);
  for (double min_angle : {30.0, 60.0}) {
    ViewpointOptions o;
    o.candidates = 100;
    o.resolution = 64;
    o.top = 4;
    o.min_angle = min_angle;
    const ViewpointResult r = best_views(bunny, map, o);
    REQUIRE(r.views.size() == 4);
    for (std::size_t i = 0; i < r.views.size(); ++i) {
      if (i > 0) CHECK(r.views[i].visible_saliency <= r.views[i - 1].visible_saliency);
      for (std::size_t j = 0; j < i; ++j) CHECK(angle_degrees(r.views[i].eye, r.views[j].eye) >= min_angle);
    }
  }
  // more views than the sphere holds that far apart: fewer, with a warning
  ViewpointOptions o;
  o.candidates = 50;
  o.resolution = 64;
  o.refine = false;
  o.top = 10;
  o.min_angle = 100;
  const ViewpointResult r = best_views(bunny, map, o);
  CHECK(r.views.size() >= 2);
  CHECK(r.views.size() < 10);
}

TEST_CASE("bad options and input are refused", "[viewpoint]") {
  const Mesh cube = grid_cube(2, true);
  const std::vector<double> map(cube.n_vertices(), 1.0);
  auto with = [](auto change) {
    ViewpointOptions o;
    change(o);
    return o;
  };
  CHECK_THROWS_AS(best_views(cube, map, with([](ViewpointOptions& o) { o.candidates = 0; })), OptionError);
  CHECK_THROWS_AS(best_views(cube, map, with([](ViewpointOptions& o) { o.resolution = 8; })), OptionError);
  CHECK_THROWS_AS(best_views(cube, map, with([](ViewpointOptions& o) { o.top = 0; })), OptionError);
  CHECK_THROWS_AS(best_views(cube, map, with([](ViewpointOptions& o) { o.min_angle = 180; })), OptionError);
  CHECK_THROWS_AS(best_views(cube, map, with([](ViewpointOptions& o) { o.min_angle = std::nan(""); })), OptionError);
  CHECK_THROWS_AS(best_views(cube, std::vector<double>(3, 1.0)), InputError);
  CHECK_THROWS_AS(visible_saliency(cube, map, {Vec3(0, 0, 0)}), OptionError);
  Mesh empty;
  empty.add_vertex(Vec3(0, 0, 0));
  CHECK_THROWS_AS(best_views(empty, {0.0}), InputError);
  Mesh bad = grid_cube(2, true);
  bad.set_point(Mesh::VertexHandle(0), Vec3(std::nan(""), 0, 0));
  CHECK_THROWS_AS(best_views(bad, map), InputError);
  CHECK_THROWS_WITH(vertex_map(cube, "nothing"), Catch::Contains("no vertex property 'nothing'"));
  Mesh ids = grid_cube(2, true);
  OpenMesh::VPropHandleT<int> h;
  ids.add_property(h, "ids");
  CHECK_THROWS_WITH(vertex_map(ids, "ids"), Catch::Contains("not a float per vertex"));
}

// ---- the executable ------------------------------------------------------------------------------

TEST_CASE("meshsal-viewpoint writes the view and its JSON", "[viewpoint]") {
  const std::string exe = test::app("meshsal-viewpoint");
  if (!fs::exists(exe)) {
    WARN("SKIPPED: meshsal-viewpoint is not built");
    return;
  }
  const std::string om = write_cube_om("viewpoint_cube.om", Vec3(0, 0, -1));
  const std::string png = test::temp_dir() + "/viewpoint_cube.png";
  std::string out;
  REQUIRE(test::run_command(exe + " " + om + " " + png + " -p meshsal.saliency_chain --json --width 200 --height 160 -q", &out) == 0);
  const Json one = parse_json(out);
  check_view_json(one);
  CHECK(angle_degrees(one["eye"].vec3(), Vec3(0, 0, -1)) <= 10.0);
  CHECK(one["property"].text == "meshsal.saliency_chain");
  const Image image = read_png(png);
  CHECK(image.width == 200);
  CHECK(image.height == 160);
  // the same bits with one thread (JSON and picture)
  std::string again;
  const std::string png1 = test::temp_dir() + "/viewpoint_cube1.png";
  REQUIRE(test::run_command(exe + " " + om + " " + png1 + " -p meshsal.saliency_chain --json --width 200 --height 160 -q -j 1", &again) == 0);
  CHECK(again == out);
  CHECK(read_png(png1).rgb == image.rgb);
  // --shaded: another picture of the same view
  REQUIRE(test::run_command(exe + " " + om + " " + png1 + " -p meshsal.saliency_chain --shaded --width 200 --height 160 -q") == 0);
  CHECK(read_png(png1).rgb != image.rgb);

  // --top K: a JSON list of K distinct views, and a contact sheet
  const std::string sheet = test::temp_dir() + "/viewpoint_sheet.png";
  REQUIRE(test::run_command(exe + " " + om + " " + sheet + " -p meshsal.saliency_chain --json --top 3 --min-angle 40 --width 300 --height 240 -q", &out) == 0);
  const Json list = parse_json(out);
  REQUIRE(list.kind == Json::Array);
  REQUIRE(list.items.size() == 3);
  for (const Json& v : list.items) check_view_json(v);
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < i; ++j)
      CHECK(angle_degrees(list.items[i]["eye"].vec3(), list.items[j]["eye"].vec3()) >= 40.0);
  CHECK(list.items[0]["visible_saliency"].number >= list.items[1]["visible_saliency"].number);
  CHECK(read_png(sheet).width == 300);
  // --top 1 is a list of one
  REQUIRE(test::run_command(exe + " " + om + " " + sheet + " -p meshsal.saliency_chain --json --top 1 -q --width 64 --height 64", &out) == 0);
  const Json single = parse_json(out);
  REQUIRE(single.kind == Json::Array);
  CHECK(single.items.size() == 1);
}

TEST_CASE("meshsal-viewpoint computes the map with the whole job when the input lacks it", "[viewpoint]") {
  const std::string exe = test::app("meshsal-viewpoint");
  if (!fs::exists(exe)) {
    WARN("SKIPPED: meshsal-viewpoint is not built");
    return;
  }
  std::string out;
  const std::string png = test::temp_dir() + "/viewpoint_bunny.png";
  REQUIRE(test::run_command(exe + " " + test::bundled_mesh() + " " + png +
                                " --json --candidates 100 --width 120 --height 100 -q",
                            &out) == 0);
  const Json v = parse_json(out);
  check_view_json(v);
  CHECK(v["property"].text == "meshsal.saliency");
  CHECK(v["visible_fraction"].number > 0.0);
  CHECK(v["visible_fraction"].number <= 1.0);
}

TEST_CASE("meshsal-viewpoint refuses bad input with one line and the right code", "[viewpoint]") {
  const std::string exe = test::app("meshsal-viewpoint");
  if (!fs::exists(exe)) {
    WARN("SKIPPED: meshsal-viewpoint is not built");
    return;
  }
  const std::string om = write_cube_om("viewpoint_refuse.om", Vec3(1, 0, 0));
  const std::string png = test::temp_dir() + "/viewpoint_refuse.png";
  const std::string missing = test::temp_dir() + "/viewpoint_missing.obj";
  const std::string garbage = test::temp_dir() + "/viewpoint_garbage.obj";
  test::write_text(garbage, "v 0 0 0\nv 1 0 0\nf 1 2\n");
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {om + " " + png + " -p meshsal.saliency_chain --candidates 0", 64, "--candidates must be"},
      {om + " " + png + " -p meshsal.saliency_chain --top 0", 64, "--top must be"},
      {om + " " + png + " -p meshsal.saliency_chain --resolution 8", 64, "--resolution must be"},
      {om + " " + png + " -p meshsal.saliency_chain --min-angle 200", 64, "--min-angle must be"},
      {om + " " + test::temp_dir() + "/x.txt -p meshsal.saliency_chain", 64, "OUTPUT must be a .png"},
      {om + " - -p meshsal.saliency_chain --json", 64, "--json prints on stdout"},
      {om + " " + png + " -p meshsal.saliency_chain --azimuth 30", 64, "--azimuth is not an option of meshsal-viewpoint"},
      {om + " " + png + " -p meshsal.saliency_chain --views 3", 64, "--views is not an option"},
      {om + " " + png + " -p meshsal.saliency_chain --render x.png", 64, "--render is not an option"},
      {om + " " + png + " -p meshsal.saliency_chain --top 64 --width 64 --height 64", 64, "raise --width/--height"},
      {om + " " + png + " -p nothing", 65, "no vertex property 'nothing' (vertex properties present: "},
      {om + " " + png + " -p meshsal.segment", 65, "not a float per vertex"},
      {om + " " + png + " -p ''", 64, "--property must name the map"},
      {garbage + " " + png, 65, ""},
      {missing + " " + png, 74, ""},
  };
  for (const Case& c : cases) {
    std::string err;
    INFO(c.args);
    CHECK(test::run_command(exe + " " + c.args + " 2>&1 >/dev/null", &err) == c.code);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    CHECK_THAT(err, Catch::StartsWith("meshsal-viewpoint: "));
    CHECK_THAT(err, Catch::Contains(c.message));
  }
  CHECK_FALSE(fs::exists(png));
}

TEST_CASE("meshsal-viewpoint --help names each flag once, with its defaults", "[viewpoint]") {
  const std::string exe = test::app("meshsal-viewpoint");
  if (!fs::exists(exe)) {
    WARN("SKIPPED: meshsal-viewpoint is not built");
    return;
  }
  std::string help;
  REQUIRE(test::run_command(exe + " --help", &help) == 0);
  for (const char* s : {"--json", "--top", "--candidates", "--min-angle", "--resolution", "--no-refine",
                        "--shaded", "--property", "500", "meshsal.saliency", "--up"})
    CHECK_THAT(help, Catch::Contains(s));
  for (const char* s : {"--azimuth", "--elevation", "--views", "--render "}) CHECK_THAT(help, !Catch::Contains(s));
  std::istringstream lines(help);
  std::set<std::string> flags;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::string first;
    words >> first;
    if (first.rfind("--", 0) != 0 && first.rfind("-", 0) != 0) continue;
    std::string name = first.substr(0, first.find_first_of(" ="));
    const auto comma = name.find(',');
    if (comma != std::string::npos) name = name.substr(comma + 1);
    INFO(name);
    CHECK(flags.insert(name).second);
  }
}
