// meshsal-smooth IN.om OUT: the per-vertex saliency map (vertex property meshsal.saliency), written
// as .om, coloured .ply or .txt by OUT's extension.
#include "cli.h"

#include "options_fusion.h"
#include "options_prior.h"
#include "options_smooth.h"
#include "saliency_output.h"

#include <meshsal/fusion.h>
#include <meshsal/io.h>
#include <meshsal/smooth.h>

int main(int argc, char** argv) {
  using namespace meshsal;
  CLI::App app{"Spreads the patch saliency of a mesh that meshsal-saliency wrote to a smooth\n"
               "per-vertex map and fuses it with the other cues of the default map (fusion.h; the\n"
               "chain's map alone with the paper preset), in [0,1] (meshsal.saliency). OUTPUT by\n"
               "extension: .om (every property), .ply (viridis colours + quality), .txt (one value\n"
               "per input vertex).",
               "meshsal-smooth"};
  std::string input, output;
  cli::CommonOptions common;
  SmoothOptions opt;
  cli::PriorFlags prior;
  cli::FusionFlags fusion;
  cli::add_input_output(app, input, output, "Output .om, .ply or .txt file, - for .om on stdout");
  cli::add_smooth_options(app, opt);
  cli::add_fusion_options(app, fusion);
  cli::add_prior_options(app, prior);
  cli::add_up_option(&app, prior.up);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    cli::check_saliency_output(output);
    cli::check_output_target(output);
    const FusionOptions fusion_options = fusion.resolved();
    Mesh mesh;
    read_mesh(input, mesh);
    smooth(mesh, opt);
    if (fusion.enabled()) fuse(mesh, fusion_options);
    if (prior.enabled()) height_prior(mesh, prior.options());
    cli::write_saliency_output(mesh, output);
  });
}
