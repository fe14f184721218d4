// The patches: SLIC-like clusters of geodesic distance and Zernike descriptor inside each segment.
#include "segment_graph.h"
#include "select.h"

#include <meshsal/log.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <string>
#include <tuple>

namespace meshsal {
namespace detail {
namespace {

// Median of ‖z_u − z_v‖ / |uv| over the mesh's edges: how fast descriptors typically change
// along the surface; 0 when they do not change (or no edge has a length).
// In parallel, each edge's value computed as one thread would (the median is a value: the order
// they are stored in does not change it).
double median_descriptor_gradient(const VertexGraph& g, const std::vector<float>& z, int dim) {
  const int n = g.n();
  auto counted = [&](int v, int e) { return g.adj[e] > v && g.length(v, e) > 0; };
  std::vector<std::size_t> first(static_cast<std::size_t>(n) + 1, 0);  // vertex v's values from first[v]
#pragma omp parallel for schedule(static, 4096)
  for (int v = 0; v < n; ++v) {
    std::size_t c = 0;
    for (int e = g.start[v]; e < g.start[v + 1]; ++e) c += counted(v, e);
    first[static_cast<std::size_t>(v) + 1] = c;
  }
  for (int v = 0; v < n; ++v) first[static_cast<std::size_t>(v) + 1] += first[static_cast<std::size_t>(v)];
  std::vector<double> gradient(first[static_cast<std::size_t>(n)]);
#pragma omp parallel for schedule(static, 4096)
  for (int v = 0; v < n; ++v) {
    std::size_t at = first[static_cast<std::size_t>(v)];
    for (int e = g.start[v]; e < g.start[v + 1]; ++e) {
      const int u = g.adj[e];
      const double length = g.length(v, e);
      if (u <= v || !(length > 0)) continue;  // counted(v, e), its length kept
      double d2 = 0;
      for (int c = 0; c < dim; ++c) {
        const double d = static_cast<double>(z[static_cast<std::size_t>(u) * dim + c]) -
                         z[static_cast<std::size_t>(v) * dim + c];
        d2 += d * d;
      }
      gradient[at++] = std::sqrt(d2) / length;
    }
  }
  if (gradient.empty()) return 0.0;
  return kth_smallest(gradient, gradient.size() / 2);
}

// A vertex's distance to a patch's descriptor, kept while the patch grows into it from several
// of its neighbours (the patch descriptors change between growths: `patch` -1 is reset).
struct DescriptorCache {
  double distance = 0;
  int patch = -1;
};

// The patches of one segment (its `members`, sorted). Writes each member's patch index within
// the segment to node[v].nearest (node[v].region is the vertex's segment). The work runs on the
// segment's own compact copy of the graph, the points, areas and descriptors, numbered in member
// order (so every tie between equal keys still goes to the lower vertex id); only the members'
// entries of `node` are touched, so segments can run in parallel on one array.
void segment_patches(const VertexGraph& g, int s, const std::vector<int>& members, int count,
                     const std::vector<float>& z_all, int dim, double alpha, int iterations,
                     std::vector<SeedNode>& node) {
  const RegionGraph r = region_graph(g, EdgeCost{}, members, s, node);
  const int m = r.size();
  std::vector<SeedNode> state;
  std::vector<int> centre = farthest_point_seeds(r, count, state);
  const int n_patches = static_cast<int>(centre.size());
  const std::size_t d = static_cast<std::size_t>(dim);
  std::vector<float> z(static_cast<std::size_t>(m) * d);
  std::vector<double> area(static_cast<std::size_t>(m));
  std::vector<Vec3> point(static_cast<std::size_t>(m));
  for (int l = 0; l < m; ++l) {
    const int v = members[l];
    std::copy_n(z_all.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(v) * d), d,
                z.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(l) * d));
    area[l] = g.area[v], point[l] = g.point[v];
  }
  std::vector<double> zc(static_cast<std::size_t>(n_patches) * d);
  for (int p = 0; p < n_patches; ++p)
    for (int c = 0; c < dim; ++c) zc[static_cast<std::size_t>(p) * d + c] = z[static_cast<std::size_t>(centre[p]) * d + c];

  std::vector<DescriptorCache> cache(static_cast<std::size_t>(m));
  auto descriptor_distance = [&](int v, int p) {
    DescriptorCache& c = cache[static_cast<std::size_t>(v)];
    if (c.patch == p) return c.distance;
    double d2 = 0;
    for (int k = 0; k < dim; ++k) {
      const double dk = z[static_cast<std::size_t>(v) * d + k] - zc[static_cast<std::size_t>(p) * d + k];
      d2 += dk * dk;
    }
    c.patch = p;
    return c.distance = std::sqrt(d2);
  };
  // (key, geodesic distance, vertex, patch), smallest key first; a vertex's key is state.dist,
  // its patch state.nearest (-1 until it joins one)
  using Entry = std::tuple<double, double, int, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> front;
  auto relax = [&](int v, double geodesic, int p) {
    for (int e = r.start[v]; e < r.start[v + 1]; ++e) {
      const int u = r.adj[e];
      SeedNode& nu = state[static_cast<std::size_t>(u)];
      if (nu.nearest >= 0) continue;
      const double gu = geodesic + r.cost[e];
      const double du = alpha > 0 ? alpha * descriptor_distance(u, p) : 0.0;
      const double k = std::sqrt(gu * gu + du * du);
      if (k < nu.dist) nu.dist = k, front.emplace(k, gu, u, p);
    }
  };
  // Each vertex joins the patch whose growth reaches it with the smallest key. The centres are
  // fixed first, so no patch is empty, and a vertex only joins from an adjacent member: patches
  // are connected.
  auto grow = [&] {
    for (int v = 0; v < m; ++v) {
      state[v].dist = std::numeric_limits<double>::infinity(), state[v].nearest = -1;
      cache[static_cast<std::size_t>(v)].patch = -1;
    }
    for (int p = 0; p < n_patches; ++p) state[centre[p]].nearest = p;
    for (int p = 0; p < n_patches; ++p) relax(centre[p], 0.0, p);
    while (!front.empty()) {
      const auto [k, geodesic, v, p] = front.top();
      front.pop();
      if (state[v].nearest >= 0) continue;
      state[v].nearest = p;
      relax(v, geodesic, p);
    }
  };

  grow();
  std::vector<double> weight(n_patches);
  std::vector<Vec3> centroid(n_patches);
  std::vector<double> best(n_patches);
  for (int it = 0; it < iterations; ++it) {
    // SLIC's update: the centre moves to the member nearest the patch's area centroid and
    // carries the patch's mean descriptor (the patch descriptor of the saliency stage)
    std::fill(weight.begin(), weight.end(), 0.0);
    std::fill(centroid.begin(), centroid.end(), Vec3(0, 0, 0));
    std::fill(zc.begin(), zc.end(), 0.0);
    std::vector<int> size(n_patches, 0);
    for (int v = 0; v < m; ++v) {
      const int p = state[v].nearest;
      const double w = area[v] > 0 ? area[v] : 1e-300;  // zero-area vertices still count
      weight[p] += w;
      centroid[p] += w * point[v];
      ++size[p];
      for (int c = 0; c < dim; ++c) zc[static_cast<std::size_t>(p) * d + c] += z[static_cast<std::size_t>(v) * d + c];
    }
    for (int p = 0; p < n_patches; ++p) {
      centroid[p] /= weight[p];
      for (int c = 0; c < dim; ++c) zc[static_cast<std::size_t>(p) * d + c] /= size[p];
    }
    std::fill(best.begin(), best.end(), std::numeric_limits<double>::infinity());
    for (int v = 0; v < m; ++v) {
      const int p = state[v].nearest;
      const double dv = (point[v] - centroid[p]).sqrnorm();
      if (dv < best[p]) best[p] = dv, centre[p] = v;
    }
    grow();
  }
  for (int l = 0; l < m; ++l) node[members[l]].nearest = state[l].nearest;
}

}  // namespace

std::vector<int> grow_patches(const VertexGraph& g, const std::vector<int>& segment,
                              int n_segments, const std::vector<float>& z, int dim,
                              const SegmentOptions& o, int& count) {
  const int n = g.n();
  std::vector<std::vector<int>> members(n_segments);
  std::vector<double> area(n_segments, 0.0);
  int nodes = 0;
  for (int v = 0; v < n; ++v)
    if (segment[v] >= 0) members[segment[v]].push_back(v), area[segment[v]] += g.area[v], ++nodes;
  std::vector<int> cap(n_segments);
  for (int s = 0; s < n_segments; ++s) cap[s] = static_cast<int>(members[s].size());

  int total = o.patches;
  if (total > nodes) {
    log_warning("segment: " + std::to_string(total) + " patches requested, the mesh has " +
                std::to_string(nodes) + " vertices on faces: using " + std::to_string(nodes));
    total = nodes;
  }
  const std::vector<int> per_segment = apportion(area, total, o.min_patches_per_segment, cap);
  std::vector<int> offset(n_segments + 1, 0);
  for (int s = 0; s < n_segments; ++s) offset[s + 1] = offset[s] + per_segment[s];
  count = offset[n_segments];
  if (count > total)
    log_warning("segment: " + std::to_string(count) + " patches instead of " + std::to_string(total) +
                ": every segment gets at least " + std::to_string(o.min_patches_per_segment));

  const double gradient = median_descriptor_gradient(g, z, dim);
  const double alpha = gradient > 0 ? o.descriptor_weight / gradient : 0.0;
  std::vector<SeedNode> node = seed_nodes(segment);
  // segments are independent and each is computed sequentially: the same ids for any thread count
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < n_segments; ++s)
    segment_patches(g, s, members[s], per_segment[s], z, dim, alpha, o.patch_iterations, node);

  std::vector<int> patch(n, -1);
  for (int v = 0; v < n; ++v)
    if (segment[v] >= 0) patch[v] = offset[segment[v]] + node[v].nearest;
  return patch;
}

}  // namespace detail
}  // namespace meshsal
