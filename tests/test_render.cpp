// Tests of meshsal/render.h: pixels of scenes whose picture is known, real meshes to PNG, bad input.
#include "helpers.h"

#include <meshsal/colormap.h>
#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>
#include <meshsal/render.h>

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>

using namespace meshsal;

namespace {

/// Adds a triangle whose three vertices carry `value` in the float property "value".
void add_triangle(Mesh& m, const std::array<Vec3, 3>& corners, float value) {
  OpenMesh::VPropHandleT<float> h;
  if (!m.get_property_handle(h, "value")) m.add_property(h, "value");
  std::vector<Mesh::VertexHandle> vs;
  for (const Vec3& p : corners) {
    vs.push_back(m.add_vertex(p));
    m.property(h, vs.back()) = value;
  }
  m.add_face(vs);
}

/// One orthographic front view (camera on +z, y up) that frames the unit sphere about the origin:
/// pixel (i, j) of a W x H image shows x = (i + 1/2 - W/2) / s, y = (H/2 - j - 1/2) / s, with
/// s = min(W, H) / 2 pixels per unit.
RenderOptions front_orthographic(int w, int h) {
  RenderOptions o;
  o.width = w, o.height = h;
  o.views = 1, o.azimuth = 0, o.elevation = 0;
  o.orthographic = true;
  o.frame_center = Vec3(0, 0, 0), o.frame_radius = 1.0;
  o.supersample = 1;
  o.labels = false, o.colorbar = false;
  return o;
}

/// Signed distance in pixels from the pixel centre to the triangle's nearest edge (positive inside).
double inside_distance(const std::array<Vec3, 3>& t, double x, double y, double scale) {
  const double area = (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[1][1] - t[0][1]) * (t[2][0] - t[0][0]);
  double d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const Vec3& a = t[k];
    const Vec3& b = t[(k + 1) % 3];
    const double e = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
    const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
    d = std::min(d, (area > 0 ? e : -e) / len * scale);
  }
  return d;
}

std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

bool is_background(const Image& im, int x, int y, RGB bg) { return im.pixel(x, y) == bg; }

}  // namespace

TEST_CASE("a triangle of known colour covers exactly the pixels inside it", "[render]") {
  const std::array<Vec3, 3> tri = {Vec3(-0.8, -0.6, 0), Vec3(0.7, -0.5, 0), Vec3(0.1, 0.8, 0)};
  Mesh m;
  add_triangle(m, tri, 0.5f);
  RenderOptions o = front_orthographic(100, 80);
  o.property = "value";
  o.range_min = 0, o.range_max = 1;
  o.background = {10, 20, 30};
  // Face-on under the headlight the shading is 1: the pixels have the colour map's colour exactly.
  const RGB expected = colormap(ColorMap::Viridis, 0.5);
  const Image im = render(m, o);
  REQUIRE(im.width == 100);
  REQUIRE(im.height == 80);
  const double s = 40.0;
  int inside = 0, outside = 0;
  for (int j = 0; j < im.height; ++j)
    for (int i = 0; i < im.width; ++i) {
      const double d = inside_distance(tri, (i + 0.5 - 50) / s, (40 - j - 0.5) / s, s);
      if (d > 0.01) {
        ++inside;
        REQUIRE(im.pixel(i, j) == expected);
      } else if (d < -0.01) {
        ++outside;
        REQUIRE(is_background(im, i, j, o.background));
      }
    }
  // The triangle's area is 0.935 unit² = 1496 pixels.
  CHECK(inside > 1400);
  CHECK(outside > 6000);
}

TEST_CASE("a nearer triangle hides a farther one whatever the drawing order", "[render]") {
  const std::array<Vec3, 3> far = {Vec3(-0.9, -0.9, -0.5), Vec3(0.9, -0.9, -0.5), Vec3(0, 0.9, -0.5)};
  const std::array<Vec3, 3> near = {Vec3(-0.3, -0.3, 0.5), Vec3(0.3, -0.3, 0.5), Vec3(0, 0.3, 0.5)};
  for (bool near_first : {false, true})
    for (bool orthographic : {true, false}) {
      Mesh m;
      if (near_first) add_triangle(m, near, 1.0f);
      add_triangle(m, far, 0.0f);
      if (!near_first) add_triangle(m, near, 1.0f);
      RenderOptions o = front_orthographic(100, 100);
      o.orthographic = orthographic;
      o.property = "value";
      o.range_min = 0, o.range_max = 1;
      o.ambient = 1.0;  // no shading at all: colours are the map's, also under perspective
      const Image im = render(m, o);
      CAPTURE(near_first, orthographic);
      CHECK(im.pixel(50, 50) == colormap(ColorMap::Viridis, 1.0));   // the near one in front
      CHECK(im.pixel(50, 85) == colormap(ColorMap::Viridis, 0.0));   // only the far one here
      CHECK(im.pixel(2, 2) == o.background);
    }
}

TEST_CASE("non-finite values are drawn gray", "[render]") {
  Mesh m;
  add_triangle(m, {Vec3(-1, -1, 0), Vec3(1, -1, 0), Vec3(0, 1, 0)},
               std::numeric_limits<float>::quiet_NaN());
  RenderOptions o = front_orthographic(64, 64);
  o.property = "value";
  CHECK(render(m, o).pixel(32, 40) == RGB{128, 128, 128});
}

TEST_CASE("the colour bar's ends have the colour map's end colours", "[render]") {
  Mesh m = test::icosphere(2);
  auto h = props::get_or_add(m, props::saliency);
  for (auto v : m.vertices()) m.property(h, v) = static_cast<float>(m.point(v)[1]);
  for (ColorMap map : {ColorMap::Viridis, ColorMap::Magma, ColorMap::Turbo, ColorMap::Gray}) {
    RenderOptions o;
    o.width = 600, o.height = 450;
    o.property = props::saliency.name;
    o.map = map;
    const Image im = render(m, o);
    const RenderLayout layout = render_layout(o, true);
    const PixelRect bar = layout.colorbar;
    REQUIRE(bar.width > 100);
    REQUIRE(bar.height > 0);
    const int y = bar.y + bar.height / 2;
    CAPTURE(colormap_name(map));
    CHECK(im.pixel(bar.x, y) == colormap(map, 0.0));
    CHECK(im.pixel(bar.x + bar.width - 1, y) == colormap(map, 1.0));
    CHECK(im.pixel(bar.x + bar.width / 2, y) == colormap(map, double(bar.width / 2) / (bar.width - 1)));
    // The range is printed left and right of the bar.
    int ink_left = 0, ink_right = 0;
    for (int x = 0; x < bar.x; ++x) ink_left += !is_background(im, x, y, o.background);
    for (int x = bar.x + bar.width; x < im.width; ++x) ink_right += !is_background(im, x, y, o.background);
    CHECK(ink_left > 0);
    CHECK(ink_right > 0);
  }
}

TEST_CASE("ids get the distinct colours of distinct_id_colors and seeds are highlighted", "[render]") {
  // A flat grid facing the camera, cut into four quadrants.
  Mesh m = test::plane_grid(20, 2.0);
  Vec3 lo(1e9), hi(-1e9);
  for (auto v : m.vertices()) lo.minimize(m.point(v)), hi.maximize(m.point(v));
  const Vec3 mid = 0.5 * (lo + hi);
  for (auto v : m.vertices()) m.point(v) -= mid;  // centred on the origin, side 2
  auto quadrant = [](const Vec3& p) { return (p[0] > 0 ? 1 : 0) + (p[1] > 0 ? 2 : 0); };
  auto hseg = props::get_or_add(m, props::segment);
  auto hseed = props::get_or_add(m, props::seed);
  std::vector<int> ids;
  for (auto v : m.vertices()) {
    m.property(hseg, v) = quadrant(m.point(v));
    m.property(hseed, v) = quadrant(m.point(v));
    ids.push_back(quadrant(m.point(v)));
  }
  std::vector<std::pair<int, int>> edges;
  for (auto e : m.edges()) edges.emplace_back(e.v0().idx(), e.v1().idx());
  const std::vector<RGB> palette = distinct_id_colors(ids, edges);

  RenderOptions o = front_orthographic(200, 200);
  o.frame_radius = 1.2;
  const Vec3 probes[4] = {Vec3(-0.5, -0.5, 0), Vec3(0.5, -0.5, 0), Vec3(-0.5, 0.5, 0), Vec3(0.5, 0.5, 0)};
  auto pixel_at = [&](const Image& im, const Vec3& p) {
    const double s = 100.0 / o.frame_radius;
    return im.pixel(static_cast<int>(100 + p[0] * s), static_cast<int>(100 - p[1] * s));
  };

  o.property = props::segment.name;
  const Image seg = render(m, o);
  std::set<RGB> seen;
  for (const Vec3& p : probes) {
    CHECK(pixel_at(seg, p) == palette[quadrant(p)]);
    seen.insert(pixel_at(seg, p));
  }
  CHECK(seen.size() == 4);

  o.property = props::seed.name;
  const Image seed = render(m, o);
  const RGB none = pixel_at(seed, probes[0]), background = pixel_at(seed, probes[1]),
            foreground = pixel_at(seed, probes[2]), both = pixel_at(seed, probes[3]);
  CHECK((none[0] == none[1] && none[1] == none[2]));  // unmarked: gray
  CHECK(background[2] > background[0] + 80);          // background seeds: blue
  CHECK(foreground[0] > foreground[2] + 80);          // foreground seeds: red
  CHECK(std::set<RGB>{none, background, foreground, both}.size() == 4);
}

TEST_CASE("layouts: a grid of six views by default or N turntable views", "[render]") {
  RenderOptions o;
  CHECK(render_layout(o, false).views.size() == 6);
  CHECK(render_layout(o, false).views[0].width == 400);  // 3 x 2 on 1200 x 900
  o.views = 8;
  const RenderLayout l = render_layout(o, false);
  REQUIRE(l.views.size() == 8);
  for (const PixelRect& r : l.views) {
    CHECK(r.x >= 0);
    CHECK(r.y >= 0);
    CHECK(r.x + r.width <= o.width);
    CHECK(r.y + r.height <= o.height);
  }
  o.views = 1;
  CHECK(render_layout(o, false).views[0].width == o.width);
}

TEST_CASE("an icosphere renders to a PNG of the requested size and the same bytes every time", "[render]") {
  const Mesh m = test::icosphere(4);
  RenderOptions o;
  o.width = 480, o.height = 320;
  const std::string a = test::temp_dir() + "/sphere_a.png", b = test::temp_dir() + "/sphere_b.png";
  omp_set_num_threads(1);
  render_to_png(m, o, a);
  omp_set_num_threads(2);
  render_to_png(m, o, b);
  const Image back = read_png(a);
  REQUIRE(back.width == 480);
  REQUIRE(back.height == 320);
  CHECK(read_bytes(a) == read_bytes(b));
  CHECK(back.rgb == render(m, o).rgb);
  // Every view shows the sphere in its middle.
  for (const PixelRect& cell : render_layout(o, false).views)
    CHECK_FALSE(is_background(back, cell.x + cell.width / 2, cell.y + cell.height / 2, o.background));
}

TEST_CASE("a real mesh renders coloured by a property", "[render][data]") {
  const std::string path = test::shared_mesh("psb_361_vase.off");
  MESHSAL_REQUIRE_DATA(path);
  Mesh m;
  read_mesh(path, m);
  auto h = props::get_or_add(m, props::saliency);
  for (auto v : m.vertices()) m.property(h, v) = static_cast<float>(m.point(v)[1]);
  RenderOptions o;
  o.width = 640, o.height = 480;
  o.property = props::saliency.name;
  const std::string out = test::temp_dir() + "/vase.png";
  render_to_png(m, o, out);
  const Image back = read_png(out);
  REQUIRE(back.width == 640);
  REQUIRE(back.height == 480);
  int covered = 0;
  for (const PixelRect& cell : render_layout(o, true).views)
    covered += !is_background(back, cell.x + cell.width / 2, cell.y + cell.height / 2, o.background);
  CHECK(covered >= 5);  // seen from the top, an open vase may show its empty middle
  const std::string again = test::temp_dir() + "/vase_again.png";
  render_to_png(m, o, again);
  CHECK(read_bytes(out) == read_bytes(again));
}

TEST_CASE("bad input: missing property or unwritable output or empty mesh or bad options", "[render]") {
  Mesh m = test::icosphere(1);
  props::get_or_add(m, props::saliency);
  props::get_or_add(m, props::segment);
  RenderOptions o;
  o.width = 64, o.height = 64;

  o.property = "meshsal.nothing";
  try {
    render(m, o);
    FAIL("no error for a missing property");
  } catch (const InputError& e) {
    const std::string msg = e.what();
    CHECK(msg.find("meshsal.nothing") != std::string::npos);
    CHECK(msg.find("meshsal.saliency") != std::string::npos);
    CHECK(msg.find("meshsal.segment") != std::string::npos);
  }
  props::get_or_add(m, props::zernike);
  o.property = props::zernike.name;
  CHECK_THROWS_AS(render(m, o), InputError);  // not one number per vertex

  o.property = "";
  CHECK_THROWS_AS(render_to_png(m, o, "/nonexistent-dir/out.png"), IOError);
  CHECK_THROWS_AS(read_png(test::temp_dir() + "/absent.png"), IOError);
  CHECK_THROWS_AS(render(Mesh(), o), InputError);

  RenderOptions bad = o;
  bad.width = 4;
  CHECK_THROWS_AS(render(m, bad), OptionError);
  bad = o, bad.zoom = 0;
  CHECK_THROWS_AS(render(m, bad), OptionError);
  bad = o, bad.views = 1000;
  CHECK_THROWS_AS(render(m, bad), OptionError);
}

TEST_CASE("colours and axes parse", "[render]") {
  CHECK(parse_color("#ff8000") == RGB{255, 128, 0});
  CHECK(parse_color("10,20,30") == RGB{10, 20, 30});
  CHECK(parse_color("black") == RGB{0, 0, 0});
  CHECK_THROWS_AS(parse_color("10,20"), OptionError);
  CHECK_THROWS_AS(parse_color("300,0,0"), OptionError);
  CHECK(parse_up_axis("-z") == UpAxis::NegZ);
  CHECK_THROWS_AS(parse_up_axis("w"), OptionError);
}
