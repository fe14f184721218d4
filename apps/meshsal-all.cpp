// meshsal IN OUT: the whole job, describe → segment → saliency → smooth (and the fusion that makes
// the default map, fusion.h) in one process, with every stage's flags (built from meshsal-all.cpp: the target name `meshsal` is the library's). The
// result is the same as piping the four stage executables:
//   meshsal-describe IN - | meshsal-segment - - | meshsal-saliency - - | meshsal-smooth - OUT
// The job itself is apps/job.h, which the Python binding (python/) runs too.
#include "cli.h"

#include "job.h"
#include "saliency_output.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>

#include <sstream>

int main(int argc, char** argv) {
  using namespace meshsal;
  CLI::App app{"Computes the saliency map of a mesh (absorbing Markov chains over Zernike patches):\n"
               "describe, segment, saliency and smooth in one run. OUTPUT by extension: .om (every\n"
               "property), .ply (viridis colours + quality), .txt (one value per input vertex).",
               "meshsal"};
  std::string input, output;
  cli::CommonOptions common;
  cli::JobOptions job;
  cli::add_input_output(app, input, output, "Output .om, .ply or .txt file, - for .om on stdout");
  cli::add_job_options(app, job);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    cli::check_saliency_output(output);
    cli::check_output_target(output);
    cli::finish_job_options(app, job);
    const FusionOptions fusion_options = job.fusion.resolved();  // a bad weights file fails before the work
    Timer total;
    Mesh mesh;
    read_mesh(input, mesh);
    {
      std::ostringstream read_msg;  // with -v: where the reading ends (benchmarks/timeline.py)
      read_msg << "read: " << mesh.n_vertices() << " vertices, " << mesh.n_faces() << " faces, "
               << total.seconds() << " s";
      log_info(read_msg.str());
    }
    const bool stages = cli::run_job(mesh, job, fusion_options);
    cli::write_saliency_output(mesh, output);
    cli::render_job_picture(mesh, job);
    if (!stages) return;  // (a baseline: no timing line)
    std::ostringstream msg;
    msg << "meshsal: " << mesh.n_vertices() << " vertices in " << total.seconds() << " s";
    log_info(msg.str());
  });
}
