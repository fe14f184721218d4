// meshsal-render IN OUT.png: a picture of the mesh coloured by one of its vertex properties.
#include "cli.h"

#include "options_render.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/render.h>

#include <unistd.h>

int main(int argc, char** argv) {
  using namespace meshsal;
  CLI::App app{"Draws the mesh, coloured by a vertex property (a saliency map, segments, patches,\n"
               "seeds), to a PNG picture: several views, no display or GPU needed.",
               "meshsal-render"};
  std::string input, output;
  cli::CommonOptions common;
  RenderOptions opt;
  cli::add_input_output(app, input, output, "Output .png file, - for stdout");
  cli::add_render_options(app, opt);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    cli::finish_render_options(app, opt);
    if (output == "-" && ::isatty(STDOUT_FILENO))
      throw IOError("refusing to write a PNG to a terminal (redirect stdout or name a file)");
    if (output != "-" && format_of(output) != "png") throw OptionError("OUTPUT must be a .png file or -");
    Timer t;
    Mesh mesh;
    read_mesh(input, mesh);
    log_info("read " + std::to_string(mesh.n_vertices()) + " vertices, " +
             std::to_string(mesh.n_faces()) + " faces in " + std::to_string(t.seconds()) + " s");
    Timer r;
    const Image image = render(mesh, opt);
    log_info("rendered " + std::to_string(image.width) + "x" + std::to_string(image.height) +
             " in " + std::to_string(r.seconds()) + " s");
    write_png(image, output);
  });
}
