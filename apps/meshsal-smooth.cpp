// meshsal-smooth IN.om OUT: the per-vertex saliency map (vertex property meshsal.saliency), written
// as .om, coloured .ply or .txt by OUT's extension (and by each --also file's, in the same run).
#include "cli.h"

#include "options_fusion.h"
#include "options_prior.h"
#include "options_smooth.h"
#include "saliency_output.h"

#include <meshsal/fusion.h>
#include <meshsal/io.h>
#include <meshsal/smooth.h>

#include <string>
#include <vector>

int main(int argc, char** argv) {
  using namespace meshsal;
  CLI::App app{"Spreads the patch saliency of a mesh that meshsal-saliency wrote to a smooth\n"
               "per-vertex map and fuses it with the other cues of the default map (fusion.h; the\n"
               "chain's map alone with the paper preset), in [0,1] (meshsal.saliency). OUTPUT by\n"
               "extension: .om (every property), .ply (viridis colours + quality), .txt (one value\n"
               "per input vertex).",
               "meshsal-smooth"};
  std::string input, output;
  std::vector<std::string> also;
  cli::CommonOptions common;
  SmoothOptions opt;
  cli::PriorFlags prior;
  cli::FusionFlags fusion;
  cli::add_input_output(app, input, output, "Output .om, .ply or .txt file, - for .om on stdout");
  app.add_option("--also", also, "Also write the same map to this file (.om, .ply or .txt by its "
                                 "extension; repeatable): one run for several formats");
  cli::add_smooth_options(app, opt);
  cli::add_fusion_options(app, fusion);
  cli::add_prior_options(app, prior);
  cli::add_up_option(&app, prior.up);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    cli::check_saliency_output(output);
    cli::check_output_target(output);
    for (const std::string& f : also) {
      if (f == "-") throw OptionError("--also: a file name is needed (- is OUTPUT's alone)");
      const std::string format = format_of(f);
      if (format != "om" && format != "ply" && format != "txt")
        throw OptionError("--also " + f + ": the file must end in .om, .ply or .txt");
    }
    const FusionOptions fusion_options = fusion.resolved();
    Mesh mesh;
    read_mesh(input, mesh);
    smooth(mesh, opt);
    if (fusion.enabled()) fuse(mesh, fusion_options);
    if (prior.enabled()) height_prior(mesh, prior.options());
    cli::write_saliency_output(mesh, output);
    for (const std::string& f : also) cli::write_saliency_output(mesh, f);
  });
}
