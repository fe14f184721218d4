// meshsal-saliency IN.om OUT.om: patch saliency by two absorbing Markov chains (vertex properties
// meshsal.saliency_background, meshsal.saliency_foreground, meshsal.seed).
#include "cli.h"

#include "options_saliency.h"
#include "options_up.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/saliency.h>

int main(int argc, char** argv) {
  using namespace meshsal;
  CLI::App app{"Computes the patch saliency of a mesh that meshsal-segment wrote: background seeds\n"
               "from the segment of least descriptor variance, absorbed times of a Markov chain over\n"
               "the patches (S_b), then a foreground pass (S_f). Writes an .om file with every\n"
               "property the input had.",
               "meshsal-saliency"};
  std::string input, output;
  cli::CommonOptions common;
  SaliencyOptions opt;
  cli::add_input_output(app, input, output, "Output .om file, - for stdout");
  cli::add_saliency_options(app, opt);
  cli::add_up_option(&app, opt.up);  // --background lowest, --height-weight
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    cli::check_output_target(output);
    if (format_of(output) != "om") throw OptionError("OUTPUT must be an .om file or -");
    Mesh mesh;
    read_mesh(input, mesh);
    saliency(mesh, opt);
    write_mesh(mesh, output);
  });
}
