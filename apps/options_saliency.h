// apps/options_saliency.h: the saliency stage's flags, bound to a SaliencyOptions whose initial
// values are the defaults --help shows (so the library and the apps never disagree).
#pragma once

#include "cli.h"

#include <meshsal/saliency.h>

#include <CLI/CLI.hpp>

#include <map>
#include <string>

namespace meshsal::cli {

inline void add_saliency_options(CLI::App& app, SaliencyOptions& o) {
  auto* g = app.add_option_group("saliency", "Absorbing Markov chains over the patches (saliency stage)");
  g->add_option("--sigma2", o.sigma2, "sigma^2 of the weights exp(-d/sigma^2) on max-normalised "
                                      "descriptor distances (paper: (2/3)e-2)")
      ->capture_default_str()
      ->check(positive());
  g->add_option("--neighbourhood", o.neighbourhood,
                "Patches are joined when their distance is at most this fraction of the largest")
      ->capture_default_str()
      ->check(between(0.0, 1.0));
  g->add_option("--weight-tolerance", o.weight_tolerance,
                "Drop graph weights below this (self-loop = 1); 0 keeps every edge")
      ->capture_default_str()
      ->check(between(0.0, 0.5));
  g->add_option("--min-segment-patches", o.min_segment_patches,
                "Segments with fewer patches cannot provide the background seeds")
      ->capture_default_str()
      ->check(at_least(1));
  std::map<std::string, DistanceScale> scales{{"max", DistanceScale::Max},
                                              {"median", DistanceScale::Median}};
  g->add_option("--distance-scale", o.distance_scale,
                "The graph weights divide descriptor distances by their max (paper) or median over "
                "all patch pairs (the neighbourhood rule always uses the max)")
      ->transform(CLI::CheckedTransformer(scales, CLI::ignore_case))
      ->default_str("max");
  std::map<std::string, BackgroundPrior> priors{{"variance", BackgroundPrior::Variance},
                                                {"flattest", BackgroundPrior::Flattest},
                                                {"lowest", BackgroundPrior::Lowest}};
  g->add_option("--background", o.background,
                "Background seeds: the segment of smallest descriptor variance (variance, the paper), "
                "of smallest mean |mean curvature| (flattest) or lowest along --up (lowest; "
                "docs/evaluation.md)")
      ->transform(CLI::CheckedTransformer(priors, CLI::ignore_case))
      ->default_str("variance");
  g->add_option("--curvature-weight", o.curvature_weight,
                "Append this weight x the patch's mean |H| x 1.5% of the mesh scale to every patch "
                "descriptor (0: the paper's descriptor; docs/evaluation.md)")
      ->capture_default_str()
      ->check(non_negative());
  g->add_option("--height-weight", o.height_weight,
                "Append this weight x the patch's mean height along --up (0 bottom, 1 top) to every "
                "patch descriptor (0: the paper's descriptor; docs/evaluation.md)")
      ->capture_default_str()
      ->check(non_negative());
  std::map<std::string, MarkovSolver> solvers{{"auto", MarkovSolver::Auto},
                                              {"cholesky", MarkovSolver::Cholesky},
                                              {"dense", MarkovSolver::Dense},
                                              {"cg", MarkovSolver::ConjugateGradient}};
  g->add_option("--markov-solver", o.solver,
                "Absorbed-time solver: auto (a graph at least 1/16 full with <= 8000 patches as a packed "
                "float matrix by conjugate gradients, else the edge list: CG, dense or CHOLMOD), "
                "cholesky, dense, or cg (well-conditioned systems only); the last three solve the "
                "double-precision edge list")
      ->transform(CLI::CheckedTransformer(solvers, CLI::ignore_case))
      ->default_str("auto");
}

}  // namespace meshsal::cli
