// apps/options_describe.h: the describe stage's flags, bound to a DescribeOptions whose initial
// values are the defaults --help shows (so the library and the apps never disagree).
#pragma once

#include "cli.h"

#include <meshsal/describe.h>

#include <CLI/CLI.hpp>

#include <map>
#include <string>

namespace meshsal::cli {

inline void add_describe_options(CLI::App& app, DescribeOptions& o) {
  auto* g = app.add_option_group("describe", "Zernike descriptor (describe stage)");
  g->add_option("--radius", o.radius, "Descriptor radius r as a fraction of the mesh scale "
                                      "(diagonal of the principal-axes bounding box)")
      ->capture_default_str()
      ->check(positive());
  g->add_option("--absolute-radius", o.absolute_radius, "r in mesh units; overrides --radius when > 0")
      ->capture_default_str()
      ->check(non_negative());
  std::map<std::string, RadiusReading> readings{{"radius", RadiusReading::Radius},
                                                {"side", RadiusReading::Side}};
  g->add_option("--radius-reading", o.reading,
                "radius: the square is v±r (reference code); side: the square has side r (paper's words)")
      ->transform(CLI::CheckedTransformer(readings, CLI::ignore_case))
      ->default_str("radius");
  g->add_option("--grid", o.grid, "Height-map cells per side")->capture_default_str()->check(between(2, 256));
  g->add_option("--order", o.order, "Highest Zernike order (8 gives 25 moduli)")
      ->capture_default_str()
      ->check(between(0, 20));
  g->add_option("--no-hit-height", o.no_hit_height, "Height of a cell whose line meets no triangle, in units of r")
      ->capture_default_str();
  g->add_option("--share-spacing", o.share_spacing,
                "On dense meshes, a vertex within this many grid cells of a sample with a similar normal "
                "shares its descriptor; 0 = every vertex its own")
      ->capture_default_str()
      ->check(non_negative());
  g->add_flag("!--reference-candidates", o.include_large_faces,
              "Use only triangles with a vertex within r (the reference code; misses large triangles)");
}

}  // namespace meshsal::cli
