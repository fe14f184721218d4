// apps/options_render.h: the render flags, bound to a RenderOptions whose initial values are the
// defaults --help shows (so that meshsal-render and `meshsal --render` agree with the library).
#pragma once

#include "options_up.h"

#include <meshsal/error.h>
#include <meshsal/render.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <map>
#include <string>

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
  g->add_option("--range-min", o.range_min, "Value at the colour map's low end (see --range-max)")
      ->capture_default_str();
  g->add_option("--range-max", o.range_max,
                "Value at the high end; when not above --range-min, the property's finite range")
      ->capture_default_str();
  g->add_option("--width", o.width, "Image width in pixels")->capture_default_str()->check(CLI::Range(16, 8192));
  g->add_option("--height", o.height, "Image height in pixels")->capture_default_str()->check(CLI::Range(16, 8192));
  g->add_option("--views", o.views,
                "0: grid of front, back, left, right, top and oblique views; N: N turntable views "
                "around the up axis (1 with --azimuth/--elevation: one explicit camera)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  g->add_option("--azimuth", o.azimuth, "Degrees about the up axis of the first turntable view (0 front, 90 right)")
      ->capture_default_str();
  g->add_option("--elevation", o.elevation, "Degrees above the horizon of the turntable views")
      ->capture_default_str()
      ->check(CLI::Range(-90.0, 90.0));
  g->add_option("--zoom", o.zoom, "Magnification of the automatic framing (bounding sphere)")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 50.0));
  g->add_flag("--orthographic", o.orthographic, "Parallel projection instead of perspective");
  g->add_option("--fov", o.fov, "Perspective field of view across a view's smaller side, degrees")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 120.0));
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
      ->check(CLI::Range(0.0, 1.0));
  g->add_option("--supersample", o.supersample, "Samples per pixel side (anti-aliasing; 1 = none)")
      ->capture_default_str()
      ->check(CLI::Range(1, 4));
}

/// Options whose meaning depends on others: an explicit camera (--azimuth or --elevation without
/// --views) is one view.
inline void finish_render_options(const CLI::App& app, RenderOptions& o) {
  if (o.views == 0 && app.count("--views") == 0 &&
      (app.count("--azimuth") > 0 || app.count("--elevation") > 0))
    o.views = 1;
}

}  // namespace meshsal::cli
