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
#include <random>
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
  o.range_mode = RangeMode::Fixed, o.range_min = 0, o.range_max = 1;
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
      o.range_mode = RangeMode::Fixed, o.range_min = 0, o.range_max = 1;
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

namespace {

/// A 50 x 50 grid of side 2 centred on the origin, facing the camera, whose "value" is the ramp
/// (x + 1) / 2 in [0, 1], except that `spike` (if finite) replaces the value of vertex 0.
Mesh ramp_grid(double spike) {
  Mesh m = test::plane_grid(50, 2.0);
  OpenMesh::VPropHandleT<float> h;
  m.add_property(h, "value");
  for (auto v : m.vertices()) {
    m.point(v) -= Vec3(1, 1, 0);
    m.property(h, v) = static_cast<float>((m.point(v)[0] + 1) / 2);
  }
  if (std::isfinite(spike)) m.property(h, Mesh::VertexHandle(0)) = static_cast<float>(spike);
  return m;
}

std::vector<double> values_of(const Mesh& m) {
  OpenMesh::VPropHandleT<float> h;
  m.get_property_handle(h, "value");
  std::vector<double> v;
  for (auto vh : m.vertices()) v.push_back(m.property(h, vh));
  return v;
}

int max_channel_difference(RGB a, RGB b) {
  int d = 0;
  for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(a[k]) - int(b[k])));
  return d;
}

/// Share of the non-background pixels whose colour is within 3 per channel of `c`.
double share_near(const Image& im, RGB background, RGB c) {
  int covered = 0, near = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      if (im.pixel(x, y) == background) continue;
      ++covered;
      near += max_channel_difference(im.pixel(x, y), c) <= 3;
    }
  return covered ? double(near) / covered : 0.0;
}

}  // namespace

TEST_CASE("one huge spike does not take the colour range: robust clips it, a fixed range is exact", "[render]") {
  const Mesh m = ramp_grid(1e6);
  RenderOptions o = front_orthographic(200, 200);
  o.frame_radius = 1.2;
  o.property = "value";
  const RGB low = colormap(ColorMap::Viridis, 0.0);
  const RGB centre_of = colormap(ColorMap::Viridis, 0.5);
  const int cx = 100, cy = 100;  // the grid's centre: x = 0, value 0.5

  // The default (robust): the high end is the 99th percentile of the values, below the spike and
  // near the ramp's top (51 columns of equal values: q99 = 1 - 1/51 or so); the low end is the
  // ramp's minimum, 0, not clipped (no outlier below).
  REQUIRE(o.range_mode == RangeMode::Robust);
  const ColorRange robust = color_range(values_of(m), o);
  CHECK(robust.lo == 0.0);
  CHECK_FALSE(robust.clipped_low);
  CHECK(robust.clipped_high);
  CHECK(robust.hi > 0.95);
  CHECK(robust.hi <= 1.0);
  const Image im = render(m, o);
  // The middle of the ramp shows the middle of the colour map, and few pixels are at its low end.
  CHECK(max_channel_difference(im.pixel(cx, cy), colormap(ColorMap::Viridis, 0.5 / robust.hi)) <= 4);
  CHECK(max_channel_difference(im.pixel(cx, cy), low) > 50);
  CHECK(share_near(im, o.background, low) < 0.1);

  // The full range: the spike takes it, and (nearly) every pixel has the low end's colour.
  RenderOptions full = o;
  full.range_mode = RangeMode::Full;
  const ColorRange f = color_range(values_of(m), full);
  CHECK(f.lo == 0.0);
  CHECK(f.hi == 1e6);
  CHECK_FALSE(f.clipped_high);
  CHECK(share_near(render(m, full), o.background, low) > 0.9);

  // A fixed range is exactly what was asked, whatever the values.
  RenderOptions fixed = o;
  fixed.range_mode = RangeMode::Fixed, fixed.range_min = 0.25, fixed.range_max = 0.75;
  const ColorRange x = color_range(values_of(m), fixed);
  CHECK(x.lo == 0.25);
  CHECK(x.hi == 0.75);
  CHECK(x.clipped_low);
  CHECK(x.clipped_high);
  const Image fx = render(m, fixed);
  CHECK(max_channel_difference(fx.pixel(cx, cy), centre_of) <= 4);
  // left of x = -0.5 the values are below 0.25: the low end's colour exactly (face-on shading 1)
  CHECK(fx.pixel(30, cy) == low);
  CHECK(fx.pixel(170, cy) == colormap(ColorMap::Viridis, 1.0));

  // A spike downwards clips the low end instead.
  const ColorRange down = color_range(values_of(ramp_grid(-1e6)), o);
  CHECK(down.clipped_low);
  CHECK_FALSE(down.clipped_high);
  CHECK(down.lo >= 0.0);
  CHECK(down.lo < 0.05);
  CHECK(down.hi == 1.0);
}

TEST_CASE("a map without outliers keeps its full min-max range", "[render]") {
  RenderOptions o;  // robust
  // the ramp without a spike
  const ColorRange ramp = color_range(values_of(ramp_grid(std::nan(""))), o);
  CHECK(ramp.lo == 0.0);
  CHECK(ramp.hi == 1.0);
  CHECK_FALSE(ramp.clipped_low);
  CHECK_FALSE(ramp.clipped_high);
  // uniform and normal samples (fixed seed), and a skewed but short-tailed one
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-3, 5);
  std::normal_distribution<double> normal(2, 0.5);
  for (int kind = 0; kind < 3; ++kind) {
    std::vector<double> v(100000);
    for (double& x : v) {
      const double u = uniform(rng);
      x = kind == 0 ? u : kind == 1 ? normal(rng) : u * u;
    }
    v[17] = std::numeric_limits<double>::quiet_NaN();  // non-finite values are ignored
    v[18] = std::numeric_limits<double>::infinity();
    double mn = 1e300, mx = -1e300;
    for (double x : v)
      if (std::isfinite(x)) mn = std::min(mn, x), mx = std::max(mx, x);
    const ColorRange r = color_range(v, o);
    CAPTURE(kind);
    CHECK(r.lo == mn);
    CHECK(r.hi == mx);
    CHECK_FALSE(r.clipped_low);
    CHECK_FALSE(r.clipped_high);
  }
  // Nothing is clipped when 98 % of the values are equal (the few others must stay visible).
  std::vector<double> sparse(1000, 0.0);
  sparse[3] = 5, sparse[500] = 1;
  const ColorRange s = color_range(sparse, o);
  CHECK(s.lo == 0.0);
  CHECK(s.hi == 5.0);
  // A constant map: everything at the low end, as the coloured PLY export does.
  const ColorRange c = color_range(std::vector<double>(10, 2.0), o);
  CHECK(c.lo == 2.0);
  CHECK(c.hi == 3.0);
}

TEST_CASE("a clipped end is marked on the colour bar's label", "[render]") {
  // The same colours over the views with the robust range and with a fixed range of the same
  // values; only the fixed one, over a range that holds every value, has unmarked labels.
  const Mesh m = ramp_grid(1e6);
  RenderOptions o;
  o.width = 600, o.height = 450;
  o.property = "value";
  const ColorRange r = color_range(values_of(m), o);
  REQUIRE(r.clipped_high);
  RenderOptions same = o;
  same.range_mode = RangeMode::Fixed, same.range_min = r.lo, same.range_max = r.hi;
  RenderOptions wide = o;
  wide.range_mode = RangeMode::Fixed, wide.range_min = r.lo, wide.range_max = 1e6;
  const Image a = render(m, o), b = render(m, same), w = render(m, wide);
  const RenderLayout layout = render_layout(o, true);
  auto ink_right_of_bar = [&](const Image& im) {
    int ink = 0;
    for (int y = layout.colorbar.y; y < layout.colorbar.y + layout.colorbar.height; ++y)
      for (int x = layout.colorbar.x + layout.colorbar.width; x < im.width; ++x)
        ink += im.pixel(x, y) != o.background;
    return ink;
  };
  CHECK(a.rgb == b.rgb);  // robust = fixed at the same values: a "clipped" mark on both
  CHECK(ink_right_of_bar(a) > 0);
  // The wide range clips nothing; its label "1e+06" has no mark. Compare the pixels of the first
  // glyph: the mark is the first glyph of a clipped label.
  const int k = std::max(1, std::min(o.width, o.height) / 450);
  const int gx = layout.colorbar.x + layout.colorbar.width + 3 * k;
  auto first_glyph = [&](const Image& im) {
    std::vector<RGB> px;
    for (int y = layout.colorbar.y; y < layout.colorbar.y + layout.colorbar.height; ++y)
      for (int x = gx; x < gx + 5 * k; ++x) px.push_back(im.pixel(x, y));
    return px;
  };
  RenderOptions wide_clipped = wide;  // the same label text "1e+06" with a mark in front
  wide_clipped.range_max = 1e6 - 1;  // the spike is now beyond the range
  CHECK(color_range(values_of(m), wide_clipped).clipped_high);
  CHECK_FALSE(color_range(values_of(m), wide).clipped_high);
  CHECK(first_glyph(render(m, wide_clipped)) != first_glyph(w));
}

TEST_CASE("a fixed range must be finite and increasing", "[render]") {
  Mesh m = ramp_grid(std::nan(""));
  RenderOptions o = front_orthographic(64, 64);
  o.property = "value";
  o.range_mode = RangeMode::Fixed;
  o.range_min = 1, o.range_max = 1;
  CHECK_THROWS_AS(render(m, o), OptionError);
  CHECK_THROWS_AS(color_range({0.0, 1.0}, o), OptionError);
  o.range_min = 0, o.range_max = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(render(m, o), OptionError);
  o.range_max = 2;
  CHECK_NOTHROW(render(m, o));
  CHECK(std::string(range_mode_name(RangeMode::Robust)) == "robust");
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
