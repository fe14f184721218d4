#include "job.h"

#include "options_describe.h"
#include "options_render.h"
#include "options_saliency.h"
#include "options_segment.h"
#include "options_smooth.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/prior.h>

#include <exception>
#include <filesystem>
#include <future>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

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

namespace {

// f() now, or what it throws kept in `error` for later: the job computes some parts ahead and
// reports their errors where the stage they belong to would have.
template <class F>
auto ahead(F&& f, std::exception_ptr& error) -> std::optional<decltype(f())> {
  try {
    return f();
  } catch (...) {
    error = std::current_exception();
    return std::nullopt;
  }
}

bool several_threads() {
#ifdef _OPENMP
  return omp_get_max_threads() > 1;
#else
  return false;
#endif
}

}  // namespace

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
    // The Ncut segments need only the geometry, and their solve is mostly sequential: with more
    // than one thread, their graph is copied now and the Ncut runs on a thread of its own while
    // describe and the fusion's geometric cues (parallel loops) run. With one thread (-j 1) the
    // stages run in turn, as before, holding nothing ahead. The same bits either way (each part
    // is deterministic and reads what it read before); errors come in the stages' order.
    std::exception_ptr plan_error, geometry_error;
    std::optional<SegmentPlan> plan;
    if (several_threads()) plan = ahead([&] { return SegmentPlan(mesh, job.segment); }, plan_error);
    struct Ran {
      std::vector<std::string> log;  // its lines, written where the segment stage's belong
      std::exception_ptr error;
    };
    std::future<Ran> ncut;  // after `plan`: destroyed (joined) first
    if (plan) {
      try {
        ncut = std::async(std::launch::async, [&p = *plan] {
          Ran ran;
          LogCapture capture;
          try {
            p.ncut();
          } catch (...) {
            ran.error = std::current_exception();
          }
          ran.log = capture.release();
          return ran;
        });
      } catch (const std::system_error&) {
        // no thread to be had: the Ncut runs in turn, inside segment()
      }
    }
    describe(mesh, job.describe);
    stage_done("describe");
    std::optional<FusionGeometry> geometry;
    if (job.fusion.enabled() && ncut.valid())  // ahead only while the Ncut runs beside it
      geometry = ahead([&] { return FusionGeometry(mesh, fusion); }, geometry_error);
    if (ncut.valid()) {
      const Ran ran = ncut.get();
      write_log_lines(ran.log);
      if (ran.error) std::rethrow_exception(ran.error);
    }
    if (plan_error) std::rethrow_exception(plan_error);
    if (plan) segment(mesh, *plan);
    else segment(mesh, job.segment);
    plan.reset();  // the graph's memory
    stage_done("segment");
    saliency(mesh, job.saliency);
    stage_done("saliency");
    smooth(mesh, job.smooth);
    if (job.fusion.enabled()) {
      if (geometry_error) std::rethrow_exception(geometry_error);
      if (geometry) fuse(mesh, fusion, *geometry);
      else fuse(mesh, fusion);
    }
  }
  if (job.prior.enabled()) height_prior(mesh, job.prior.options());
  return stages;
}

void render_job_picture(const Mesh& mesh, const JobOptions& job) {
  if (!job.picture.empty()) render_to_png(mesh, job.render, job.picture);
}

}  // namespace meshsal::cli
