#include "job.h"

#include "options_describe.h"
#include "options_render.h"
#include "options_saliency.h"
#include "options_segment.h"
#include "options_smooth.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/prior.h>

#include <filesystem>
#include <system_error>

namespace meshsal::cli {

void add_job_options(CLI::App& app, JobOptions& job) {
  app.add_option("--keep", job.keep, "Also write each stage's .om (describe.om, segment.om, saliency.om) "
                                     "into this folder (created if absent)");
  add_describe_options(app, job.describe);
  add_segment_options(app, job.segment);
  add_saliency_options(app, job.saliency);
  add_smooth_options(app, job.smooth);
  add_fusion_options(app, job.fusion);
  add_method_option(app, job.method);  // the baselines write the same meshsal.saliency
  add_lee2005_options(app, job.lee);
  add_prior_options(app, job.prior);  // after any method; its --up is the render group's
  app.add_option("--render", job.picture, "Also draw the map to this PNG (views and colours: the "
                                          "render options below, as meshsal-render has them)");
  add_render_options(app, job.render);
}

void finish_job_options(const CLI::App& app, JobOptions& job) {
  if (!job.keep.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(job.keep, ec);
    if (ec) throw IOError("cannot create --keep folder " + job.keep + ": " + ec.message());
  }
  finish_render_options(app, job.render);
  job.prior.up = job.saliency.up = job.render.up;  // the one --up
}

bool run_job(Mesh& mesh, const JobOptions& job, const FusionOptions& fusion) {
  auto stage_done = [&](const char* stage) {
    if (!job.keep.empty())
      write_mesh(mesh, (std::filesystem::path(job.keep) / (std::string(stage) + ".om")).string());
  };
  const bool stages = job.method == Method::Meshsal;
  if (!stages) {  // a baseline instead of the four stages
    if (job.method == Method::Lee2005) lee2005(mesh, job.lee);
    else curvature_saliency(mesh);
  } else {
    describe(mesh, job.describe);
    stage_done("describe");
    segment(mesh, job.segment);
    stage_done("segment");
    saliency(mesh, job.saliency);
    stage_done("saliency");
    smooth(mesh, job.smooth);
    if (job.fusion.enabled()) fuse(mesh, fusion);
  }
  if (job.prior.enabled()) height_prior(mesh, job.prior.options());
  return stages;
}

void render_job_picture(const Mesh& mesh, const JobOptions& job) {
  if (!job.picture.empty()) render_to_png(mesh, job.render, job.picture);
}

}  // namespace meshsal::cli
