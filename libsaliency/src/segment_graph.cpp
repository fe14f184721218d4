#include "segment_graph.h"
#include "spatial.h"

#include <meshsal/geometry.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace meshsal {
namespace detail {

VertexGraph build_vertex_graph(const Mesh& mesh, const SegmentOptions& o) {
  VertexGraph g;
  const int n = static_cast<int>(mesh.n_vertices());
  g.point.resize(n);
  for (auto v : mesh.vertices()) g.point[v.idx()] = mesh.point(v);
  vertex_rings(mesh, g.start, g.adj);

  const std::vector<Vec3> normal = vertex_normals(mesh);
  double sum = 0;
  for (auto e : mesh.edges()) sum += (normal[e.v0().idx()] - normal[e.v1().idx()]).sqrnorm();
  const double mean = mesh.n_edges() ? sum / static_cast<double>(mesh.n_edges()) : 0.0;
  // a mesh whose normals are all equal (a plane) has no preferred cut: every weight is 1
  const double scale = mean > 0 ? o.eta / mean : 0.0;
  g.weight.resize(g.adj.size());
#pragma omp parallel for schedule(static)
  for (int v = 0; v < n; ++v)
    for (int k = g.start[v]; k < g.start[v + 1]; ++k) {
      const int u = g.adj[k];
      const Vec3 dp = g.point[u] - g.point[v], dn = normal[u] - normal[v];
      // normals turn towards each other across a concave edge: (n_u − n_v)·(p_u − p_v) < 0
      const double factor = OpenMesh::dot(dn, dp) < 0 ? o.concave_factor : 1.0;
      g.weight[k] = std::exp(-scale * factor * dn.sqrnorm());
    }

  g.area.assign(n, 0.0);
  for (auto f : mesh.faces()) {
    const double a = face_area_normal(mesh, f).norm() / 6.0;  // a third of half the cross product
    for (auto v : mesh.fv_range(f)) g.area[v.idx()] += a;
  }
  return g;
}

int connected_pieces(const VertexGraph& g, const std::vector<int>& label, std::vector<int>& piece) {
  const int n = g.n();
  piece.assign(n, -1);
  std::vector<int> stack;
  int count = 0;
  for (int s = 0; s < n; ++s) {
    if (piece[s] >= 0 || label[s] < 0) continue;
    piece[s] = count;
    stack.push_back(s);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (int k = g.start[v]; k < g.start[v + 1]; ++k) {
        const int u = g.adj[k];
        if (piece[u] < 0 && label[u] == label[s]) piece[u] = count, stack.push_back(u);
      }
    }
    ++count;
  }
  return count;
}

std::vector<SeedNode> seed_nodes(const std::vector<int>& region_of) {
  std::vector<SeedNode> state(region_of.size());
  for (std::size_t v = 0; v < region_of.size(); ++v) state[v].region = region_of[v];
  return state;
}

RegionGraph region_graph(const VertexGraph& g, const EdgeCost& edge_cost,
                         const std::vector<int>& nodes, int region, std::vector<SeedNode>& node) {
  RegionGraph r;
  const int m = static_cast<int>(nodes.size());
  r.vertex = nodes;
  for (int l = 0; l < m; ++l) node[nodes[l]].nearest = l;
  if (m == g.n()) {  // sorted and all of g's vertices: the identity
    r.start = g.start.data(), r.adj = g.adj.data();
    r.own_cost.resize(g.adj.size());
    for (int v = 0; v < m; ++v)
      for (int k = g.start[v]; k < g.start[v + 1]; ++k) r.own_cost[static_cast<std::size_t>(k)] = edge_cost(g, v, k);
    r.cost = r.own_cost.data();
    return r;
  }
  std::size_t edges = 0;
  for (int v : nodes) edges += static_cast<std::size_t>(g.start[v + 1] - g.start[v]);
  r.own_start.assign(static_cast<std::size_t>(m) + 1, 0);
  r.own_adj.reserve(edges);
  r.own_cost.reserve(edges);
  for (int l = 0; l < m; ++l) {
    const int v = nodes[l];
    for (int k = g.start[v]; k < g.start[v + 1]; ++k) {
      const int u = g.adj[k];
      if (node[u].region != region) continue;
      r.own_adj.push_back(node[u].nearest);
      r.own_cost.push_back(edge_cost(g, v, k));
    }
    r.own_start[l + 1] = static_cast<int>(r.own_adj.size());
  }
  r.start = r.own_start.data(), r.adj = r.own_adj.data(), r.cost = r.own_cost.data();
  return r;
}

namespace {

// A node on the front: its distance, and its id in the caller's numbering, which breaks ties
// (towards the lower id) whatever order the sweep stores the nodes in.
struct FrontEntry {
  double dist;
  int key, node;
};

// The front of a Dijkstra sweep: a radix heap (Ahuja et al. 1990), which needs what a sweep
// guarantees, that no distance pushed is below the last one popped (the edge costs are >= 0).
// The distances are compared as the bits of non-negative doubles (which order as unsigned
// integers); bucket b > 0 holds the entries whose bits first differ from the last popped one's
// at bit b - 1, bucket 0 those equal to it. pop() takes the entry of least (distance, key), the
// order of a binary heap on that pair, at a few bucket moves an entry rather than a binary heap's
// log₂(size) mispredicted comparisons a pop (the sweeps pop ~12 M entries at 951 K vertices).
class MonotoneFront {
 public:
  bool empty() const { return size_ == 0; }
  // a new sweep, from distance 0; the front must be empty
  void restart() { last_ = 0; }
  void push(const FrontEntry& e) {
    const std::uint64_t b = bits(e.dist);
    if (!(e.dist >= 0) || b < last_) throw std::logic_error("segment: a sweep's front went backwards");
    bucket_[index(b)].push_back(e);
    ++size_;
  }
  // the least entry by (distance, key); the front must not be empty
  FrontEntry pop() {
    if (bucket_[0].empty()) {
      std::size_t i = 1;
      while (bucket_[i].empty()) ++i;
      std::vector<FrontEntry>& from = bucket_[i];
      std::uint64_t least = bits(from[0].dist);
      for (const FrontEntry& e : from) least = std::min(least, bits(e.dist));
      last_ = least;
      for (const FrontEntry& e : from) bucket_[index(bits(e.dist))].push_back(e);
      from.clear();
    }
    std::vector<FrontEntry>& b0 = bucket_[0];  // every entry at the least distance
    std::size_t k = 0;
    for (std::size_t j = 1; j < b0.size(); ++j)
      if (b0[j].key < b0[k].key) k = j;
    const FrontEntry e = b0[k];
    b0[k] = b0.back();
    b0.pop_back();
    --size_;
    return e;
  }

 private:
  static std::uint64_t bits(double d) {
    d += 0.0;  // -0 as +0
    std::uint64_t b;
    std::memcpy(&b, &d, sizeof b);
    return b;
  }
  std::size_t index(std::uint64_t b) const {
    return b == last_ ? 0 : 64 - static_cast<std::size_t>(__builtin_clzll(b ^ last_));
  }
  std::vector<FrontEntry> bucket_[65];
  std::uint64_t last_ = 0;
  std::size_t size_ = 0;
};

// farthest_point_seeds on r, whose node j is node key[j] of the caller's numbering (pos is the
// inverse; both null: the same numbering). Every choice between nodes is made as on the caller's
// numbering, so the seeds and the partition are the same whatever order r stores its nodes in;
// they come back in r's ids. state[j].region holds key[j] on return.
std::vector<int> seeds_in_order(const RegionGraph& r, int count, std::vector<SeedNode>& node, const int* key,
                                const int* pos) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const int m = r.size();
  node.assign(static_cast<std::size_t>(m), SeedNode{inf, -1, -1});
  std::vector<int> seeds;
  if (m == 0 || count <= 0) return seeds;
  count = std::min(count, m);
  // the tie key beside the distance, where relaxing an edge reads it anyway
  for (int j = 0; j < m; ++j) node[j].region = key ? key[j] : j;
  auto at = [&](int id) { return pos ? pos[id] : id; };  // the node of the caller's id
  using Entry = FrontEntry;

  // The next seed is the farthest node of the cell with the largest such distance. Each cell
  // keeps the nodes its growth settled (pruned of those taken by later seeds) and its farthest
  // node; only cells that lose their farthest node need a rescan. A heap of vertex distances
  // would instead pile up one stale entry per update, and popping those dominates on big meshes.
  std::vector<std::vector<int>> members;
  std::vector<int> farthest_node, version, owned;  // owned[c]: the nodes whose nearest is c
  using CellEntry = std::tuple<double, int, int>;  // distance, cell, version
  std::priority_queue<CellEntry> cells;
  std::vector<int> dirty;
  MonotoneFront front;  // by (distance, key)
  auto take = [&](int u, int index) {  // u's nearest seed becomes `index`
    const int old = node[u].nearest;
    if (index >= 0 && old != index) {
      if (old >= 0) --owned[old];
      ++owned[index];
    }
    node[u].nearest = index;
  };
  // Dijkstra from s, lowering the distances that s improves (the incremental Voronoi update).
  // A cell's members are its nodes in the order its growth settled them, so by non-decreasing
  // distance (the heap pops so, and a settled distance only changes when another seed takes the
  // node); the ones taken later stay in the list until rescan prunes them.
  auto grow = [&](int s, int index) {
    if (index >= 0 && node[s].nearest >= 0) dirty.push_back(node[s].nearest);  // s was its cell's farthest
    node[s].dist = 0;
    take(s, index);
    front.restart();
    front.push(Entry{0.0, node[s].region, s});
    while (!front.empty()) {
      const Entry top = front.pop();
      const double d = top.dist;
      const int v = top.node;
      if (d > node[v].dist) continue;
      if (index >= 0) members[index].push_back(v);
      for (int k = r.start[v]; k < r.start[v + 1]; ++k) {
        const int u = r.adj[k];
        const double du = d + r.cost[k];
        if (du < node[u].dist) {
          const int old = node[u].nearest;
          if (old >= 0 && old != index && farthest_node[old] == u) dirty.push_back(old);
          node[u].dist = du;
          take(u, index);
          front.push(Entry{du, node[u].region, u});
        }
      }
    }
  };
  // The cell's farthest node other than its seed: the first, in member order, of the nodes it
  // still owns at the largest distance. As members are sorted by distance, that is found from
  // the back: the taken members at the end are dropped for good (the cell never grows again), and
  // the walk stops at the first owned member nearer than the farthest. The taken members further
  // in are pruned when they outnumber the owned ones, which bounds the lists by 2n in all.
  auto rescan = [&](int c) {
    std::vector<int>& mc = members[c];
    if (mc.size() > 2 * static_cast<std::size_t>(owned[c]) + 64)
      mc.erase(std::remove_if(mc.begin(), mc.end(), [&](int v) { return node[v].nearest != c; }), mc.end());
    while (!mc.empty() && node[mc.back()].nearest != c) mc.pop_back();
    int best = -1;
    if (!mc.empty() && mc.back() != seeds[c]) {  // the seed is the first member
      best = mc.back();
      const double far = node[best].dist;
      for (std::size_t i = mc.size() - 1; i-- > 1;) {
        const int v = mc[i];
        if (node[v].nearest != c) continue;
        if (node[v].dist < far) break;
        best = v;
      }
    }
    farthest_node[c] = best;
    ++version[c];
    if (best >= 0) cells.emplace(node[best].dist, c, version[c]);
  };
  auto add_seed = [&](int s) {
    const int index = static_cast<int>(seeds.size());
    seeds.push_back(s);
    members.emplace_back();
    farthest_node.push_back(-1);
    version.push_back(0);
    owned.push_back(0);
    dirty.clear();
    grow(s, index);
    std::sort(dirty.begin(), dirty.end());
    dirty.erase(std::unique(dirty.begin(), dirty.end()), dirty.end());
    for (int c : dirty) rescan(c);
    rescan(index);
  };

  // the first seed: the node farthest from the lowest id, an extremity rather than an arbitrary
  // vertex (ties: the lowest id)
  grow(at(0), -1);
  int first = at(0);
  for (int id = 1; id < m; ++id) {
    const int v = at(id);
    if (node[v].dist > node[first].dist && node[v].dist < inf) first = v;
  }
  for (SeedNode& s : node) s.dist = inf, s.nearest = -1;

  add_seed(first);
  int unreached = 0;  // nodes not reached yet (another piece) come first, lowest id first
  while (static_cast<int>(seeds.size()) < count) {
    while (unreached < m && node[at(unreached)].dist < inf) ++unreached;
    int next = unreached < m ? at(unreached) : -1;
    while (next < 0 && !cells.empty()) {
      const auto [d, c, ver] = cells.top();
      cells.pop();
      if (ver == version[c]) next = farthest_node[c];
    }
    if (next < 0) break;  // cannot happen while count <= size(), but never loop forever
    add_seed(next);
  }
  return seeds;
}

}  // namespace

std::vector<int> farthest_point_seeds(const RegionGraph& r, int count, std::vector<SeedNode>& node) {
  return seeds_in_order(r, count, node, nullptr, nullptr);
}

std::vector<int> farthest_point_seeds(const VertexGraph& g, const EdgeCost& edge_cost,
                                      const std::vector<int>& nodes, int region, int count,
                                      std::vector<SeedNode>& node, int renumber_from) {
  if (nodes.empty() || count <= 0) return {};
  std::vector<SeedNode> state;
  const int m = static_cast<int>(nodes.size());
  // A large region (a big mesh, or a big component of one) is swept in Morton order of its
  // points, so that an edge's two ends sit close in memory (a subdivided mesh stores them a level
  // apart, and the sweeps read every node about ln(count) times): the same seeds and partition.
  // Its rows are copied from g in that order, with the region graph's local ids (l: the l-th
  // node) and costs, without making the region graph itself.
  if (m >= renumber_from) {
    for (int l = 0; l < m; ++l) node[nodes[l]].nearest = l;  // local ids, as region_graph sets them
    std::vector<int> order;
    if (m == g.n()) {  // sorted and all of g's vertices: their points are g's
      order = morton_order(g.point.data(), m);
    } else {
      std::vector<Vec3> at(static_cast<std::size_t>(m));
      for (int l = 0; l < m; ++l) at[l] = g.point[nodes[l]];
      order = morton_order(at.data(), m);
    }
    std::vector<int> pos(static_cast<std::size_t>(m));
    for (int j = 0; j < m; ++j) pos[order[j]] = j;
    std::size_t edges = 0;
    for (int v : nodes) edges += static_cast<std::size_t>(g.start[v + 1] - g.start[v]);
    RegionGraph b;
    b.own_start.assign(static_cast<std::size_t>(m) + 1, 0);
    b.own_adj.reserve(edges);
    b.own_cost.reserve(edges);
    for (int j = 0; j < m; ++j) {
      const int v = nodes[order[j]];
      for (int k = g.start[v]; k < g.start[v + 1]; ++k) {
        const int u = g.adj[k];
        if (node[u].region != region) continue;
        b.own_adj.push_back(pos[node[u].nearest]);
        b.own_cost.push_back(edge_cost(g, v, k));
      }
      b.own_start[j + 1] = static_cast<int>(b.own_adj.size());
    }
    b.start = b.own_start.data(), b.adj = b.own_adj.data(), b.cost = b.own_cost.data();
    b.vertex.resize(static_cast<std::size_t>(m));  // not increasing: the ties go by `order`
    for (int j = 0; j < m; ++j) b.vertex[j] = nodes[order[j]];
    std::vector<int> seeds = seeds_in_order(b, count, state, order.data(), pos.data());
    for (int j = 0; j < m; ++j) {  // the nodes' region entries are untouched: still `region`
      SeedNode& out = node[b.vertex[j]];
      out.dist = state[j].dist, out.nearest = state[j].nearest;
    }
    for (int& s : seeds) s = b.vertex[s];
    return seeds;
  }
  const RegionGraph r = region_graph(g, edge_cost, nodes, region, node);
  if (r.size() == g.n()) {  // the identity: sample in `node` itself (16 bytes a vertex less)
    state.swap(node);
    std::vector<int> seeds = farthest_point_seeds(r, count, state);
    for (SeedNode& s : state) s.region = region;
    node.swap(state);
    return seeds;
  }
  std::vector<int> seeds = farthest_point_seeds(r, count, state);
  for (int l = 0; l < r.size(); ++l) {
    SeedNode& out = node[r.vertex[l]];
    out.dist = state[l].dist, out.nearest = state[l].nearest;
  }
  for (int& s : seeds) s = r.vertex[s];
  return seeds;
}

double ncut_of(const VertexGraph& g, const std::vector<int>& label) {
  int k = 0;
  for (int v = 0; v < g.n(); ++v) k = std::max(k, label[v] + 1);
  std::vector<double> cut(k, 0.0), vol(k, 0.0);
  for (int v = 0; v < g.n(); ++v)
    for (int e = g.start[v]; e < g.start[v + 1]; ++e) {
      vol[label[v]] += g.weight[e];
      if (label[g.adj[e]] != label[v]) cut[label[v]] += g.weight[e];
    }
  double ncut = 0;
  for (int s = 0; s < k; ++s)
    if (vol[s] > 0) ncut += cut[s] / vol[s];
  return ncut;
}

std::vector<int> apportion(const std::vector<double>& share, int total, int min_each,
                           const std::vector<int>& cap) {
  const std::size_t n = share.size();
  std::vector<int> count(n, 0);
  const double sum = std::accumulate(share.begin(), share.end(), 0.0);
  if (n == 0) return count;
  std::vector<std::pair<double, std::size_t>> remainder(n);
  int given = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double quota = sum > 0 ? total * share[i] / sum : static_cast<double>(total) / n;
    count[i] = static_cast<int>(std::floor(quota));
    given += count[i];
    remainder[i] = {-(quota - count[i]), i};  // largest remainder first, then lowest index
  }
  std::sort(remainder.begin(), remainder.end());
  for (std::size_t r = 0; r < n && given < total; ++r, ++given) ++count[remainder[r].second];
  for (std::size_t i = 0; i < n; ++i) count[i] = std::min(std::max(count[i], min_each), cap[i]);
  return count;
}

}  // namespace detail
}  // namespace meshsal
