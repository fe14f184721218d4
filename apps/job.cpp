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

#include <atomic>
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

int max_threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

// A new thread starts from the program's default thread count, not this thread's (-j)
void use_threads(int n) {
#ifdef _OPENMP
  omp_set_num_threads(n);
#else
  (void)n;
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
    // The Ncut segments and the fusion's geometric cues need only the geometry, and the Ncut is
    // mostly sequential: with more than one thread, a thread of its own builds the Ncut's graph (a
    // copy) and runs the Ncut while describe computes, and the fusion's geometric cues are made by
    // whichever of the two is free first (the threads only read the mesh until describe stores its
    // descriptors, which waits for them). With one thread (-j 1) the stages run in turn, as before,
    // holding nothing ahead. The same bits either way (each part is deterministic and reads what
    // it read before); messages and errors come in the stages' order.
    const bool want_geometry = job.fusion.enabled();
    struct Beside {  // what the other thread made, and its log lines (written after describe's)
      std::optional<SegmentPlan> plan;
      std::optional<FusionGeometry> geometry;
      std::exception_ptr plan_error, ncut_error, geometry_error;
      std::vector<std::string> log;
    } beside;
    std::optional<FusionGeometry> geometry;  // when this thread made it
    std::exception_ptr geometry_error;
    std::vector<std::string> geometry_log;
    std::atomic<bool> geometry_taken{!want_geometry};
    std::promise<void> graph_promise;
    std::future<void> graph_built = graph_promise.get_future();
    auto make_geometry = [&](std::exception_ptr& error) {
      return ahead([&] { return FusionGeometry(mesh, fusion); }, error);
    };
    std::future<void> other;  // declared last: destroyed (joined) before what it uses
    if (const int threads = max_threads(); threads > 1) {
      try {
        other = std::async(std::launch::async, [&, threads] {
          use_threads(threads);
          LogCapture capture;
          beside.plan = ahead([&] { return SegmentPlan(mesh, job.segment); }, beside.plan_error);
          graph_promise.set_value();  // done with the mesh, unless it takes the geometry below
          if (beside.plan) {
            try {
              beside.plan->ncut();
            } catch (...) {
              beside.ncut_error = std::current_exception();
            }
          }
          if (!geometry_taken.exchange(true)) beside.geometry = make_geometry(beside.geometry_error);
          beside.log = capture.release();
        });
      } catch (const std::system_error&) {
        // no thread to be had: the stages run in turn
      }
    }
    if (other.valid()) {
      try {
        describe(mesh, job.describe, [&] {
          if (!geometry_taken.exchange(true)) {  // free first: the cues here, the Ncut beside
            LogCapture capture;
            geometry = make_geometry(geometry_error);
            geometry_log = capture.release();
            graph_built.wait();  // the other thread reads the mesh until its graph is built
          } else {
            other.wait();  // it is making the cues from the mesh
          }
        });
      } catch (...) {
        geometry_taken = true;  // the other thread need not make them (it may have begun)
        throw;
      }
      write_log_lines(geometry_log);
    } else {
      describe(mesh, job.describe);
    }
    stage_done("describe");
    if (other.valid()) {
      other.get();
      write_log_lines(beside.log);
      if (beside.plan_error) std::rethrow_exception(beside.plan_error);
      if (beside.ncut_error) std::rethrow_exception(beside.ncut_error);
      if (beside.geometry || beside.geometry_error) {
        geometry = std::move(beside.geometry);
        geometry_error = beside.geometry_error;
      }
      segment(mesh, *beside.plan);
      beside.plan.reset();  // the graph's memory
    } else {
      segment(mesh, job.segment);
    }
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
