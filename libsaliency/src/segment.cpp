#include <meshsal/error.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/segment.h>
#include <meshsal/validate.h>

#include "segment_graph.h"
#include "spatial.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace meshsal {
namespace {

void check_options(const SegmentOptions& o) {
  auto fail = [](const std::string& what) { throw OptionError("segment: " + what); };
  if (o.segments < 1) fail("segments must be >= 1");
  if (o.patches < 1) fail("patches must be >= 1");
  if (!(o.eta >= 0) || !std::isfinite(o.eta)) fail("eta must be a finite number >= 0");
  if (!(o.concave_factor > 0) || !std::isfinite(o.concave_factor))
    fail("concave factor must be a finite number > 0");
  if (!(o.diagonal_offset > 0) || !std::isfinite(o.diagonal_offset))
    fail("diagonal offset must be a finite number > 0");
  if (o.multilevel_above < 1) fail("multilevel threshold must be >= 1");
  if (o.supervertices < 2) fail("supervertices must be >= 2");
  if (!(o.crease_cost >= 0) || !std::isfinite(o.crease_cost)) fail("crease cost must be a finite number >= 0");
  if (o.refine_passes < 0) fail("refine passes must be >= 0");
  if (!(o.min_fragment >= 0 && o.min_fragment <= 1)) fail("min fragment must be in [0, 1]");
  if (o.min_patches_per_segment < 1) fail("min patches per segment must be >= 1");
  if (o.patch_iterations < 0 || o.patch_iterations > 100) fail("patch iterations must be in [0, 100]");
  if (!(o.descriptor_weight >= 0) || !std::isfinite(o.descriptor_weight))
    fail("descriptor weight must be a finite number >= 0");
}

const char* method_name(SegmentMethod m) {
  switch (m) {
    case SegmentMethod::Direct: return "direct";
    case SegmentMethod::Multilevel: return "multilevel";
    case SegmentMethod::Auto: break;
  }
  return "auto";
}

// The descriptors' length; throws when they are missing or empty.
int descriptor_length(const Mesh& mesh) {
  const auto h = props::require(mesh, props::zernike, "segment");
  const int dim = mesh.n_vertices() ? static_cast<int>(mesh.property(h, Mesh::VertexHandle(0)).size()) : 0;
  if (dim == 0) throw InputError("segment: meshsal.zernike is empty (run meshsal-describe again)");
  return dim;
}

// Row-major n × dim copy of the descriptors (validate_descriptors has checked them).
std::vector<float> descriptor_matrix(const Mesh& mesh, int dim) {
  const auto h = props::require(mesh, props::zernike, "segment");
  std::vector<float> z(mesh.n_vertices() * static_cast<std::size_t>(dim));
  const int n = static_cast<int>(mesh.n_vertices());
#pragma omp parallel for schedule(static, 4096)
  for (int i = 0; i < n; ++i) {  // each vertex its own row
    const std::vector<float>& d = mesh.property(h, Mesh::VertexHandle(i));
    std::copy(d.begin(), d.end(), z.begin() + static_cast<std::ptrdiff_t>(i) * dim);
  }
  return z;
}

// Vertices on no face take the ids of the nearest vertex on a face (smallest index on ties).
void label_isolated(const detail::VertexGraph& g, std::vector<int>& segment, std::vector<int>& patch) {
  std::vector<int> surface, isolated;
  for (int v = 0; v < g.n(); ++v) (g.isolated(v) ? isolated : surface).push_back(v);
  if (isolated.empty()) return;
  std::vector<Vec3> points(surface.size());
  double mean_edge = 0;
  for (std::size_t i = 0; i < surface.size(); ++i) points[i] = g.point[surface[i]];
  for (int v = 0; v < g.n(); ++v)
    for (int k = g.start[v]; k < g.start[v + 1]; ++k) mean_edge += g.length(v, k);
  mean_edge = g.adj.empty() ? 0.0 : mean_edge / static_cast<double>(g.adj.size());
  Vec3 lo = points[0], hi = points[0];
  for (const Vec3& p : g.point) lo.minimize(p), hi.maximize(p);
  const double extent = (hi - lo).norm();
  const double start = mean_edge > 0 ? mean_edge : (extent > 0 ? extent / 100 : 1.0);
  const detail::PointGrid grid(points, start);
  for (int v : isolated) {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    // widen the search until a vertex is found: at the latest when r exceeds the extent
    for (double r = start; best < 0; r *= 2)
      grid.for_each_within(g.point[v], r, [&](int i) {
        const double d = (points[i] - g.point[v]).sqrnorm();
        if (d < best_d || (d == best_d && i < best)) best_d = d, best = i;
      });
    segment[v] = segment[surface[best]];
    patch[v] = patch[surface[best]];
  }
}

}  // namespace

struct SegmentPlan::Impl {
  SegmentOptions options;
  std::size_t n_vertices = 0, n_faces = 0;
  detail::VertexGraph graph;
  detail::SegmentsInfo info;
  std::vector<int> segment_id;
  double seconds = 0;  // the graph and the Ncut
  bool done = false;
};

SegmentPlan::SegmentPlan(const Mesh& mesh, const SegmentOptions& o) : impl_(std::make_unique<Impl>()) {
  check_options(o);
  if (mesh.n_faces() == 0) throw InputError("segment: the mesh has no faces");
  Timer timer;
  impl_->options = o;
  impl_->n_vertices = mesh.n_vertices();
  impl_->n_faces = mesh.n_faces();
  impl_->graph = detail::build_vertex_graph(mesh, o);
  impl_->seconds = timer.seconds();
}

SegmentPlan::SegmentPlan(SegmentPlan&&) noexcept = default;
SegmentPlan& SegmentPlan::operator=(SegmentPlan&&) noexcept = default;
SegmentPlan::~SegmentPlan() = default;

const SegmentOptions& SegmentPlan::options() const {
  if (!impl_) throw std::logic_error("segment: a SegmentPlan used after it was moved from");
  return impl_->options;
}

void SegmentPlan::ncut() {
  if (!impl_) throw std::logic_error("segment: a SegmentPlan used after it was moved from");
  if (impl_->done) return;
  Timer timer;
  impl_->segment_id = detail::ncut_segments(impl_->graph, impl_->options, impl_->info);
  impl_->seconds += timer.seconds();
  impl_->done = true;
}

struct SegmentPlanAccess {
  static SegmentPlan::Impl& of(SegmentPlan& plan) { return *plan.impl_; }
};

namespace {

// The patches and the stored ids, from a plan; the descriptors validated, of length dim.
SegmentResult segment_with(Mesh& mesh, SegmentPlan& plan, int dim) {
  const SegmentOptions& o = plan.options();
  auto& p = SegmentPlanAccess::of(plan);
  if (mesh.n_vertices() != p.n_vertices || mesh.n_faces() != p.n_faces)
    throw InputError("segment: the mesh has " + std::to_string(mesh.n_vertices()) + " vertices and " +
                     std::to_string(mesh.n_faces()) + " faces, its plan was made for " +
                     std::to_string(p.n_vertices) + " and " + std::to_string(p.n_faces));
  plan.ncut();
  const detail::VertexGraph& g = p.graph;
  std::vector<int> segment_id = p.segment_id;

  SegmentResult result;
  result.segments = p.info.count;
  result.components = p.info.components;
  result.coarse_nodes = p.info.coarse_nodes;
  result.ncut = detail::ncut_of(g, segment_id);
  result.seconds_segments = p.seconds;

  Timer patch_timer;
  // made only now, so that it is not held through the Ncut solve (the stage's peak of memory)
  const std::vector<float> z = descriptor_matrix(mesh, dim);
  std::vector<int> patch_id = detail::grow_patches(g, segment_id, p.info.count, z, dim, o, result.patches);
  label_isolated(g, segment_id, patch_id);
  result.seconds_patches = patch_timer.seconds();

  const auto hs = props::get_or_add(mesh, props::segment);
  const auto hp = props::get_or_add(mesh, props::patch);
  for (auto v : mesh.vertices()) {
    mesh.property(hs, v) = segment_id[v.idx()];
    mesh.property(hp, v) = patch_id[v.idx()];
  }
  RunRecord rec("segment");
  rec.option("segments", o.segments)
      .option("patches", o.patches)
      .option("eta", o.eta)
      .option("concave_factor", o.concave_factor)
      .option("diagonal_offset", o.diagonal_offset)
      .option("method", method_name(o.method))
      .option("multilevel_above", o.multilevel_above)
      .option("supervertices", o.supervertices)
      .option("crease_cost", o.crease_cost)
      .option("refine_passes", o.refine_passes)
      .option("min_fragment", o.min_fragment)
      .option("min_patches_per_segment", o.min_patches_per_segment)
      .option("patch_iterations", o.patch_iterations)
      .option("descriptor_weight", o.descriptor_weight)
      .result("segments", result.segments)
      .result("patches", result.patches)
      .result("ncut", result.ncut)
      .result("components", result.components)
      .result("coarse_nodes", result.coarse_nodes);  // no timings: same input, same bytes
  store_run_record(mesh, rec);

  std::ostringstream msg;
  msg << "segment: " << result.segments << " segments (Ncut " << result.ncut << "), "
      << result.patches << " patches, " << result.components << " component(s)";
  if (result.coarse_nodes) msg << ", multilevel on " << result.coarse_nodes << " supervertices";
  msg << "; " << result.seconds_segments << " s + " << result.seconds_patches << " s";
  log_info(msg.str());
  return result;
}

}  // namespace

SegmentResult segment(Mesh& mesh, const SegmentOptions& o) {
  check_options(o);
  validate_stage_inputs(mesh, "segment");
  const int dim = descriptor_length(mesh);
  SegmentPlan plan(mesh, o);
  return segment_with(mesh, plan, dim);
}

SegmentResult segment(Mesh& mesh, SegmentPlan& plan) {
  validate_stage_inputs(mesh, "segment");
  return segment_with(mesh, plan, descriptor_length(mesh));
}

double ncut_value(const Mesh& mesh, const std::vector<int>& labels, const SegmentOptions& o) {
  if (labels.size() != mesh.n_vertices())
    throw InputError("ncut_value: " + std::to_string(labels.size()) + " labels for " +
                     std::to_string(mesh.n_vertices()) + " vertices");
  for (int l : labels)
    if (l < 0) throw InputError("ncut_value: negative segment id");
  return detail::ncut_of(detail::build_vertex_graph(mesh, o), labels);
}

std::vector<int> geodesic_voronoi(const Mesh& mesh, int parts) {
  const detail::VertexGraph g = detail::build_vertex_graph(mesh, SegmentOptions{});
  std::vector<int> on_face(g.n()), nodes, component;
  for (int v = 0; v < g.n(); ++v) {
    on_face[v] = g.isolated(v) ? -1 : 0;
    if (!g.isolated(v)) nodes.push_back(v);
  }
  // every component needs a seed of its own, or its vertices would stay unlabelled
  parts = std::max(parts, detail::connected_pieces(g, on_face, component));
  std::vector<detail::SeedNode> node = detail::seed_nodes(on_face);
  detail::farthest_point_seeds(g, detail::EdgeCost{}, nodes, 0, parts, node);
  std::vector<int> nearest(g.n(), -1);
  for (int v : nodes) nearest[v] = node[v].nearest;
  return nearest;
}

}  // namespace meshsal
