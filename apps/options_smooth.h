// apps/options_smooth.h: the smooth stage's flags, bound to a SmoothOptions whose initial values
// are the defaults --help shows (so the library and the apps never disagree).
#pragma once

#include "cli.h"

#include <meshsal/smooth.h>

#include <CLI/CLI.hpp>

#include <map>
#include <string>

namespace meshsal::cli {

inline void add_smooth_options(CLI::App& app, SmoothOptions& o) {
  auto* g = app.add_option_group("smooth", "Patch saliency spread to the vertices (smooth stage)");
  std::map<std::string, SmoothMethod> methods{{"explicit", SmoothMethod::Explicit},
                                              {"implicit", SmoothMethod::Implicit}};
  g->add_option("--smooth-method", o.method,
                "explicit: iterated 1-ring averaging; implicit: one heat step (M + tL)s = Ms0")
      ->transform(CLI::CheckedTransformer(methods, CLI::ignore_case))
      ->default_str("explicit");
  g->add_option("--spread", o.spread, "Smoothing width in patch radii (sets the steps or t)")
      ->capture_default_str()
      ->check(positive());
  g->add_option("--smooth-iterations", o.iterations,
                "explicit: averaging steps; 0 = ceil(spread^2 * mean patch vertices * 7sqrt(3)/(12pi))")
      ->capture_default_str()
      ->check(at_least(0));
  g->add_option("--smooth-time", o.time,
                "implicit: t in mesh units^2; 0 = spread^2 * patch radius^2 / 4")
      ->capture_default_str()
      ->check(non_negative());
  std::map<std::string, SmoothSolver> solvers{{"cg", SmoothSolver::ConjugateGradient},
                                              {"cholesky", SmoothSolver::Cholesky}};
  g->add_option("--smooth-solver", o.solver, "implicit: cg or cholesky (CHOLMOD)")
      ->transform(CLI::CheckedTransformer(solvers, CLI::ignore_case))
      ->default_str("cg");
  g->add_flag("!--no-normalise", o.normalise, "Keep the smoothed values instead of mapping them to [0,1]");
}

}  // namespace meshsal::cli
