// meshsal-segment IN OUT: Ncut segments and descriptor-aware patches (vertex properties
// meshsal.segment and meshsal.patch); optionally a PLY coloured by either, for MeshLab.
#include "cli.h"

#include "options_segment.h"

#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/segment.h>

int main(int argc, char** argv) {
  using namespace meshsal;
  CLI::App app{"Cuts a mesh that meshsal-describe has processed into about --segments normalized-cut\n"
               "segments, and each segment into patches of similar Zernike descriptors (about --patches\n"
               "in all). Writes the vertex properties meshsal.segment and meshsal.patch of an .om file,\n"
               "with every property the input had.",
               "meshsal-segment"};
  std::string input, output, ply;
  cli::CommonOptions common;
  SegmentOptions opt;
  std::string color_by = "segment";
  cli::add_input_output(app, input, output, "Output .om file, - for stdout");
  cli::add_segment_options(app, opt);
  app.add_option("--ply", ply, "Also write a PLY with a distinct colour per segment or patch (for MeshLab)");
  app.add_option("--color-by", color_by, "What the PLY's colours show: segment or patch")
      ->check(CLI::IsMember({"segment", "patch"}))
      ->capture_default_str();
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    cli::check_output_target(output);
    if (format_of(output) != "om") throw OptionError("OUTPUT must be an .om file or -");
    if (!ply.empty() && format_of(ply) != "ply") throw OptionError("--ply must name a .ply file");
    if (ply == "-" && output == "-") throw OptionError("--ply and OUTPUT cannot both be stdout");
    Timer t;
    Mesh mesh;
    read_mesh(input, mesh);
    log_info("read " + std::to_string(mesh.n_vertices()) + " vertices, " +
             std::to_string(mesh.n_faces()) + " faces in " + std::to_string(t.seconds()) + " s");
    segment(mesh, opt);
    write_mesh(mesh, output);
    if (!ply.empty()) {
      PlyExport exp;
      exp.color_property = color_by == "patch" ? props::patch.name : props::segment.name;
      write_ply(mesh, ply, exp);
    }
  });
}
