// Internal to the segment stage (not installed): the vertex graph and the geodesic tools shared
// by the Ncut segments (segment_ncut.cpp) and the patches (segment_patches.cpp).
#pragma once

#include <meshsal/mesh.h>
#include <meshsal/segment.h>

#include <vector>

namespace meshsal {
namespace detail {

/// The mesh's vertex adjacency as compressed rows: the neighbours of v are
/// adj[start[v]] .. adj[start[v+1]-1], with one `length` and one `weight` per entry.
struct VertexGraph {
  std::vector<int> start, adj;
  std::vector<double> length;  ///< Euclidean edge length
  std::vector<double> weight;  ///< Ncut affinity exp(−η‖Δn‖²/mean)
  std::vector<double> area;    ///< vertex area: a third of the incident faces' areas
  std::vector<Vec3> point;
  int n() const { return static_cast<int>(start.size()) - 1; }
  bool isolated(int v) const { return start[v] == start[v + 1]; }
};

VertexGraph build_vertex_graph(const Mesh& mesh, const SegmentOptions& options);

/// Splits every label class into its connected pieces (edges join vertices of the same label);
/// vertices with label < 0 get piece -1. Pieces are numbered by their smallest vertex. Returns
/// the number of pieces.
int connected_pieces(const VertexGraph& g, const std::vector<int>& label, std::vector<int>& piece);

/// What farthest_point_seeds keeps per vertex, together so that relaxing an edge reads one
/// cache line: the vertex's region, and on return its distance to the nearest seed and that
/// seed's index.
struct SeedNode {
  double dist = 0;
  int nearest = -1;
  int region = -1;
};

/// One SeedNode per vertex, with region = region_of[v].
std::vector<SeedNode> seed_nodes(const std::vector<int>& region_of);

/// Geodesic farthest-point sampling over `nodes` (sorted vertex ids, all with
/// node[v].region == region; paths stay inside the region). Returns min(count, |nodes|) seeds,
/// the first being the node farthest from nodes[0]. On return, for every node, node[v].dist is
/// its edge-path distance to the nearest seed and node[v].nearest that seed's index in the
/// result: the geodesic Voronoi partition. Only the nodes' entries are written, so calls on
/// disjoint regions may run concurrently on one array.
std::vector<int> farthest_point_seeds(const VertexGraph& g, const std::vector<double>& edge_cost,
                                      const std::vector<int>& nodes, int region, int count,
                                      std::vector<SeedNode>& node);

/// Ncut of a partition (labels ≥ 0 on every non-isolated vertex) on g's weights.
double ncut_of(const VertexGraph& g, const std::vector<int>& label);

/// The segments: labels 0..count-1 on the non-isolated vertices, -1 on the isolated ones.
struct SegmentsInfo {
  int count = 0, components = 0, coarse_nodes = 0;
};
std::vector<int> ncut_segments(const VertexGraph& g, const SegmentOptions& options,
                               SegmentsInfo& info);

/// The patches inside the segments: labels 0..count-1 on the non-isolated vertices, -1 on the
/// isolated ones. `z` is the row-major n × dim descriptor matrix.
std::vector<int> grow_patches(const VertexGraph& g, const std::vector<int>& segment,
                              int n_segments, const std::vector<float>& z, int dim,
                              const SegmentOptions& options, int& count);

/// Shares `total` out over items in proportion to `share` (largest remainder), then raises each
/// to at least `min_each` and lowers it to at most `cap[i]`.
std::vector<int> apportion(const std::vector<double>& share, int total, int min_each,
                           const std::vector<int>& cap);

}  // namespace detail
}  // namespace meshsal
