// apps/options_segment.h: the segment stage's flags, bound to a SegmentOptions whose initial
// values are the defaults --help shows (so the library and the apps never disagree).
#pragma once

#include "cli.h"

#include <meshsal/segment.h>

#include <CLI/CLI.hpp>

#include <map>
#include <string>

namespace meshsal::cli {

inline void add_segment_options(CLI::App& app, SegmentOptions& o) {
  auto* g = app.add_option_group("segment", "Ncut segments and patches (segment stage)");
  g->add_option("--segments", o.segments, "Ncut segments requested (about this many are made)")
      ->capture_default_str()
      ->check(at_least(1));
  g->add_option("--patches", o.patches, "Patches requested over the mesh, shared out by segment area")
      ->capture_default_str()
      ->check(at_least(1));
  g->add_option("--eta", o.eta, "Sharpness eta of the edge affinity exp(-eta |dn|^2 / mean)")
      ->capture_default_str()
      ->check(non_negative());
  g->add_option("--concave-factor", o.concave_factor,
                "Multiplier of eta on concave edges (> 1 cuts concave creases sooner)")
      ->capture_default_str()
      ->check(positive());
  g->add_option("--diagonal-offset", o.diagonal_offset,
                "Added to the affinity's diagonal for the eigensolve (reference Ncut code: 0.5)")
      ->capture_default_str()
      ->check(positive());
  std::map<std::string, SegmentMethod> methods{{"auto", SegmentMethod::Auto},
                                               {"direct", SegmentMethod::Direct},
                                               {"multilevel", SegmentMethod::Multilevel}};
  // (not --method: in `meshsal` and `meshsal-eval` that chooses meshsal or a baseline)
  g->add_option("--ncut-method", o.method,
                "auto: multilevel above --multilevel-above vertices; direct: full-resolution "
                "eigensolve; multilevel: always on supervertices")
      ->transform(CLI::CheckedTransformer(methods, CLI::ignore_case))
      ->default_str("auto");
  g->add_option("--multilevel-above", o.multilevel_above,
                "With --ncut-method auto, components with more vertices use the supervertex graph")
      ->capture_default_str()
      ->check(at_least(1));
  g->add_option("--supervertices", o.supervertices, "Supervertices of the multilevel scheme, over the mesh")
      ->capture_default_str()
      ->check(at_least(2));
  g->add_option("--crease-cost", o.crease_cost,
                "Supervertex cells grow with edge cost length*(1 + c*(1 - w)), stopping at creases (0 = geodesic)")
      ->capture_default_str()
      ->check(non_negative());
  g->add_option("--refine-passes", o.refine_passes, "Ncut-decreasing boundary sweeps at most (0 = none)")
      ->capture_default_str()
      ->check(at_least(0));
  g->add_option("--min-fragment", o.min_fragment,
                "Connected pieces smaller than this fraction of the mean segment area are merged")
      ->capture_default_str()
      ->check(between(0.0, 1.0));
  g->add_option("--min-patches-per-segment", o.min_patches_per_segment, "Patches per segment at least")
      ->capture_default_str()
      ->check(at_least(1));
  g->add_option("--patch-iterations", o.patch_iterations, "SLIC re-centring rounds of the patches")
      ->capture_default_str()
      ->check(between(0, 100));
  g->add_option("--descriptor-weight", o.descriptor_weight,
                "Weight of the Zernike difference against geodesic distance in the patches (0 = geodesic only)")
      ->capture_default_str()
      ->check(non_negative());
}

}  // namespace meshsal::cli
