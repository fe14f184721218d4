// meshsal-describe IN OUT: per-vertex Zernike descriptors (vertex property meshsal.zernike).
#include "cli.h"

#include "options_describe.h"

#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>

int main(int argc, char** argv) {
  using namespace meshsal;
  CLI::App app{"Computes the per-vertex Zernike descriptor (Maximo et al. 2011) and writes it as the\n"
               "vertex property meshsal.zernike of an .om file, with every property the input had.",
               "meshsal-describe"};
  std::string input, output;
  cli::CommonOptions common;
  DescribeOptions opt;
  cli::add_input_output(app, input, output, "Output .om file, - for stdout");
  cli::add_describe_options(app, opt);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    cli::check_output_target(output);
    if (format_of(output) != "om") throw OptionError("OUTPUT must be an .om file or -");
    Timer t;
    Mesh mesh;
    read_mesh(input, mesh);
    log_info("read " + std::to_string(mesh.n_vertices()) + " vertices, " +
             std::to_string(mesh.n_faces()) + " faces in " + std::to_string(t.seconds()) + " s");
    describe(mesh, opt);
    write_mesh(mesh, output);
  });
}
