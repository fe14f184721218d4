// benchmarks/stage_times.h: the whole job on a mesh, each stage timed (wall seconds).
#pragma once

#include <meshsal/describe.h>
#include <meshsal/fusion.h>
#include <meshsal/log.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <array>

namespace meshsal::bench {

/// {describe, segment, saliency, smooth, fusion, total} seconds of one run on `m`, in place (the
/// default map: the fusion after the smooth stage, fusion.h). Give it a copy to keep the input, or
/// a mesh read for this run, so that the process holds one mesh (its peak is then the job's; an
/// OpenMesh mesh has no move constructor, so std::move would copy).
inline std::array<double, 6> stage_times(Mesh& m, const SaliencyOptions& so, const DescribeOptions& d = {}) {
  std::array<double, 6> t{};
  Timer total;
  Timer step;
  describe(m, d);
  t[0] = step.seconds();
  step = Timer();
  segment(m);
  t[1] = step.seconds();
  step = Timer();
  saliency(m, so);
  t[2] = step.seconds();
  step = Timer();
  smooth(m);
  t[3] = step.seconds();
  step = Timer();
  fuse(m);
  t[4] = step.seconds();
  t[5] = total.seconds();
  return t;
}

}  // namespace meshsal::bench
