// apps/job.h: the whole job of `meshsal` (describe → segment → saliency → smooth → fusion, or a
// baseline; then the height prior, the --keep files and the --render picture), shared by the
// executable (meshsal-all.cpp) and the Python binding (python/), so that both take the same flags
// and give the same map.
#pragma once

#include "cli.h"

#include "options_baselines.h"
#include "options_fusion.h"
#include "options_prior.h"

#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/fusion.h>
#include <meshsal/mesh.h>
#include <meshsal/render.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <CLI/CLI.hpp>

#include <string>

namespace meshsal::cli {

/// Every flag of the job but INPUT, OUTPUT and the common ones, bound to the library's options.
struct JobOptions {
  std::string keep;     ///< --keep DIR: each stage's .om ("" = none)
  std::string picture;  ///< --render PNG ("" = none)
  DescribeOptions describe;
  SegmentOptions segment;
  SaliencyOptions saliency;
  SmoothOptions smooth;
  Lee2005Options lee;
  RenderOptions render = default_render();
  Method method = Method::Meshsal;
  PriorFlags prior;
  FusionFlags fusion;

  static RenderOptions default_render() {
    RenderOptions r;
    r.property = "meshsal.saliency";
    return r;
  }
};

/// Adds --keep, every stage's group, --method, the Lee 2005 and prior groups, --render and the
/// render group, in this order (the order of `meshsal --help`).
void add_job_options(CLI::App& app, JobOptions& job);

/// After parsing: creates the --keep folder (IOError), finishes the render options (OptionError)
/// and copies the one --up where it is used.
void finish_job_options(const CLI::App& app, JobOptions& job);

/// Runs the job on a mesh as read: the four stages and the fusion (or the baseline of --method),
/// each stage's .om into --keep, then the height prior. `fusion` is `job.fusion.resolved()`
/// (resolved by the caller before the mesh is read, so that a bad weights file fails first).
/// Returns whether the four stages ran (false: a baseline).
bool run_job(Mesh& mesh, const JobOptions& job, const FusionOptions& fusion);

/// The --render picture, when asked for.
void render_job_picture(const Mesh& mesh, const JobOptions& job);

}  // namespace meshsal::cli
