// benchmarks/stage_times.h: the whole job on a copy of a mesh, each stage timed (wall seconds).
#pragma once

#include <meshsal/describe.h>
#include <meshsal/fusion.h>
#include <meshsal/log.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <array>

namespace meshsal::bench {

/// {describe, segment, saliency, smooth, fusion, total} seconds of one run on a copy of `input`
/// (the default map: the fusion after the smooth stage, fusion.h).
inline std::array<double, 6> stage_times(const Mesh& input, const SaliencyOptions& so) {
  Mesh m = input;
  std::array<double, 6> t{};
  Timer total;
  Timer step;
  describe(m);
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
