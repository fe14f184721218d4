#include <meshsal/error.h>
#include <meshsal/log.h>
#include <meshsal/prior.h>
#include <meshsal/properties.h>
#include <meshsal/validate.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace meshsal {

HeightPriorResult height_prior(Mesh& mesh, const HeightPriorOptions& o) {
  if (!(o.weight >= 0.0 && o.weight <= 1.0))
    throw OptionError("prior: the height prior's weight must be in [0, 1]");
  const auto hs = props::require(mesh, props::saliency, "prior");
  validate_stage_inputs(mesh, "prior");
  if (!run_record(mesh, "prior").empty())
    throw InputError("prior: meshsal.saliency already has a height prior in it (meshsal.run.prior); "
                     "mix it into a map once");
  HeightPriorResult r;
  const std::vector<double> h = height_map(mesh, o.up, &r.min_height, &r.max_height);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (auto v : mesh.vertices()) {
    const double s = mesh.property(hs, v);
    if (!std::isfinite(s))
      throw InputError("prior: meshsal.saliency is not finite at vertex " + std::to_string(v.idx()));
    if (!mesh.is_isolated(v)) lo = std::min(lo, s), hi = std::max(hi, s);
  }
  if (hi >= lo) r.min_value = lo, r.max_value = hi;
  // (not minmax_normalise: a vertex without a face keeps its clamped share of the map)
  const double range = hi - lo;
  for (auto v : mesh.vertices()) {
    const double s = mesh.property(hs, v);
    const double n = range > 0.0 ? std::clamp((s - lo) / range, 0.0, 1.0) : 0.0;
    mesh.property(hs, v) = static_cast<float>((1.0 - o.weight) * n + o.weight * h[std::size_t(v.idx())]);
  }
  RunRecord rec("prior");
  rec.option("prior", "height")
      .option("weight", o.weight)
      .option("up", up_axis_name(o.up))
      .result("min_height", r.min_height)
      .result("max_height", r.max_height)
      .result("min_value", r.min_value)
      .result("max_value", r.max_value);
  store_run_record(mesh, rec);
  std::ostringstream msg;
  msg << "prior: height along " << up_axis_name(o.up) << " mixed in with weight " << o.weight;
  log_info(msg.str());
  return r;
}

}  // namespace meshsal
