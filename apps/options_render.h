// apps/options_render.h: the render flags, bound to a RenderOptions whose initial values are the
// defaults --help shows (so that meshsal-render and `meshsal --render` agree with the library).
#pragma once

#include "cli.h"
#include "options_up.h"

#include <meshsal/error.h>
#include <meshsal/render.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace meshsal::cli {

/// Adds the render group to `app`. Call `finish_render_options` after parsing.
inline void add_render_options(CLI::App& app, RenderOptions& o) {
  auto* g = app.add_option_group("render", "Picture (render)");
  g->add_option("-p,--property", o.property,
                "Vertex property to colour by: a float through the colour map, meshsal.seed as "
                "seed key, an int as ids; empty for a plain surface")
      ->capture_default_str();
  std::map<std::string, ColorMap> maps{{"viridis", ColorMap::Viridis}, {"magma", ColorMap::Magma},
                                       {"turbo", ColorMap::Turbo}, {"gray", ColorMap::Gray}};
  g->add_option("--colormap", o.map, "Colour map of a float property (viridis, magma, turbo, gray)")
      ->transform(CLI::CheckedTransformer(maps, CLI::ignore_case).description(""))
      ->type_name("NAME")
      ->default_str(colormap_name(o.map));
  std::map<std::string, RangeMode> modes{{"robust", RangeMode::Robust}, {"full", RangeMode::Full},
                                         {"fixed", RangeMode::Fixed}};
  g->add_option("--range-mode", o.range_mode,
                "Colour range of a float property: robust (min..max, an end clipped to the "
                "1st/99th percentile when outliers stretch it; docs/render.md), full (min..max), "
                "fixed (--range)")
      ->transform(CLI::CheckedTransformer(modes, CLI::ignore_case).description(""))
      ->type_name("MODE")
      ->default_str(range_mode_name(o.range_mode));
  g->add_option_function<std::vector<double>>(
       "--range",
       [&o](const std::vector<double>& v) {
         // (CLI11 has checked there are two numbers)
         if (!(v[0] < v[1])) throw CLI::ValidationError("--range", "must be LO HI with LO below HI");
         o.range_min = v[0], o.range_max = v[1];  // (finish_render_options: RangeMode::Fixed)
       },
       "Fixed colour range LO HI of a float property (the same colours for every map; values "
       "beyond take the end colours)")
      ->expected(2)
      ->type_name("FLOAT")
      ->check(number());
  // Kept for old scripts: one end of the fixed range each (the other end keeps its default, 0 or 1).
  g->add_option("--range-min", o.range_min, "Old spelling of --range's LO (implies --range-mode fixed)")
      ->excludes("--range")
      ->check(number());
  g->add_option("--range-max", o.range_max, "Old spelling of --range's HI (implies --range-mode fixed)")
      ->excludes("--range")
      ->check(number());
  g->add_option("--width", o.width, "Image width in pixels")->capture_default_str()->check(between(16, 8192));
  g->add_option("--height", o.height, "Image height in pixels")->capture_default_str()->check(between(16, 8192));
  g->add_option("--views", o.views,
                "0: grid of front, back, left, right, top and oblique views; N: N turntable views "
                "around the up axis (1 with --azimuth/--elevation: one explicit camera)")
      ->capture_default_str()
      ->check(between(0, 64));
  g->add_option("--azimuth", o.azimuth, "Degrees about the up axis of the first turntable view (0 front, 90 right)")
      ->capture_default_str();
  g->add_option("--elevation", o.elevation, "Degrees above the horizon of the turntable views")
      ->capture_default_str()
      ->check(between(-90.0, 90.0));
  g->add_option("--zoom", o.zoom, "Magnification of the automatic framing (bounding sphere)")
      ->capture_default_str()
      ->check(between(1e-3, 50.0));
  g->add_flag("--orthographic", o.orthographic, "Parallel projection instead of perspective");
  g->add_option("--fov", o.fov, "Perspective field of view across a view's smaller side, degrees")
      ->capture_default_str()
      ->check(between(1.0, 120.0));
  add_up_option(g, o.up, "The mesh's up axis (x, y, z, -x, -y, -z)");
  char rgb[16];
  std::snprintf(rgb, sizeof rgb, "%d,%d,%d", o.background[0], o.background[1], o.background[2]);
  // (not --background: in `meshsal` that is the saliency stage's choice of background seeds)
  g->add_option_function<std::string>(
       "--background-color",
       [&o](const std::string& s) {
         try {
           o.background = parse_color(s);
         } catch (const OptionError& e) {
           throw CLI::ValidationError("--background-color", e.what());
         }
       },
       "Background colour: white, black, gray, #rrggbb or r,g,b")
      ->default_str(rgb);
  g->add_flag("!--no-colorbar", o.colorbar, "Leave out the legend strip (colour bar and range, seed key, id count)");
  g->add_flag("!--no-labels", o.labels, "Leave out the view names");
  g->add_option("--ambient", o.ambient, "Share of the light that ignores surface orientation")
      ->capture_default_str()
      ->check(between(0.0, 1.0));
  g->add_option("--supersample", o.supersample, "Samples per pixel side (anti-aliasing; 1 = none)")
      ->capture_default_str()
      ->check(between(1, 4));
}

/// Options whose meaning depends on others: an explicit camera (--azimuth or --elevation without
/// --views) is one view; --range, --range-min or --range-max is a fixed colour range (and
/// --range-mode, if given, must say fixed). Throws OptionError.
inline void finish_render_options(const CLI::App& app, RenderOptions& o) {
  const bool fixed = app.count("--range") + app.count("--range-min") + app.count("--range-max") > 0;
  if (fixed && app.count("--range-mode") > 0 && o.range_mode != RangeMode::Fixed)
    throw OptionError(std::string("--range-mode ") + range_mode_name(o.range_mode) +
                      " contradicts the fixed range of --range");
  if (fixed) o.range_mode = RangeMode::Fixed;
  if (o.range_mode == RangeMode::Fixed && !fixed)
    throw OptionError("--range-mode fixed needs --range LO HI");
  if (o.range_mode == RangeMode::Fixed && !(o.range_min < o.range_max))
    throw OptionError("--range-min (" + number_text(o.range_min) + ") must be below --range-max (" +
                      number_text(o.range_max) + ")");
  if (o.views == 0 && app.count("--views") == 0 &&
      (app.count("--azimuth") > 0 || app.count("--elevation") > 0))
    o.views = 1;
}

}  // namespace meshsal::cli
