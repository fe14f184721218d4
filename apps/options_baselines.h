// apps/options_baselines.h: `--method meshsal|lee2005|curvature` and the Lee 2005 baseline's flags,
// bound to a Lee2005Options whose initial values are the defaults --help shows. Used by the
// all-in-one `meshsal` and by `meshsal-eval`.
#pragma once

#include "cli.h"

#include <meshsal/baselines.h>

#include <CLI/CLI.hpp>

#include <map>
#include <string>

namespace meshsal::cli {

enum class Method { Meshsal, Lee2005, Curvature };

inline const char* method_name(Method m) {
  switch (m) {
    case Method::Meshsal: return "meshsal";
    case Method::Lee2005: return "lee2005";
    case Method::Curvature: return "curvature";
  }
  return "?";
}

inline void add_method_option(CLI::App& app, Method& method) {
  std::map<std::string, Method> methods{{"meshsal", Method::Meshsal},
                                        {"lee2005", Method::Lee2005},
                                        {"curvature", Method::Curvature}};
  app.add_option("--method", method,
                 "meshsal (absorbing Markov chains, the default), lee2005 (Lee, Varshney, Jacobs "
                 "2005 multi-scale mesh saliency) or curvature (|mean curvature|, the trivial "
                 "baseline)")
      ->transform(CLI::CheckedTransformer(methods, CLI::ignore_case))
      ->default_str("meshsal");
}

inline void add_lee2005_options(CLI::App& app, Lee2005Options& o) {
  auto* g = app.add_option_group("lee2005", "Lee 2005 baseline (--method lee2005)");
  g->add_option("--lee-epsilon", o.epsilon_fraction,
                "epsilon as a fraction of the mesh scale (principal-axes diagonal); sigma_i = "
                "{2,3,4,5,6} epsilon")
      ->capture_default_str()
      ->check(positive());
  g->add_option("--lee-rings", o.suppression_rings, "Local maxima of the suppression over this k-ring")
      ->capture_default_str()
      ->check(at_least(1));
}

}  // namespace meshsal::cli
