// apps/options_prior.h: `--height-prior W`, the viewing prior of meshsal/prior.h, mixed into the
// finished map by `meshsal` (any --method), `meshsal-smooth` and `meshsal-eval`. Off (W = 0)
// unless asked for. Its axis is the tool's one `--up` (options_up.h), which the caller adds and
// copies into `up`.
#pragma once

#include "cli.h"
#include "options_up.h"

#include <meshsal/prior.h>

#include <CLI/CLI.hpp>

namespace meshsal::cli {

/// The CLI's values: weight 0 means "no prior" (the step is not run, no record is stored).
struct PriorFlags {
  double weight = 0.0;
  UpAxis up = UpAxis::PosY;
  bool enabled() const { return weight > 0.0; }
  HeightPriorOptions options() const { return {weight, up}; }
};

inline void add_prior_options(CLI::App& app, PriorFlags& o) {
  auto* g = app.add_option_group("prior", "Viewing prior mixed into the final map (off by default)");
  g->add_option("--height-prior", o.weight,
                "Weight w in [0,1]: map = (1-w) minmax(map) + w height along --up, the height "
                "min-max normalised (0 = off; docs/evaluation.md measures it)")
      ->capture_default_str()
      ->check(between(0.0, 1.0));
}

}  // namespace meshsal::cli
