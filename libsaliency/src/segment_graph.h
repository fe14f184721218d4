// Internal to the segment stage (not installed): the vertex graph and the geodesic tools shared
// by the Ncut segments (segment_ncut.cpp) and the patches (segment_patches.cpp).
#pragma once

#include <meshsal/mesh.h>
#include <meshsal/segment.h>

#include <vector>

namespace meshsal {
namespace detail {

/// The mesh's vertex adjacency as compressed rows: the neighbours of v are
/// adj[start[v]] .. adj[start[v+1]-1], with one `weight` per entry.
struct VertexGraph {
  std::vector<int> start, adj;
  std::vector<double> weight;  ///< Ncut affinity exp(−η‖Δn‖²/mean)
  std::vector<double> area;    ///< vertex area: a third of the incident faces' areas
  std::vector<Vec3> point;
  int n() const { return static_cast<int>(start.size()) - 1; }
  bool isolated(int v) const { return start[v] == start[v + 1]; }
  /// The Euclidean length of v's edge k (adj[k], k in v's row), computed where it is read
  /// rather than stored (8 bytes an edge entry: 100 MB at 2 M vertices).
  double length(int v, int k) const { return (point[static_cast<std::size_t>(adj[k])] - point[static_cast<std::size_t>(v)]).norm(); }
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

/// The cost of a sweep's edge: v's entry k (an index into g.adj), computed where it is read, so
/// that no array of every edge's cost is held beside the graph (100 MB at 2 M vertices): the
/// edge's length (crease < 0), or the supervertices' metric length · (1 + crease · (1 − weight)).
struct EdgeCost {
  double crease = -1;
  double operator()(const VertexGraph& g, int v, int k) const {
    const double l = g.length(v, k);
    return crease < 0 ? l : l * (1 + crease * (1 - g.weight[static_cast<std::size_t>(k)]));
  }
};

/// One SeedNode per vertex, with region = region_of[v].
std::vector<SeedNode> seed_nodes(const std::vector<int>& region_of);

/// A region's subgraph under its own numbering: local id l is the l-th lowest vertex id of the
/// region, so that the geodesic sweeps over a part of the mesh read compact arrays (a segment's
/// vertices are spread over the whole mesh's arrays) and still break every tie between equal
/// distances towards the lower vertex id. Only the edges inside the region are kept, in g's order.
/// A region of every vertex of g is g itself: its rows are read in place, not copied (its costs are).
struct RegionGraph {
  std::vector<int> vertex;  ///< local id -> vertex id of g (increasing)
  const int* start = nullptr;  ///< compressed rows over local ids: start[0..size()]
  const int* adj = nullptr;
  const double* cost = nullptr;  ///< the edge cost of each adj entry
  int size() const { return static_cast<int>(vertex.size()); }

  RegionGraph() = default;
  RegionGraph(RegionGraph&&) = default;  // the vectors' buffers move with them: the pointers stay
  RegionGraph& operator=(RegionGraph&&) = default;
  RegionGraph(const RegionGraph&) = delete;
  RegionGraph& operator=(const RegionGraph&) = delete;

  std::vector<int> own_start, own_adj;  ///< the copied rows (empty when read in place)
  std::vector<double> own_cost;
};

/// The subgraph of `nodes` (sorted vertex ids: every vertex with node[v].region == region).
/// node[v].nearest of those vertices is used as scratch (it holds the local id on return); no
/// other entry is touched, so calls on disjoint regions may run concurrently on one array.
RegionGraph region_graph(const VertexGraph& g, const EdgeCost& edge_cost,
                         const std::vector<int>& nodes, int region, std::vector<SeedNode>& node);

/// Geodesic farthest-point sampling over a region graph. Returns min(count, size()) seeds (local
/// ids), the first being the node farthest from local id 0 (ties: the lowest id). On return,
/// state[l].dist is l's edge-path distance to the nearest seed and state[l].nearest that seed's
/// index in the result: the geodesic Voronoi partition (state[l].region is scratch: it holds l on return).
std::vector<int> farthest_point_seeds(const RegionGraph& r, int count, std::vector<SeedNode>& state);

/// The same over `nodes` (sorted vertex ids: every vertex with node[v].region == region; paths
/// stay inside the region), in g's ids: returns the seeds' vertex ids, and for every node,
/// node[v].dist and node[v].nearest as above. Only the nodes' entries are written, so calls on
/// disjoint regions may run concurrently on one array.
/// Regions of `renumber_from` nodes or more are swept in another order for memory locality
/// (the result is the same; the parameter is there for the tests).
std::vector<int> farthest_point_seeds(const VertexGraph& g, const EdgeCost& edge_cost,
                                      const std::vector<int>& nodes, int region, int count,
                                      std::vector<SeedNode>& node, int renumber_from = 65536);


/// label[i] = the column of the largest entry of row i of X·R (the first of equal ones), for X
/// n × k and R k × k, both column-major, without storing X·R (the Yu–Shi discretisation's step).
/// The products by product_abt (kernels.h), which sums as Eigen's product does in this build:
/// the same labels as (X * R).row(i).maxCoeff(&l).
void product_row_argmax(const double* X, int n, int k, const double* R, int* label);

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
