// meshsal/render.h: pictures of a mesh and one of its vertex properties, drawn headless to PNG.
//
// A software rasteriser (no display, GPU or windowing system): triangles are scan-converted with
// integer edge functions on a fixed-point grid (1/256 pixel, so that triangles sharing an edge
// leave no gaps), hidden surfaces are removed with a depth buffer, and colours are shaded with a
// headlight: ambient + (1 - ambient)·|n·l| (two-sided, so that the inside of open meshes is lit),
// with per-vertex colours and shading interpolated over each triangle (Gouraud, perspective
// correct). Every view frames the same sphere (by default the mesh's bounding sphere), so that a
// turntable keeps its scale from view to view.
//
// Colouring by `RenderOptions::property`:
//   - a float (or double) property: its values through `map` over a colour range chosen by
//     `range_mode` (`color_range`): by default the finite values' min..max, with an end clipped
//     to the 1st or 99th percentile when a few outliers would stretch it (see RangeMode::Robust);
//     values beyond the range take its end colours, non-finite values are drawn gray. A colour bar
//     with the range's end values and the property's name goes under the views; a clipped end's
//     label reads "<= value" or ">= value" (drawn as one glyph, the mathematical sign).
//   - `meshsal.seed` (int bit flags): foreground seeds red, background seeds blue, both purple,
//     the rest light gray, with a key under the views.
//   - any other int property (ids such as `meshsal.segment`, `meshsal.patch`):
//     `distinct_id_colors`, so that ids that touch differ; each pixel takes its nearest vertex's
//     colour (crisp borders); negative ids are gray.
//   - "" (no property): a plain light-gray shaded surface.
//
// Output is deterministic: same mesh and options give the same bytes, whatever the thread count
// (views are rendered in parallel, each into its own part of the image).
#pragma once

#include <meshsal/colormap.h>
#include <meshsal/geometry.h>  // UpAxis
#include <meshsal/mesh.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace meshsal {

/// Parses "white", "black", "gray", "#rrggbb", "rrggbb" or "r,g,b" (0..255); throws OptionError.
RGB parse_color(const std::string& text);

/// How a float property's values are spread over the colour map (`color_range`).
enum class RangeMode {
  /// The finite values' [min, max], but each end separately is clipped to a percentile when it is
  /// an outlier. With q1 and q99 the 1st and 99th percentiles of the finite values (linear
  /// interpolation between the sorted values at rank p·(n − 1)) and s = q99 − q1, the span of the
  /// middle 98 %: the high end is q99 when max > q99 + s, else max; the low end is q1 when
  /// min < q1 − s, else min. So a map "has outliers" at an end when the 1 % of values beyond the
  /// percentile reach farther than the whole middle span: a spike does; a uniform, linear or
  /// normal map does not (normal: max − q99 ≈ 0.55 s at 10⁶ values). Nothing is clipped when
  /// s = 0 (98 % of the values equal), so that the few others stay visible.
  Robust,
  Full,   ///< the finite values' [min, max]
  Fixed,  ///< [range_min, range_max], which must be finite with range_min < range_max
};

/// "robust", "full" or "fixed".
const char* range_mode_name(RangeMode mode);

struct RenderOptions {
  std::string property;              ///< vertex property to colour by; "" = plain shaded surface
  ColorMap map = ColorMap::Viridis;  ///< colour map of a float property
  RangeMode range_mode = RangeMode::Robust;  ///< colour range of a float property
  double range_min = 0.0;            ///< RangeMode::Fixed: value drawn with the map's low end
  double range_max = 1.0;            ///< RangeMode::Fixed: value drawn with the map's high end
  int width = 1200;                  ///< image width in pixels, [16, 8192]
  int height = 900;                  ///< image height in pixels, [16, 8192]
  int views = 0;                     ///< 0: front back left right top oblique; [1, 64]: turntable
  double azimuth = 0.0;              ///< first turntable view, degrees about up (0 front, 90 right)
  double elevation = 20.0;           ///< turntable views' degrees above the horizon, [-90, 90]
  double zoom = 1.0;                 ///< magnification of the framing, (0, 50]
  bool orthographic = false;         ///< parallel projection instead of perspective
  double fov = 30.0;                 ///< perspective angle across a cell's smaller side, [1, 120]
  UpAxis up = UpAxis::PosY;          ///< the mesh's up direction (front camera on right x up)
  RGB background = {255, 255, 255};  ///< background colour
  bool colorbar = true;              ///< legend strip: colour bar and range, seed key or id count
  bool labels = true;                ///< view names (grid) or azimuths (turntable) in the corners
  double ambient = 0.25;             ///< share of the light that ignores orientation, [0, 1]
  int supersample = 2;               ///< samples per pixel side, averaged (anti-aliasing), [1, 4]
  Vec3 frame_center = Vec3(0, 0, 0); ///< centre of the framed sphere when frame_radius > 0
  double frame_radius = 0.0;         ///< radius of the framed sphere; <= 0: the bounding sphere
};

/// The values at a colour map's ends, and whether some finite values lie beyond them (they are
/// drawn with the end's colour and the colour bar's label says "<=" / ">=").
struct ColorRange {
  double lo = 0.0, hi = 1.0;  ///< lo < hi always (a constant map c gives [c, c + 1])
  bool clipped_low = false;   ///< some finite value < lo
  bool clipped_high = false;  ///< some finite value > hi
};

/// The colour range `render` uses for these per-vertex values (non-finite values are ignored;
/// none finite gives [0, 1]). Throws OptionError for a Fixed range that is not finite and
/// increasing.
ColorRange color_range(const std::vector<double>& values, const RenderOptions& options = {});

/// An 8-bit RGB picture, rows top to bottom, 3 bytes per pixel.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  RGB pixel(int x, int y) const {
    const std::size_t i = 3 * (static_cast<std::size_t>(y) * width + x);
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;
};

/// Where `render` puts things: one cell per view (row-major grid filling the area above the
/// legend strip), and the colour bar (empty unless a float property is shown with `colorbar`).
/// Within the bar, column i has colormap(map, i / (width - 1)).
struct RenderLayout {
  std::vector<PixelRect> views;
  PixelRect legend;    ///< the strip under the views (empty without a legend)
  PixelRect colorbar;  ///< the colour bar inside the legend
};

/// The layout `render` uses for these options (`property_is_float`: whether a colour bar is drawn).
RenderLayout render_layout(const RenderOptions& options, bool property_is_float);

/// The faces `render` draws and the sphere it frames: the faces' vertex triples (mesh order,
/// deleted faces skipped), the centre of the bounding box of the vertices in a face, and the
/// largest distance from it (1 when they all coincide). Throws InputError ("<who>: the mesh has no
/// faces", "<who>: the mesh has non-finite points (vertex i)").
struct RenderFrame {
  std::vector<std::array<int, 3>> triangles;
  std::vector<std::uint8_t> in_face;  ///< per vertex: 1 when it is a corner of a face
  Vec3 center = Vec3(0, 0, 0);
  double radius = 0.0;
};
RenderFrame render_frame(const Mesh& mesh, const std::string& who = "render");

/// Renders the mesh (`log_info` says a float property's colour range and what it clipped).
/// Throws OptionError for options out of range, InputError for a mesh without
/// faces or with non-finite points, and for a property that is absent (the message lists the
/// vertex properties present) or not a number per vertex. Parts of the mesh behind a perspective
/// camera (possible only with an explicit frame_radius) are not drawn.
Image render(const Mesh& mesh, const RenderOptions& options = {});

/// Writes the image as PNG ("-" = stdout), atomically (meshsal::write_atomically). Throws IOError.
void write_png(const Image& image, const std::string& path);

/// Reads an 8-bit PNG (any colour type, converted to RGB). Throws IOError.
Image read_png(const std::string& path);

/// Renders and writes in one call (what `meshsal-render` and `meshsal --render` do).
void render_to_png(const Mesh& mesh, const RenderOptions& options, const std::string& path);

}  // namespace meshsal
