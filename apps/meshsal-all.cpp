// meshsal IN OUT: the whole job, describe → segment → saliency → smooth (and the fusion that makes
// the default map, fusion.h) in one process, with every stage's flags (built from meshsal-all.cpp: the target name `meshsal` is the library's). The
// result is the same as piping the four stage executables:
//   meshsal-describe IN - | meshsal-segment - - | meshsal-saliency - - | meshsal-smooth - OUT
#include "cli.h"

#include "options_baselines.h"
#include "options_describe.h"
#include "options_fusion.h"
#include "options_prior.h"
#include "options_render.h"
#include "options_saliency.h"
#include "options_segment.h"
#include "options_smooth.h"
#include "saliency_output.h"

#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/fusion.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/render.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <filesystem>
#include <sstream>
#include <system_error>

int main(int argc, char** argv) {
  using namespace meshsal;
  CLI::App app{"Computes the saliency map of a mesh (absorbing Markov chains over Zernike patches):\n"
               "describe, segment, saliency and smooth in one run. OUTPUT by extension: .om (every\n"
               "property), .ply (viridis colours + quality), .txt (one value per input vertex).",
               "meshsal"};
  std::string input, output, keep, picture;
  cli::CommonOptions common;
  DescribeOptions describe_options;
  SegmentOptions segment_options;
  SaliencyOptions saliency_options;
  SmoothOptions smooth_options;
  Lee2005Options lee_options;
  RenderOptions render_options;
  render_options.property = "meshsal.saliency";
  cli::Method method = cli::Method::Meshsal;
  cli::PriorFlags prior;
  cli::FusionFlags fusion;
  cli::add_input_output(app, input, output, "Output .om, .ply or .txt file, - for .om on stdout");
  app.add_option("--keep", keep, "Also write each stage's .om (describe.om, segment.om, saliency.om) "
                                 "into this folder (created if absent)");
  cli::add_describe_options(app, describe_options);
  cli::add_segment_options(app, segment_options);
  cli::add_saliency_options(app, saliency_options);
  cli::add_smooth_options(app, smooth_options);
  cli::add_fusion_options(app, fusion);
  cli::add_method_option(app, method);  // the baselines write the same meshsal.saliency
  cli::add_lee2005_options(app, lee_options);
  cli::add_prior_options(app, prior);  // after any method; its --up is the render group's
  app.add_option("--render", picture, "Also draw the map to this PNG (views and colours: the "
                                      "render options below, as meshsal-render has them)");
  cli::add_render_options(app, render_options);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    cli::check_saliency_output(output);
    cli::check_output_target(output);
    if (!keep.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(keep, ec);
      if (ec) throw IOError("cannot create --keep folder " + keep + ": " + ec.message());
    }
    cli::finish_render_options(app, render_options);
    prior.up = saliency_options.up = render_options.up;  // the one --up
    auto finish = [&](Mesh& m) {
      if (prior.enabled()) height_prior(m, prior.options());
      cli::write_saliency_output(m, output);
      if (!picture.empty()) render_to_png(m, render_options, picture);
    };
    auto stage_done = [&](const Mesh& m, const char* stage) {
      if (!keep.empty()) write_mesh(m, (std::filesystem::path(keep) / (std::string(stage) + ".om")).string());
    };
    const FusionOptions fusion_options = fusion.resolved();  // a bad weights file fails before the work
    Timer total;
    Mesh mesh;
    read_mesh(input, mesh);
    if (method != cli::Method::Meshsal) {  // a baseline instead of the four stages
      if (method == cli::Method::Lee2005) lee2005(mesh, lee_options);
      else curvature_saliency(mesh);
      finish(mesh);
      return;
    }
    describe(mesh, describe_options);
    stage_done(mesh, "describe");
    segment(mesh, segment_options);
    stage_done(mesh, "segment");
    saliency(mesh, saliency_options);
    stage_done(mesh, "saliency");
    smooth(mesh, smooth_options);
    if (fusion.enabled()) fuse(mesh, fusion_options);
    finish(mesh);
    std::ostringstream msg;
    msg << "meshsal: " << mesh.n_vertices() << " vertices in " << total.seconds() << " s";
    log_info(msg.str());
  });
}
