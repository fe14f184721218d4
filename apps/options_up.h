// apps/options_up.h: the one `--up AXIS` flag (x, y, z, -x, -y, -z; default y) of a tool: the
// render options add it to their group; the tools without them add it for the height prior and
// the saliency options that use an axis (--background lowest, --height-weight), and copy it there.
#pragma once

#include <meshsal/geometry.h>

#include <CLI/CLI.hpp>

#include <map>
#include <string>

namespace meshsal::cli {

inline constexpr const char* kUpDescription = "The viewer's up axis in the file's coordinates (x, y, z, -x, -y, -z)";

inline void add_up_option(CLI::App* group, UpAxis& up, const std::string& description = kUpDescription) {
  std::map<std::string, UpAxis> axes;
  for (UpAxis a : kUpAxes) axes[up_axis_name(a)] = a;
  group->add_option("--up", up, description)
      ->transform(CLI::CheckedTransformer(axes, CLI::ignore_case).description(""))
      ->type_name("AXIS")
      ->default_str("y");
}

}  // namespace meshsal::cli
