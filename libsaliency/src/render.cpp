#include <meshsal/render.h>

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include "font5x7.h"
#include "raster.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>

namespace meshsal {

RGB parse_color(const std::string& text) {
  if (text == "white") return {255, 255, 255};
  if (text == "black") return {0, 0, 0};
  if (text == "gray" || text == "grey") return {128, 128, 128};
  const std::string hex = !text.empty() && text[0] == '#' ? text.substr(1) : text;
  if (hex.size() == 6 && hex.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos) {
    const unsigned long v = std::stoul(hex, nullptr, 16);
    return {static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 8),
            static_cast<std::uint8_t>(v)};
  }
  int r = -1, g = -1, b = -1;
  char end = 0;
  if (std::sscanf(text.c_str(), "%d,%d,%d%c", &r, &g, &b, &end) == 3 && r >= 0 && r <= 255 &&
      g >= 0 && g <= 255 && b >= 0 && b <= 255)
    return {static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g), static_cast<std::uint8_t>(b)};
  throw OptionError("cannot read colour '" + text + "' (white, black, gray, #rrggbb or r,g,b)");
}

namespace {

// ---- colours of the surface ---------------------------------------------------------------------

constexpr RGB kPlainColor = {200, 200, 200};
constexpr RGB kNonFiniteColor = {128, 128, 128};
constexpr RGB kSeedNone = {200, 200, 200};
constexpr RGB kSeedBackground = {31, 119, 180};
constexpr RGB kSeedForeground = {214, 39, 40};
constexpr RGB kSeedBoth = {148, 103, 189};

enum class ColorKind { Plain, Scalar, Seed, Ids };

struct Coloring {
  ColorKind kind = ColorKind::Plain;
  std::vector<RGB> vertex;  ///< per-vertex colour (before shading)
  ColorRange range;         ///< colour range of a scalar property
  std::size_t n_ids = 0;    ///< distinct non-negative ids of an id property
};

std::string vertex_property_names(const Mesh& mesh) {
  std::string names;
  for (auto it = mesh.vprops_begin(); it != mesh.vprops_end(); ++it) {
    // OpenMesh's own properties are named "v:points", "v:status"... or "<vprop>"; not the user's.
    if (!*it || (*it)->name().rfind("v:", 0) == 0 || (*it)->name().rfind("<", 0) == 0) continue;
    names += (names.empty() ? "" : ", ") + (*it)->name();
  }
  return names.empty() ? "none" : names;
}

template <class T>
bool fetch(const Mesh& mesh, const std::string& name, std::vector<double>& values) {
  OpenMesh::VPropHandleT<T> h;
  if (!mesh.get_property_handle(h, name)) return false;
  values.resize(mesh.n_vertices());
  for (auto v : mesh.vertices()) values[v.idx()] = static_cast<double>(mesh.property(h, v));
  return true;
}

/// The value at rank t (0 <= t <= n - 1, linear interpolation) of `v`, whose elements before
/// floor(t) are no larger than the rest; reorders v (nth_element).
double order_statistic(std::vector<double>& v, double t) {
  const std::size_t k = static_cast<std::size_t>(t);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  const double a = v[k];
  if (k + 1 >= v.size() || t == static_cast<double>(k)) return a;
  const double b = *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(k) + 1, v.end());
  return a + (b - a) * (t - static_cast<double>(k));
}

std::string format_value(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.4g", v);
  return s;
}

Coloring scalar_coloring(const std::vector<double>& values, const RenderOptions& o) {
  Coloring c;
  c.kind = ColorKind::Scalar;
  c.range = color_range(values, o);
  const double lo = c.range.lo, hi = c.range.hi;
  log_info(std::string("render: colour range [") + format_value(lo) + ", " + format_value(hi) +
           "] (" + range_mode_name(o.range_mode) + (c.range.clipped_low ? ", clipped low" : "") +
           (c.range.clipped_high ? ", clipped high" : "") + ")");
  c.vertex.resize(values.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    c.vertex[i] = std::isfinite(values[i]) ? colormap(o.map, (values[i] - lo) / (hi - lo))
                                           : kNonFiniteColor;
  return c;
}

Coloring seed_coloring(const std::vector<int>& flags) {
  Coloring c;
  c.kind = ColorKind::Seed;
  c.vertex.resize(flags.size());
  constexpr RGB kByFlags[4] = {kSeedNone, kSeedBackground, kSeedForeground, kSeedBoth};
  for (std::size_t i = 0; i < flags.size(); ++i) c.vertex[i] = kByFlags[flags[i] & 3];
  return c;
}

Coloring id_coloring(const Mesh& mesh, const std::vector<int>& ids) {
  // distinct_id_colors wants ids contiguous from 0: renumber the ids present in increasing order,
  // so that gaps or huge values in a hand-made file cost nothing.
  std::vector<int> present;
  for (int id : ids)
    if (id >= 0) present.push_back(id);
  std::sort(present.begin(), present.end());
  present.erase(std::unique(present.begin(), present.end()), present.end());
  std::vector<int> dense(ids.size(), -1);
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] >= 0)
      dense[i] = static_cast<int>(std::lower_bound(present.begin(), present.end(), ids[i]) -
                                  present.begin());
  std::vector<std::pair<int, int>> edges;
  edges.reserve(mesh.n_edges());
  for (auto e : mesh.edges()) edges.emplace_back(e.v0().idx(), e.v1().idx());
  const std::vector<RGB> palette = distinct_id_colors(dense, edges);
  Coloring c;
  c.kind = ColorKind::Ids;
  c.n_ids = present.size();
  c.vertex.resize(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i)
    c.vertex[i] = dense[i] >= 0 ? palette[dense[i]] : categorical_color(-1);
  return c;
}

Coloring make_coloring(const Mesh& mesh, const RenderOptions& o) {
  if (o.property.empty()) {
    Coloring c;
    c.vertex.assign(mesh.n_vertices(), kPlainColor);
    return c;
  }
  OpenMesh::VPropHandleT<int> hi;
  if (mesh.get_property_handle(hi, o.property)) {
    std::vector<int> ids(mesh.n_vertices());
    for (auto v : mesh.vertices()) ids[v.idx()] = mesh.property(hi, v);
    return o.property == props::seed.name ? seed_coloring(ids) : id_coloring(mesh, ids);
  }
  std::vector<double> values;
  if (fetch<float>(mesh, o.property, values) || fetch<double>(mesh, o.property, values))
    return scalar_coloring(values, o);
  if (auto t = props::stored_type(mesh, props::Entity::Vertex, o.property))
    throw InputError("vertex property '" + o.property + "' is not a number per vertex (type " +
                     *t + ")");
  throw InputError("the mesh has no vertex property '" + o.property +
                   "' (vertex properties present: " + vertex_property_names(mesh) + ")");
}

// ---- views and cameras --------------------------------------------------------------------------

struct ViewAngles {
  double azimuth, elevation;  // degrees
  std::string label;
};

std::vector<ViewAngles> view_angles(const RenderOptions& o) {
  if (o.views == 0)
    return {{0, 0, "front"}, {180, 0, "back"}, {-90, 0, "left"},
            {90, 0, "right"}, {0, 90, "top"},  {35, 25, "oblique"}};
  std::vector<ViewAngles> out;
  for (int k = 0; k < o.views; ++k) {
    const double a = o.azimuth + 360.0 * k / o.views;
    char label[32];
    std::snprintf(label, sizeof label, "az %g", std::remainder(a, 360.0));
    out.push_back({a, o.elevation, o.views > 1 ? label : ""});
  }
  return out;
}

// The mesh's up (U), right (R) and front (F = R x U, where the front view's camera is) axes.
void mesh_axes(UpAxis up, Vec3& U, Vec3& R, Vec3& F) {
  U = up_vector(up);
  R = (up == UpAxis::PosX || up == UpAxis::NegX) ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
  F = R % U;
}

struct Camera {
  Vec3 center;            ///< of the framed sphere
  Vec3 eye_dir;           ///< unit, from the centre towards the eye
  Vec3 right, up;         ///< unit screen axes
  bool orthographic = false;
  double distance = 0;    ///< eye to centre (perspective)
  double scale = 0;       ///< samples per mesh unit (orthographic) or focal length in samples
  double cx = 0, cy = 0;  ///< the cell's centre in samples
};

Camera make_camera(const ViewAngles& view, const RenderOptions& o, const Vec3& center,
                   double radius, int cell_w, int cell_h) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  Vec3 U, R, F;
  mesh_axes(o.up, U, R, F);
  const double a = view.azimuth * kDeg, e = view.elevation * kDeg;
  Camera c;
  c.center = center;
  c.eye_dir = std::cos(e) * (std::cos(a) * F + std::sin(a) * R) + std::sin(e) * U;
  c.right = std::cos(a) * R - std::sin(a) * F;
  c.up = c.eye_dir % c.right;
  c.orthographic = o.orthographic;
  // The framed sphere fills the cell's smaller side at zoom 1.
  const double half = 0.5 * std::min(cell_w, cell_h) * o.zoom;
  if (o.orthographic) {
    c.scale = half / radius;
  } else {
    const double half_fov = 0.5 * o.fov * kDeg;
    c.distance = radius / std::sin(half_fov);
    c.scale = half / std::tan(half_fov);
  }
  c.cx = 0.5 * cell_w, c.cy = 0.5 * cell_h;
  return c;
}

// ---- rasterisation ------------------------------------------------------------------------------

using Triangle = std::array<int, 3>;

using detail::kSub;                         // fixed point: 1/256 sample (raster.h)
constexpr double kGuardBand = 1 << 22;      // samples; 2^22 * 2^8 fits int32, products int64
constexpr std::int32_t kClipped = std::numeric_limits<std::int32_t>::min();

std::uint8_t to_byte(double x) { return static_cast<std::uint8_t>(std::clamp(std::lround(x), 0L, 255L)); }


/// One view's samples: colour and depth ("nearness": larger is nearer).
struct SampleBuffer {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  std::vector<float> near;
  void reset(int w, int h, RGB background) {
    width = w, height = h;
    const std::size_t n = static_cast<std::size_t>(w) * h;
    rgb.resize(3 * n);
    for (std::size_t k = 0; k < rgb.size(); k += 3)
      std::copy(background.begin(), background.end(), &rgb[k]);
    near.assign(n, -std::numeric_limits<float>::infinity());
  }
};

/// A vertex as one view sees it, in 16 bytes so that a triangle's corners cost few cache misses.
struct ScreenVertex {
  std::int32_t x, y;  ///< fixed-point sample coordinates; x = kClipped: behind the eye or too far out
  float q;            ///< orthographic: height towards the eye; perspective: 1 / depth
  float shade;        ///< ambient + (1 - ambient)·|n·l|
};

void project(const Vec3* points, const std::vector<OpenMesh::Vec3f>& normals, const Camera& c,
             double ambient, std::vector<ScreenVertex>& out) {
  const std::size_t n = normals.size();
  out.resize(n);
  const Vec3 eye = c.center + c.distance * c.eye_dir;
  const double near_limit = 1e-3 * c.distance;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = points[i] - c.center;
    const double xr = d | c.right, yu = d | c.up, zd = d | c.eye_dir;
    double sx, sy, q;
    Vec3 light = c.eye_dir;  // a headlight: the light comes from the eye
    bool ok = true;
    if (c.orthographic) {
      sx = c.cx + c.scale * xr, sy = c.cy - c.scale * yu, q = zd;
    } else {
      const double depth = c.distance - zd;
      ok = depth > near_limit;
      q = ok ? 1.0 / depth : 0.0;
      sx = c.cx + c.scale * xr * q, sy = c.cy - c.scale * yu * q;
      const Vec3 to_eye = eye - points[i];
      const double len = to_eye.norm();
      if (len > 0) light = to_eye / len;
    }
    ok = ok && std::abs(sx) < kGuardBand && std::abs(sy) < kGuardBand;
    const Vec3 nv(normals[i][0], normals[i][1], normals[i][2]);
    out[i].x = ok ? static_cast<std::int32_t>(std::lround(sx * kSub)) : kClipped;
    out[i].y = ok ? static_cast<std::int32_t>(std::lround(sy * kSub)) : 0;
    out[i].q = static_cast<float>(q);
    out[i].shade = static_cast<float>(ambient + (1.0 - ambient) * std::abs(nv | light));
  }
}

void rasterize(const std::vector<Triangle>& triangles, const std::vector<ScreenVertex>& screen,
               const std::vector<RGB>& albedo, bool nearest_color, bool orthographic,
               SampleBuffer& buf) {
  const std::int32_t W = buf.width, H = buf.height;
  for (const Triangle& t : triangles) {
    const ScreenVertex* a = &screen[t[0]];
    const ScreenVertex* b = &screen[t[1]];
    const ScreenVertex* c = &screen[t[2]];
    if (a->x == kClipped || b->x == kClipped || c->x == kClipped) continue;
    detail::TriangleSamples ts;
    if (!detail::triangle_samples(a, b, c, W, H, ts)) continue;
    int v0 = t[0], v1 = t[1], v2 = t[2];
    if (ts.swapped) std::swap(v1, v2);
    const double inv_area = 1.0 / static_cast<double>(ts.area);
    const double q0 = a->q, q1 = b->q, q2 = c->q;
    ts.for_each([&](std::int32_t i, std::int32_t j, std::int64_t w0, std::int64_t w1, std::int64_t w2) {
      const double b0 = w0 * inv_area, b1 = w1 * inv_area, b2 = w2 * inv_area;
      // q is affine in screen space for both projections (1/depth for perspective).
      const double q = b0 * q0 + b1 * q1 + b2 * q2;
      const std::size_t k = static_cast<std::size_t>(j) * W + static_cast<std::size_t>(i);
      if (!(static_cast<float>(q) > buf.near[k])) return;
      buf.near[k] = static_cast<float>(q);
      // Perspective-correct weights of the vertex attributes.
      double u0 = b0, u1 = b1, u2 = b2;
      if (!orthographic) u0 = b0 * q0 / q, u1 = b1 * q1 / q, u2 = b2 * q2 / q;
      const double s = u0 * a->shade + u1 * b->shade + u2 * c->shade;
      std::uint8_t* out = &buf.rgb[3 * k];
      if (nearest_color) {
        const int v = (u0 >= u1 && u0 >= u2) ? v0 : (u1 >= u2 ? v1 : v2);
        for (int ch = 0; ch < 3; ++ch) out[ch] = to_byte(albedo[v][ch] * s);
      } else {
        for (int ch = 0; ch < 3; ++ch)
          out[ch] = to_byte((u0 * albedo[v0][ch] + u1 * albedo[v1][ch] + u2 * albedo[v2][ch]) * s);
      }
    });
  }
}

/// Averages ss x ss samples into the image's pixels of the cell.
void downsample(const SampleBuffer& buf, int ss, const PixelRect& cell, Image& image) {
  const int n = ss * ss;
  for (int y = 0; y < cell.height; ++y)
    for (int x = 0; x < cell.width; ++x)
      for (int ch = 0; ch < 3; ++ch) {
        int sum = 0;
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx)
            sum += buf.rgb[3 * ((static_cast<std::size_t>(y) * ss + sy) * buf.width + x * ss + sx) + ch];
        image.rgb[3 * (static_cast<std::size_t>(cell.y + y) * image.width + cell.x + x) + ch] =
            static_cast<std::uint8_t>((sum + n / 2) / n);
      }
}

// ---- text and legend ----------------------------------------------------------------------------

int text_scale(const RenderOptions& o) { return std::max(1, std::min(o.width, o.height) / 450); }
int legend_height(const RenderOptions& o) { return 28 * text_scale(o); }

void fill(Image& im, const PixelRect& r, RGB color) {
  for (int y = std::max(0, r.y); y < std::min(im.height, r.y + r.height); ++y)
    for (int x = std::max(0, r.x); x < std::min(im.width, r.x + r.width); ++x)
      std::copy(color.begin(), color.end(), &im.rgb[3 * (static_cast<std::size_t>(y) * im.width + x)]);
}

/// Draws `text` with its top-left corner at (x, y), clipped to `clip`.
void draw_text(Image& im, const std::string& text, int x, int y, int scale, RGB color,
               const PixelRect& clip) {
  for (std::size_t k = 0; k < text.size(); ++k) {
    const auto rows = font::glyph(text[k]);
    const int gx = x + static_cast<int>(k) * font::kAdvance * scale;
    for (int r = 0; r < font::kGlyphHeight; ++r)
      for (int c = 0; c < font::kGlyphWidth; ++c) {
        if (!(rows[r] >> (font::kGlyphWidth - 1 - c) & 1)) continue;
        PixelRect dot{gx + c * scale, y + r * scale, scale, scale};
        const int x0 = std::max(dot.x, clip.x), y0 = std::max(dot.y, clip.y);
        const int x1 = std::min(dot.x + scale, clip.x + clip.width);
        const int y1 = std::min(dot.y + scale, clip.y + clip.height);
        if (x0 < x1 && y0 < y1) fill(im, {x0, y0, x1 - x0, y1 - y0}, color);
      }
  }
}

RGB text_color(RGB background) {
  const double luma = 0.299 * background[0] + 0.587 * background[1] + 0.114 * background[2];
  return luma > 140 ? RGB{30, 30, 30} : RGB{235, 235, 235};
}

void draw_legend(Image& im, const RenderLayout& layout, const RenderOptions& o, const Coloring& c) {
  const PixelRect& L = layout.legend;
  const int k = text_scale(o);
  const RGB ink = text_color(o.background);
  const int row_y = L.y + 4 * k;  // the first text row
  if (c.kind == ColorKind::Scalar) {
    const PixelRect& bar = layout.colorbar;
    for (int i = 0; i < bar.width; ++i)
      fill(im, {bar.x + i, bar.y, 1, bar.height},
           colormap(o.map, bar.width > 1 ? double(i) / (bar.width - 1) : 0.0));
    const std::string name = o.property + " (" + colormap_name(o.map) + ")";
    draw_text(im, name, L.x + (L.width - font::text_width(name, k)) / 2, row_y, k, ink, L);
    const int ty = bar.y + (bar.height - font::kGlyphHeight * k) / 2;
    // A clipped end: values beyond it have its colour, and its label says so.
    const std::string lo = (c.range.clipped_low ? std::string(1, font::kLessEqual) : "") +
                           format_value(c.range.lo);
    const std::string hi = (c.range.clipped_high ? std::string(1, font::kGreaterEqual) : "") +
                           format_value(c.range.hi);
    draw_text(im, lo, bar.x - 3 * k - font::text_width(lo, k), ty, k, ink, L);
    draw_text(im, hi, bar.x + bar.width + 3 * k, ty, k, ink, L);
  } else if (c.kind == ColorKind::Ids) {
    const std::string text = o.property + ": " + std::to_string(c.n_ids) + " ids";
    draw_text(im, text, L.x + (L.width - font::text_width(text, k)) / 2, L.y + (L.height - 7 * k) / 2,
              k, ink, L);
  } else if (c.kind == ColorKind::Seed) {
    const std::pair<RGB, std::string> keys[] = {
        {kSeedForeground, "foreground seed"}, {kSeedBackground, "background seed"}, {kSeedBoth, "both"}};
    const int box = font::kGlyphHeight * k, gap = 2 * box;
    int total = 0;
    for (const auto& key : keys) total += box + k * font::kAdvance + font::text_width(key.second, k) + gap;
    int x = L.x + (L.width - (total - gap)) / 2;
    const int y = L.y + (L.height - box) / 2;
    for (const auto& key : keys) {
      fill(im, {x, y, box, box}, key.first);
      x += box + k * font::kAdvance;
      draw_text(im, key.second, x, y, k, ink, L);
      x += font::text_width(key.second, k) + gap;
    }
  }
}

// ---- the mesh -----------------------------------------------------------------------------------

struct Geometry {
  const Vec3* points = nullptr;          ///< the mesh's own points
  std::vector<OpenMesh::Vec3f> normals;  ///< unit area-weighted vertex normals (zero where undefined)
  std::vector<Triangle> triangles;
  Vec3 center;
  double radius = 0;  ///< bounding sphere about the bounding box's centre, of the faces' vertices
};

Geometry geometry(const Mesh& mesh) {
  Geometry g;
  const std::size_t n = mesh.n_vertices();
  g.points = mesh.points();
  RenderFrame frame = render_frame(mesh, "render");
  g.triangles = std::move(frame.triangles);
  g.center = frame.center, g.radius = frame.radius;
  std::vector<Vec3> sum(n, Vec3(0, 0, 0));
  for (const Triangle& t : g.triangles) {
    const Vec3 fn = (g.points[t[1]] - g.points[t[0]]) % (g.points[t[2]] - g.points[t[0]]);
    for (int v : t) sum[v] += fn;
  }
  g.normals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double len = sum[i].norm();
    const Vec3 unit = len > 0 ? Vec3(sum[i] / len) : Vec3(0, 0, 0);
    g.normals[i] = OpenMesh::Vec3f(float(unit[0]), float(unit[1]), float(unit[2]));
  }
  return g;
}

void check_options(const RenderOptions& o) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw OptionError("render: " + what);
  };
  require(o.width >= 16 && o.width <= 8192, "width must be in [16, 8192]");
  require(o.height >= 16 && o.height <= 8192, "height must be in [16, 8192]");
  require(o.views >= 0 && o.views <= 64, "views must be in [0, 64]");
  require(std::isfinite(o.azimuth), "azimuth must be finite");
  require(o.elevation >= -90 && o.elevation <= 90, "elevation must be in [-90, 90]");
  require(o.zoom > 0 && o.zoom <= 50, "zoom must be in (0, 50]");
  require(o.fov >= 1 && o.fov <= 120, "fov must be in [1, 120] degrees");
  require(o.ambient >= 0 && o.ambient <= 1, "ambient must be in [0, 1]");
  require(o.supersample >= 1 && o.supersample <= 4, "supersample must be in [1, 4]");
  if (o.range_mode == RangeMode::Fixed)
    require(std::isfinite(o.range_min) && std::isfinite(o.range_max) && o.range_min < o.range_max,
            "a fixed colour range must be finite and increasing (range_min " +
                format_value(o.range_min) + ", range_max " + format_value(o.range_max) + ")");
  require(std::isfinite(o.frame_radius) && std::isfinite(o.frame_center[0]) &&
              std::isfinite(o.frame_center[1]) && std::isfinite(o.frame_center[2]),
          "frame must be finite");
}

}  // namespace

const char* range_mode_name(RangeMode mode) {
  switch (mode) {
    case RangeMode::Robust: return "robust";
    case RangeMode::Full: return "full";
    case RangeMode::Fixed: return "fixed";
  }
  return "?";
}

ColorRange color_range(const std::vector<double>& values, const RenderOptions& o) {
  std::vector<double> finite;
  finite.reserve(values.size());
  for (double x : values)
    if (std::isfinite(x)) finite.push_back(x);
  ColorRange r;
  if (o.range_mode == RangeMode::Fixed) {
    if (!(std::isfinite(o.range_min) && std::isfinite(o.range_max) && o.range_min < o.range_max))
      throw OptionError("a fixed colour range must be finite and increasing (range_min " +
                        format_value(o.range_min) + ", range_max " + format_value(o.range_max) +
                        ")");
    r.lo = o.range_min, r.hi = o.range_max;
    for (double x : finite) r.clipped_low |= x < r.lo, r.clipped_high |= x > r.hi;
    return r;
  }
  if (finite.empty()) {
    if (!o.property.empty()) log_warning("render: property '" + o.property + "' has no finite value");
    return r;
  }
  const auto [mn, mx] = std::minmax_element(finite.begin(), finite.end());
  r.lo = *mn, r.hi = *mx;
  if (o.range_mode == RangeMode::Robust && finite.size() > 1) {
    const double last = static_cast<double>(finite.size() - 1);
    const double q1 = order_statistic(finite, 0.01 * last);
    const double q99 = order_statistic(finite, 0.99 * last);
    const double span = q99 - q1;
    if (span > 0) {
      if (r.hi > q99 + span) r.hi = q99, r.clipped_high = true;
      if (r.lo < q1 - span) r.lo = q1, r.clipped_low = true;
    }
  }
  // A constant property: the same mapping as the coloured PLY export (everything at the low end).
  if (!(r.lo < r.hi)) r.hi = r.lo + 1;
  return r;
}

RenderLayout render_layout(const RenderOptions& o, bool property_is_float) {
  check_options(o);
  RenderLayout layout;
  int views_height = o.height;
  // The legend strip needs room: it is left out of pictures too small to hold it next to the views.
  const int lh = legend_height(o);
  if (o.colorbar && !o.property.empty() && 4 * lh <= o.height) {
    views_height = o.height - lh;
    layout.legend = {0, views_height, o.width, lh};
    if (property_is_float) {
      const int k = text_scale(o);
      layout.colorbar = {o.width / 4, views_height + 14 * k, o.width / 2, 10 * k};
    }
  }
  // The grid whose cells are largest squares (the framed sphere fills a cell's smaller side).
  const int n = o.views == 0 ? 6 : o.views;
  int best_cols = 1, best_side = -1;
  for (int cols = 1; cols <= n; ++cols) {
    const int rows = (n + cols - 1) / cols;
    const int side = std::min(o.width / cols, views_height / rows);
    if (side > best_side) best_side = side, best_cols = cols;
  }
  const int cols = best_cols, rows = (n + cols - 1) / cols;
  for (int k = 0; k < n; ++k) {
    const int c = k % cols, r = k / cols;
    // An incomplete last row is centred (cell boundaries in half cells: 2 * c + missing).
    const int shift = r == rows - 1 ? cols * rows - n : 0;
    const int x0 = (2 * c + shift) * o.width / (2 * cols);
    const int x1 = (2 * c + 2 + shift) * o.width / (2 * cols);
    const int y0 = r * views_height / rows, y1 = (r + 1) * views_height / rows;
    layout.views.push_back({x0, y0, x1 - x0, y1 - y0});
  }
  return layout;
}

RenderFrame render_frame(const Mesh& mesh, const std::string& who) {
  RenderFrame f;
  const std::size_t n = mesh.n_vertices();
  const Vec3* points = mesh.points();
  f.triangles.reserve(mesh.n_faces());
  const bool status = mesh.has_face_status();
  for (auto face : mesh.faces()) {
    if (status && mesh.status(face).deleted()) continue;
    auto h = mesh.halfedge_handle(face);
    const int a = mesh.to_vertex_handle(h).idx();
    h = mesh.next_halfedge_handle(h);
    const int b = mesh.to_vertex_handle(h).idx();
    const int c = mesh.to_vertex_handle(mesh.next_halfedge_handle(h)).idx();
    f.triangles.push_back({a, b, c});
  }
  if (f.triangles.empty()) throw InputError(who + ": the mesh has no faces");
  f.in_face.assign(n, 0);
  for (const auto& t : f.triangles)
    for (int v : t) f.in_face[static_cast<std::size_t>(v)] = 1;
  Vec3 lo(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; i < n; ++i) {
    if (!f.in_face[i]) continue;
    const Vec3& p = points[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw InputError(who + ": the mesh has non-finite points (vertex " + std::to_string(i) + ")");
    lo.minimize(p), hi.maximize(p);
  }
  f.center = 0.5 * (lo + hi);
  for (std::size_t i = 0; i < n; ++i)
    if (f.in_face[i]) f.radius = std::max(f.radius, (points[i] - f.center).norm());
  if (!(f.radius > 0)) f.radius = 1;  // every face degenerate at one point: any frame shows it
  return f;
}

Image render(const Mesh& mesh, const RenderOptions& o) {
  check_options(o);
  const Geometry g = geometry(mesh);
  const Coloring coloring = make_coloring(mesh, o);
  const RenderLayout layout = render_layout(o, coloring.kind == ColorKind::Scalar);
  const std::vector<ViewAngles> views = view_angles(o);
  // A 5 % margin around the bounding sphere, so that silhouettes do not touch the cell's border.
  const Vec3 center = o.frame_radius > 0 ? o.frame_center : g.center;
  const double radius = o.frame_radius > 0 ? o.frame_radius : 1.05 * g.radius;

  Image image;
  image.width = o.width, image.height = o.height;
  image.rgb.resize(3 * static_cast<std::size_t>(o.width) * o.height);
  fill(image, {0, 0, o.width, o.height}, o.background);

  const int ss = o.supersample;
  const bool nearest = coloring.kind == ColorKind::Ids || coloring.kind == ColorKind::Seed;
  // Each view writes only its own cell: the image does not depend on the thread count. A thread
  // reuses its buffers from view to view (fresh pages are slow to fault in for big meshes).
#pragma omp parallel
  {
    std::vector<ScreenVertex> screen;
    SampleBuffer buf;
#pragma omp for schedule(dynamic, 1)
    for (int v = 0; v < static_cast<int>(views.size()); ++v) {
      const PixelRect& cell = layout.views[v];
      buf.reset(cell.width * ss, cell.height * ss, o.background);
      const Camera cam = make_camera(views[v], o, center, radius, buf.width, buf.height);
      project(g.points, g.normals, cam, o.ambient, screen);
      rasterize(g.triangles, screen, coloring.vertex, nearest, o.orthographic, buf);
      downsample(buf, ss, cell, image);
    }
  }

  const int k = text_scale(o);
  if (o.labels)
    for (std::size_t v = 0; v < views.size(); ++v)
      draw_text(image, views[v].label, layout.views[v].x + 4 * k, layout.views[v].y + 4 * k, k,
                text_color(o.background), layout.views[v]);
  if (layout.legend.height > 0) draw_legend(image, layout, o, coloring);
  return image;
}

void write_png(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != 3 * static_cast<std::size_t>(image.width) * image.height)
    throw OptionError("write_png: the image's pixels do not match its size");
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.rgb.data(), 0, nullptr))
    throw IOError(path + ": cannot encode PNG (" + png.message + ")");
  std::vector<char> bytes(size);
  if (!png_image_write_to_memory(&png, bytes.data(), &size, 0, image.rgb.data(), 0, nullptr))
    throw IOError(path + ": cannot encode PNG (" + png.message + ")");
  write_atomically(path, [&](std::ostream& out) {
    out.write(bytes.data(), static_cast<std::streamsize>(size));
  });
}

Image read_png(const std::string& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str()))
    throw IOError(path + ": cannot read PNG (" + png.message + ")");
  png.format = PNG_FORMAT_RGB;
  Image image;
  image.width = static_cast<int>(png.width), image.height = static_cast<int>(png.height);
  image.rgb.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr)) {
    png_image_free(&png);
    throw IOError(path + ": cannot read PNG (" + png.message + ")");
  }
  return image;
}

void render_to_png(const Mesh& mesh, const RenderOptions& options, const std::string& path) {
  write_png(render(mesh, options), path);
}

}  // namespace meshsal
