// apps/options_simplify.h: meshsal-simplify's flags, bound to a SimplifyOptions whose initial
// values are the defaults --help shows.
#pragma once

#include "cli.h"

#include <meshsal/simplify.h>

#include <CLI/CLI.hpp>

namespace meshsal::cli {

inline void add_simplify_options(CLI::App& app, SimplifyOptions& o) {
  auto* g = app.add_option_group("simplify", "Simplification (quadric decimation guided by the map)");
  auto* faces = g->add_option("--faces", o.faces, "Target face count, at most the input's (default: --ratio)")
                    ->check(at_least(1));
  auto* ratio = g->add_option("--ratio", o.ratio, "Target as a share of the input's faces, in (0, 1]")
                    ->capture_default_str()
                    ->check(positive())
                    ->check(between(0.0, 1.0));
  faces->excludes(ratio);
  g->add_option("--saliency-weight", o.saliency_weight,
                "W: each vertex's quadric is multiplied by 1 + W*s, s the map min-max normalised to "
                "[0,1]; 0 = plain quadric decimation")
      ->capture_default_str()
      ->check(non_negative());
  g->add_flag("--keep-boundary", o.keep_boundary, "Never remove a boundary vertex");
  g->add_option("--max-normal-deviation", o.max_normal_deviation,
                "Refuse a collapse that turns a face's normal by more than this many degrees "
                "(90 = only flips)")
      ->capture_default_str()
      ->check(positive())
      ->check(between(0.0, 180.0));
}

}  // namespace meshsal::cli
