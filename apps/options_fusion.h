// apps/options_fusion.h: the fusion step (meshsal/fusion.h) that makes the default map, run after
// the smooth stage by `meshsal`, `meshsal-smooth` and `meshsal-eval`; `--preset paper` leaves the
// chain's map as the paper has it.
#pragma once

#include "cli.h"

#include <meshsal/fusion.h>

#include <CLI/CLI.hpp>

#include <map>
#include <string>

namespace meshsal::cli {

enum class Preset { Default, Gaze, Paper };

struct FusionFlags {
  Preset preset = Preset::Default;
  std::string weights_file;  ///< "" = the library's trained weights
  FusionOptions options;
  bool enabled() const { return preset != Preset::Paper; }
  /// The options with the weights file read (IOError / InputError for a bad file).
  FusionOptions resolved() const {
    FusionOptions o = options;
    if (preset == Preset::Gaze) o.weights = gaze_fusion_weights();
    if (!weights_file.empty()) o.weights = read_fusion_weights(weights_file);
    return o;
  }
};

inline const char* preset_name(Preset p) {
  return p == Preset::Paper ? "paper" : p == Preset::Gaze ? "gaze" : "default";
}

inline void add_fusion_options(CLI::App& app, FusionFlags& f) {
  auto* g = app.add_option_group("fusion", "The default map: the chain fused with other cues (fusion.h)");
  std::map<std::string, Preset> presets{
      {"default", Preset::Default}, {"gaze", Preset::Gaze}, {"paper", Preset::Paper}};
  g->add_option("--preset", f.preset,
                "default: the chain's map fused with curvature, protrusion and descriptor contrasts "
                "at two scales (weights trained on the dev gaze set, the protrusion's held back so "
                "that the feature points keep their score, docs/evaluation.md); gaze: the same "
                "cues with the weights that agree best with gaze (lower on the feature points); "
                "paper: the chain's smoothed map alone, as the paper has it")
      ->transform(CLI::CheckedTransformer(presets, CLI::ignore_case).description(""))
      ->type_name("NAME")
      ->default_str(preset_name(f.preset));
  g->add_option("--fusion-weights", f.weights_file,
                "Fusion weights file ('cue weight' lines, as meshsal-eval --train-fusion writes); "
                "default: the trained weights built in (of --preset default or gaze)");
  g->add_option("--protrusion-radius", f.options.protrusion_radius,
                "Radius of the fine protrusion cue of the fusion, fraction of the mesh scale (the "
                "coarse one uses --coarse-radius)")
      ->capture_default_str()
      ->check(positive());
  g->add_option("--coarse-radius", f.options.coarse_radius,
                "Radius of the coarse-scale descriptors of the fusion, fraction of the mesh scale")
      ->capture_default_str()
      ->check(positive());
  g->add_option("--coarse-max-vertices", f.options.coarse_max_vertices,
                "Up to this many vertices the coarse descriptors are computed at every vertex")
      ->capture_default_str()
      ->check(at_least(1));
  g->add_option("--coarse-samples", f.options.coarse_samples,
                "Above --coarse-max-vertices: at about this many (every k-th vertex), copied to the "
                "nearest others along the edges")
      ->capture_default_str()
      ->check(at_least(1));
  g->add_option("--coarse-share-spacing", f.options.coarse_share_spacing,
                "Up to --coarse-max-vertices: the coarse descriptors' --share-spacing, in the coarse "
                "grid's cells (0 = each vertex its own)")
      ->capture_default_str()
      ->check(non_negative());
}

}  // namespace meshsal::cli
