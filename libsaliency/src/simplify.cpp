#include <meshsal/error.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/simplify.h>
#include <meshsal/validate.h>

#include "spatial.h"

#include <OpenMesh/Core/Geometry/QuadricT.hh>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace meshsal {
namespace {

// The vertex circulators of OpenMesh (clockwise from halfedge_handle(v), as vv_iter, voh_iter and
// vf_iter go), written with the inline accessors: OpenMesh's own call out-of-line validity checks.
template <class F>
inline void for_each_outgoing(const Mesh& m, Mesh::VertexHandle v, F&& f) {
  const Mesh::HalfedgeHandle h0 = m.halfedge_handle(v);
  if (!h0.is_valid()) return;
  Mesh::HalfedgeHandle h = h0;
  do {
    f(h);
    h = m.next_halfedge_handle(m.opposite_halfedge_handle(h));
  } while (h != h0);
}

inline bool valence_is_3(const Mesh& m, Mesh::VertexHandle v) {
  const Mesh::HalfedgeHandle h0 = m.halfedge_handle(v);
  if (!h0.is_valid()) return false;
  Mesh::HalfedgeHandle h = h0;
  int n = 0;
  do {
    if (++n > 3) return false;
    h = m.next_halfedge_handle(m.opposite_halfedge_handle(h));
  } while (h != h0);
  return n == 3;
}

// The decimation loop of OpenMesh's DecimaterT::decimate_to_faces with ModQuadricT as the
// priority and ModNormalFlippingT as the one binary module, written out so that it is fast
// enough for a million vertices: OpenMesh 9's TriConnectivity::is_collapse_ok allocates and looks
// properties up by name on every call (~3 µs), and DecimaterT runs it for every outgoing halfedge
// of every vertex it re-heaps. Here each halfedge's quadric cost is computed first (cheap) and the
// tests run in increasing cost until one passes, which picks the same halfedge (the cheapest
// legal one, ties to the first in OpenMesh's circulation order); the link condition compares the
// two one-rings. The heap is OpenMesh's HeapT with the same operations in the same order, so that
// the result is OpenMesh's, collapse for collapse (a test compares the two face for face).
// Speed (1.2 M vertices, docs/simplify.md): it runs on the input renumbered for memory locality
// (Reordered), keeps each halfedge's cost until a collapse changes it, collapses with
// PolyConnectivity::collapse written out, and makes the first choices of all vertices, the
// quadrics and the face normals in parallel (each a function of the input alone, so the same
// bits for any thread count); the loop itself is sequential.
class Decimation {
  struct Candidate {
    float prio;
    int order;
    Mesh::HalfedgeHandle h;
  };
  struct Scratch {  // a thread's work space
    std::vector<Candidate> cand;
    std::vector<int> ring;
  };

public:
  /// `vertex_order`: the mesh's vertices in the input's order; `face_old`: each face's index in
  /// the input (the mesh is the input renumbered, Reordered below). The heap is built and the
  /// quadrics summed in the input's order, so that every heap operation and every bit are those
  /// of OpenMesh's Decimater on the input.
  Decimation(Mesh& mesh, const std::vector<double>& weights, std::vector<int> groups,
             double max_normal_deviation, const std::vector<int>& vertex_order,
             const std::vector<int>& face_old)
      : m_(mesh), groups_(std::move(groups)), quadrics_(mesh.n_vertices()), target_(mesh.n_vertices()),
        min_cos_(std::cos(max_normal_deviation / 180.0 * M_PI)), cost_(mesh.n_halfedges(), kUnknown),
        vertex_order_(vertex_order) {
    init_quadrics(weights, face_old);
  }

  /// Collapses until the mesh has at most `faces` faces or no legal collapse is left.
  std::size_t decimate_to_faces(std::size_t faces) {
    std::size_t nf = m_.n_faces();
    if (faces >= nf) return 0;
    Heap heap(m_.n_vertices());
    heap_ = &heap;
    heap.reserve(m_.n_vertices());
    {
      // The first choices: each vertex's depends on the mesh alone (and fills only its own
      // halfedges' costs), so they are made in parallel, then heaped in the input's order as
      // DecimaterT does (its heap_vertex on a vertex not yet in the heap is an insert).
      const int nv = static_cast<int>(m_.n_vertices());
      std::vector<Mesh::HalfedgeHandle> first(nv);
      std::vector<float> first_prio(nv, -1.0f);
#pragma omp parallel
      {
        Scratch scratch;
#pragma omp for schedule(dynamic, 4096)
        for (int i = 0; i < nv; ++i) {
          const Mesh::VertexHandle v(i);
          if (!m_.status(v).deleted()) first[i] = find_target(v, scratch, first_prio[i]);
        }
      }
      for (int i : vertex_order_) {
        const Mesh::VertexHandle v(i);
        heap.reset_heap_position(v);
        if (m_.status(v).deleted()) continue;
        target_[i] = first[i];
        if (first[i].is_valid()) heap.insert(v, first_prio[i]);
      }
    }
    std::vector<Mesh::VertexHandle> support;
    support.reserve(16);
    std::size_t collapses = 0;
    while (!heap.empty() && faces < nf) {
      const Mesh::VertexHandle vp = heap.front();
      const Mesh::HalfedgeHandle h = target_[vp.idx()];
      heap.pop_front();
      if (!legal(h, main_)) continue;  // checked again: the neighbourhood may have changed
      const Mesh::VertexHandle v0 = m_.from_vertex_handle(h), v1 = m_.to_vertex_handle(h);
      support.clear();
      for_each_outgoing(m_, v0, [&](Mesh::HalfedgeHandle o) { support.push_back(m_.to_vertex_handle(o)); });
      ++collapses;
      nf -= (m_.is_boundary(h) || m_.is_boundary(m_.opposite_halfedge_handle(h))) ? 1 : 2;
      collapse(h);
      for_each_outgoing(m_, v1, [&](Mesh::HalfedgeHandle o) {
        const Mesh::FaceHandle f = m_.face_handle(o);
        if (f.is_valid() && !m_.status(f).deleted()) m_.set_normal(f, face_normal(f, Mesh::VertexHandle(), Vec3()));
      });
      quadrics_[v1.idx()] += quadrics_[v0.idx()];
      // the costs that changed: every halfedge at v1 (its quadric grew; v0's became v1's)
      for_each_outgoing(m_, v1, [&](Mesh::HalfedgeHandle o) {
        cost_[o.idx()] = kUnknown;
        cost_[m_.opposite_halfedge_handle(o).idx()] = kUnknown;
      });
      for (auto s : support) heap_vertex(s);
    }
    heap_ = nullptr;
    return collapses;
  }

private:
  // OpenMesh's HeapT (Tools/Utils/HeapT.hh) operation for operation, with each entry's key stored
  // beside it (HeapT looks every compared key up by vertex: a cache miss each on a large mesh).
  class Heap {
  public:
    explicit Heap(std::size_t n) : pos_(n, -1) {}
    void reserve(std::size_t n) { e_.reserve(n); }
    bool empty() const { return e_.empty(); }
    void reset_heap_position(Mesh::VertexHandle v) { pos_[v.idx()] = -1; }
    bool is_stored(Mesh::VertexHandle v) const { return pos_[v.idx()] != -1; }
    Mesh::VertexHandle front() const { return Mesh::VertexHandle(e_.front().v); }
    void insert(Mesh::VertexHandle v, float key) {
      e_.push_back({key, v.idx()});
      upheap(e_.size() - 1);
    }
    void pop_front() {
      pos_[e_.front().v] = -1;
      if (e_.size() > 1) {
        set(0, e_.back());
        e_.pop_back();
        downheap(0);
      } else {
        e_.pop_back();
      }
    }
    void remove(Mesh::VertexHandle v) {
      const std::size_t p = static_cast<std::size_t>(pos_[v.idx()]);
      pos_[v.idx()] = -1;
      if (p == e_.size() - 1) {
        e_.pop_back();
      } else {
        set(p, e_.back());
        e_.pop_back();
        downheap(p);
        upheap(p);
      }
    }
    void update(Mesh::VertexHandle v, float key) {
      const std::size_t p = static_cast<std::size_t>(pos_[v.idx()]);
      e_[p].key = key;
      downheap(p);
      upheap(p);
    }

  private:
    struct Entry {
      float key;
      int v;
    };
    void set(std::size_t i, Entry x) {
      e_[i] = x;
      pos_[x.v] = static_cast<int>(i);
    }
    void upheap(std::size_t i) {
      const Entry h = e_[i];
      while (i > 0) {
        const std::size_t parent = (i - 1) >> 1;
        if (!(h.key < e_[parent].key)) break;
        set(i, e_[parent]);
        i = parent;
      }
      set(i, h);
    }
    void downheap(std::size_t i) {
      const Entry h = e_[i];
      const std::size_t s = e_.size();
      while (i < s) {
        std::size_t c = (i << 1) + 1;
        if (c >= s) break;
        if (c + 1 < s && e_[c + 1].key < e_[c].key) ++c;
        if (h.key < e_[c].key) break;
        set(i, e_[c]);
        i = c;
      }
      set(i, h);
    }
    std::vector<Entry> e_;
    std::vector<int> pos_;
  };

  // PolyConnectivity::collapse (OpenMesh 9, PolyConnectivity.cc: collapse, collapse_edge,
  // collapse_loop, adjust_outgoing_halfedge), statement for statement, with the inline accessors:
  // the library's own goes through out-of-line circulators and handle checks, ~8000 instructions
  // a collapse, a third of the loop. The same links, the same vertex and face halfedges, the same
  // elements deleted, so the mesh after it is OpenMesh's.
  void collapse(Mesh::HalfedgeHandle h0) {
    const Mesh::HalfedgeHandle h1 = m_.next_halfedge_handle(h0);
    const Mesh::HalfedgeHandle o0 = m_.opposite_halfedge_handle(h0);
    const Mesh::HalfedgeHandle o1 = m_.next_halfedge_handle(o0);
    collapse_edge(h0);
    if (m_.next_halfedge_handle(m_.next_halfedge_handle(h1)) == h1) collapse_loop(m_.next_halfedge_handle(h1));
    if (m_.next_halfedge_handle(m_.next_halfedge_handle(o1)) == o1) collapse_loop(o1);
  }

  void adjust_outgoing_halfedge(Mesh::VertexHandle v) {
    const Mesh::HalfedgeHandle h0 = m_.halfedge_handle(v);
    if (!h0.is_valid()) return;
    Mesh::HalfedgeHandle h = h0;
    do {
      if (!m_.face_handle(h).is_valid()) {
        m_.set_halfedge_handle(v, h);
        return;
      }
      h = m_.next_halfedge_handle(m_.opposite_halfedge_handle(h));
    } while (h != h0);
  }

  void collapse_edge(Mesh::HalfedgeHandle h) {
    const Mesh::HalfedgeHandle hn = m_.next_halfedge_handle(h), hp = m_.prev_halfedge_handle(h);
    const Mesh::HalfedgeHandle o = m_.opposite_halfedge_handle(h);
    const Mesh::HalfedgeHandle on = m_.next_halfedge_handle(o), op = m_.prev_halfedge_handle(o);
    const Mesh::FaceHandle fh = m_.face_handle(h), fo = m_.face_handle(o);
    const Mesh::VertexHandle vh = m_.to_vertex_handle(h), vo = m_.to_vertex_handle(o);
    // halfedge -> vertex (every halfedge into vo)
    for_each_outgoing(m_, vo, [&](Mesh::HalfedgeHandle g) { m_.set_vertex_handle(m_.opposite_halfedge_handle(g), vh); });
    // halfedge -> halfedge
    m_.set_next_halfedge_handle(hp, hn);
    m_.set_next_halfedge_handle(op, on);
    // face -> halfedge
    if (fh.is_valid()) m_.set_halfedge_handle(fh, hn);
    if (fo.is_valid()) m_.set_halfedge_handle(fo, on);
    // vertex -> halfedge
    if (m_.halfedge_handle(vh) == o) m_.set_halfedge_handle(vh, hn);
    adjust_outgoing_halfedge(vh);
    m_.set_halfedge_handle(vo, Mesh::HalfedgeHandle());
    // delete stuff
    m_.status(m_.edge_handle(h)).set_deleted(true);
    m_.status(vo).set_deleted(true);
    m_.status(h).set_deleted(true);
    m_.status(o).set_deleted(true);
  }

  void collapse_loop(Mesh::HalfedgeHandle h0) {
    const Mesh::HalfedgeHandle h1 = m_.next_halfedge_handle(h0);
    const Mesh::HalfedgeHandle o0 = m_.opposite_halfedge_handle(h0), o1 = m_.opposite_halfedge_handle(h1);
    const Mesh::VertexHandle v0 = m_.to_vertex_handle(h0), v1 = m_.to_vertex_handle(h1);
    const Mesh::FaceHandle fh = m_.face_handle(h0), fo = m_.face_handle(o0);
    // halfedge -> halfedge
    m_.set_next_halfedge_handle(h1, m_.next_halfedge_handle(o0));
    m_.set_next_halfedge_handle(m_.prev_halfedge_handle(o0), h1);
    // halfedge -> face
    m_.set_face_handle(h1, fo);
    // vertex -> halfedge
    m_.set_halfedge_handle(v0, h1);
    adjust_outgoing_halfedge(v0);
    m_.set_halfedge_handle(v1, o1);
    adjust_outgoing_halfedge(v1);
    // face -> halfedge
    if (fo.is_valid() && m_.halfedge_handle(fo) == o0) m_.set_halfedge_handle(fo, h1);
    // delete stuff
    if (fh.is_valid()) {
      m_.set_halfedge_handle(fh, Mesh::HalfedgeHandle());
      m_.status(fh).set_deleted(true);
    }
    m_.status(m_.edge_handle(h0)).set_deleted(true);
    m_.status(h0).set_deleted(true);
    m_.status(o0).set_deleted(true);
  }

  // ModQuadricT::initialize, then the weights (simplify.h). ModQuadricT adds each face's quadric
  // to its corners in face order; here each vertex sums its faces' quadrics in the same order (the
  // input's face order, `face_old`), so that every sum is the same, bit for bit, and the vertices
  // are independent (summed in parallel).
  OpenMesh::Geometry::Quadricd face_quadric(Mesh::FaceHandle f) const {
    auto fv = m_.cfv_iter(f);
    const auto vh0 = *fv;
    ++fv;
    const auto vh1 = *fv;
    ++fv;
    const auto vh2 = *fv;
    const OpenMesh::Vec3d v0 = m_.point(vh0), v1 = m_.point(vh1), v2 = m_.point(vh2);
    OpenMesh::Vec3d n = (v1 - v0) % (v2 - v0);
    double area = n.norm();
    if (area > FLT_MIN) {
      n /= area;
      area *= 0.5;
    }
    const double d = -(m_.point(vh0) | n);
    OpenMesh::Geometry::Quadricd q(n[0], n[1], n[2], d);
    q *= area;
    return q;
  }

  void init_quadrics(const std::vector<double>& weights, const std::vector<int>& face_old) {
    const int nv = static_cast<int>(m_.n_vertices());
#pragma omp parallel
    {
      std::vector<std::pair<int, int>> faces;  // (input index, face)
#pragma omp for schedule(dynamic, 4096)
      for (int i = 0; i < nv; ++i) {
        OpenMesh::Geometry::Quadricd& q = quadrics_[i];
        q.clear();
        faces.clear();
        for_each_outgoing(m_, Mesh::VertexHandle(i), [&](Mesh::HalfedgeHandle o) {
          const Mesh::FaceHandle f = m_.face_handle(o);
          if (f.is_valid() && !m_.status(f).deleted()) faces.push_back({face_old[f.idx()], f.idx()});
        });
        std::sort(faces.begin(), faces.end());
        for (const auto& f : faces) q += face_quadric(Mesh::FaceHandle(f.second));
        if (!weights.empty()) q *= weights[i];
      }
    }
  }

  // ModQuadricT::collapse_priority (the float it returns; negative = not a candidate).
  float cost(Mesh::VertexHandle v0, Mesh::VertexHandle v1) const {
    OpenMesh::Geometry::Quadricd q = quadrics_[v0.idx()];
    q += quadrics_[v1.idx()];
    const double err = q(m_.point(v1));
    return float(err < DBL_MAX ? err : -1.0f);
  }

  // BaseDecimaterT::is_collapse_legal with TriConnectivity::is_collapse_ok (no feature edges).
  bool legal(Mesh::HalfedgeHandle v0v1, Scratch& scratch) const {
    const Mesh::HalfedgeHandle v1v0 = m_.opposite_halfedge_handle(v0v1);
    const Mesh::VertexHandle v0 = m_.to_vertex_handle(v1v0), v1 = m_.to_vertex_handle(v0v1);
    if (m_.status(v0).locked()) return false;
    if (m_.status(m_.edge_handle(v0v1)).deleted()) return false;
    if (m_.status(v0).deleted() || m_.status(v1).deleted()) return false;
    Mesh::VertexHandle vl, vr;
    if (!m_.is_boundary(v0v1)) {
      const auto h1 = m_.next_halfedge_handle(v0v1), h2 = m_.next_halfedge_handle(h1);
      vl = m_.to_vertex_handle(h1);
      if (m_.is_boundary(m_.opposite_halfedge_handle(h1)) && m_.is_boundary(m_.opposite_halfedge_handle(h2)))
        return false;
    }
    if (!m_.is_boundary(v1v0)) {
      const auto h1 = m_.next_halfedge_handle(v1v0), h2 = m_.next_halfedge_handle(h1);
      vr = m_.to_vertex_handle(h1);
      if (m_.is_boundary(m_.opposite_halfedge_handle(h1)) && m_.is_boundary(m_.opposite_halfedge_handle(h2)))
        return false;
    }
    if (vl == vr) return false;
    // the one-rings of v0 and v1 may share vl and vr only
    // (a few neighbours each: comparing the lists beats marking a vertex-sized array)
    std::vector<int>& ring = scratch.ring;
    ring.clear();
    for_each_outgoing(m_, v1, [&](Mesh::HalfedgeHandle o) {
      const Mesh::VertexHandle n = m_.to_vertex_handle(o);
      if (n != vl && n != vr) ring.push_back(n.idx());
    });
    bool shared = false;
    for_each_outgoing(m_, v0, [&](Mesh::HalfedgeHandle o) {
      const int n = m_.to_vertex_handle(o).idx();
      for (const int r : ring) shared |= r == n;
    });
    if (shared) return false;
    const bool b0 = m_.is_boundary(v0), b1 = m_.is_boundary(v1);
    if (b0 && b1 && !m_.is_boundary(v0v1) && !m_.is_boundary(v1v0)) return false;
    // BaseDecimaterT: no collapse that closes a tetrahedron
    if (vl.is_valid() && vr.is_valid() && valence_is_3(m_, vl) && valence_is_3(m_, vr) &&
        m_.find_halfedge(vl, vr).is_valid())
      return false;
    if (b0) {
      if (!b1) return false;                          // a boundary vertex stays on the boundary
      if (vl.is_valid() && vr.is_valid()) return false;  // only one one-ring intersection
    }
    // at least 2 incident faces at v0
    if (m_.cw_rotated_halfedge_handle(m_.cw_rotated_halfedge_handle(v0v1)) == v0v1) return false;
    return true;
  }

  // TriMeshT::calc_face_normal (corners from the face's halfedge, as cfv_iter goes), with vertex
  // `moved` at `to` (ModNormalFlippingT moves it there to simulate the collapse).
  Vec3 face_normal(Mesh::FaceHandle f, Mesh::VertexHandle moved, const Vec3& to) const {
    const Mesh::HalfedgeHandle h0 = m_.halfedge_handle(f), h1 = m_.next_halfedge_handle(h0),
                               h2 = m_.next_halfedge_handle(h1);
    const Mesh::VertexHandle a = m_.to_vertex_handle(h0), b = m_.to_vertex_handle(h1), c = m_.to_vertex_handle(h2);
    return m_.Mesh::PolyMesh::calc_face_normal(a == moved ? to : m_.point(a), b == moved ? to : m_.point(b),
                                               c == moved ? to : m_.point(c));
  }

  // ModNormalFlippingT::collapse_priority >= 0, and the non-manifold spots kept apart.
  bool normals_and_spots_ok(Mesh::HalfedgeHandle v0v1) {
    const Mesh::VertexHandle v0 = m_.from_vertex_handle(v0v1), v1 = m_.to_vertex_handle(v0v1);
    if (!groups_.empty() && groups_[v1.idx()] >= 0) {
      const int g = groups_[v1.idx()];
      bool together = false;
      for_each_outgoing(m_, v0, [&](Mesh::HalfedgeHandle o) {
        const Mesh::VertexHandle n = m_.to_vertex_handle(o);
        together |= n != v1 && groups_[n.idx()] == g;
      });
      if (together) return false;
    }
    const Mesh::FaceHandle fl = m_.face_handle(v0v1), fr = m_.face_handle(m_.opposite_halfedge_handle(v0v1));
    const Vec3 p1 = m_.point(v1);
    double c = 1.0;
    for_each_outgoing(m_, v0, [&](Mesh::HalfedgeHandle o) {
      const Mesh::FaceHandle f = m_.face_handle(o);
      if (!f.is_valid() || f == fl || f == fr || c < min_cos_) return;
      c = dot(m_.normal(f), face_normal(f, v0, p1));
    });
    return !(c < min_cos_);
  }

  // DecimaterT::heap_vertex: the vertex's cheapest legal collapse, into the heap (or out of it).
  // The candidates are tried in increasing cost (ties: circulation order) until one passes, which
  // is the halfedge DecimaterT picks (the cheapest legal one, the first of equals). A halfedge's
  // cost depends only on its two vertices' quadrics and the target's point: it is kept in cost_
  // until a collapse changes one of those quadrics (decimate_to_faces marks it unknown).
  void heap_vertex(Mesh::VertexHandle v) {
    float best_prio = -1.0f;
    const Mesh::HalfedgeHandle best = find_target(v, main_, best_prio);
    target_[v.idx()] = best;
    if (best.is_valid()) {
      if (heap_->is_stored(v)) heap_->update(v, best_prio);
      else heap_->insert(v, best_prio);
    } else if (heap_->is_stored(v)) {
      heap_->remove(v);
    }
  }

  // heap_vertex's choice, changing nothing but v's outgoing halfedges' entries in cost_ (so that
  // the vertices' first choices can be made in parallel).
  Mesh::HalfedgeHandle find_target(Mesh::VertexHandle v, Scratch& scratch, float& best_prio) {
    std::vector<Candidate>& cand_ = scratch.cand;
    cand_.clear();
    int order = 0;
    for_each_outgoing(m_, v, [&](Mesh::HalfedgeHandle h) {
      float& cached = cost_[h.idx()];
      if (std::isnan(cached)) cached = cost(v, m_.to_vertex_handle(h));
      const float p = cached;
      if (p >= 0.0f) cand_.push_back({p, order, h});
      ++order;
    });
    Mesh::HalfedgeHandle best;
    best_prio = -1.0f;
    for (std::size_t left = cand_.size(); left > 0; --left) {
      std::size_t k = cand_.size();
      for (std::size_t i = 0; i < cand_.size(); ++i)  // the cheapest untried, the first of equals
        if (cand_[i].order >= 0 && (k == cand_.size() || cand_[i].prio < cand_[k].prio)) k = i;
      const Candidate& c = cand_[k];
      if (!(c.prio < FLT_MAX)) break;  // DecimaterT starts from best = FLT_MAX, strictly less
      if (legal(c.h, scratch) && normals_and_spots_ok(c.h)) {
        best = c.h;
        best_prio = c.prio;
        break;
      }
      cand_[k].order = -1;  // tried
    }
    return best;
  }

  Mesh& m_;
  std::vector<int> groups_;
  std::vector<OpenMesh::Geometry::Quadricd> quadrics_;
  std::vector<Mesh::HalfedgeHandle> target_;
  double min_cos_;
  Scratch main_;
  static constexpr float kUnknown = std::numeric_limits<float>::quiet_NaN();  // no cost is NaN
  std::vector<float> cost_;  // per halfedge: cost(from, to), or kUnknown
  Heap* heap_ = nullptr;
  const std::vector<int>& vertex_order_;
};

// The input renumbered for memory locality: vertices in Morton order of their positions, edges
// and faces by their first vertex in that order; connected exactly as the input (the same
// halfedge of every vertex and face, the same next/prev, each edge's two halfedges in the same
// order), so that every circulation visits the same elements in the same order and the decimation
// makes the same collapses. A √3-subdivided mesh stores neighbours far apart (the new vertices of a
// round after the old ones): there, nearly every quadric, point and halfedge the loop reads was a
// cache miss.
struct Reordered {
  Mesh mesh;
  std::vector<int> vnew, fnew;  // input handle -> new handle
  std::vector<int> vold, fold;  // new handle -> input handle
};

// Stable counting sort of 0..n-1 by key[i] in [0, k): the order (old indices) and its inverse.
void order_by_key(const std::vector<int>& key, int k, std::vector<int>& old_of_new, std::vector<int>& new_of_old) {
  const std::size_t n = key.size();
  std::vector<int> start(static_cast<std::size_t>(k) + 1, 0);
  for (int x : key) ++start[static_cast<std::size_t>(x) + 1];
  for (int i = 0; i < k; ++i) start[i + 1] += start[i];
  old_of_new.resize(n);
  new_of_old.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int j = start[key[i]]++;
    old_of_new[j] = static_cast<int>(i);
    new_of_old[i] = j;
  }
}

Reordered reordered(const Mesh& in) {
  Reordered r;
  const int nv = static_cast<int>(in.n_vertices()), ne = static_cast<int>(in.n_edges()),
            nf = static_cast<int>(in.n_faces());
  // vertices: Morton order (ties by input index)
  r.vold = detail::morton_order(in.points(), nv);
  r.vnew.resize(nv);
  for (int j = 0; j < nv; ++j) r.vnew[r.vold[j]] = j;
  // edges and faces: by their first vertex in the new order (ties in input order)
  std::vector<int> key(ne), eold, enew;
  std::vector<int>& fold = r.fold;
  for (int e = 0; e < ne; ++e) {
    const Mesh::HalfedgeHandle h = in.halfedge_handle(Mesh::EdgeHandle(e), 0);
    key[e] = std::min(r.vnew[in.to_vertex_handle(h).idx()], r.vnew[in.from_vertex_handle(h).idx()]);
  }
  order_by_key(key, std::max(nv, 1), eold, enew);
  key.assign(nf, 0);
  for (int f = 0; f < nf; ++f) {
    int k = nv;
    const Mesh::HalfedgeHandle h0 = in.halfedge_handle(Mesh::FaceHandle(f));
    Mesh::HalfedgeHandle h = h0;
    do {
      k = std::min(k, r.vnew[in.to_vertex_handle(h).idx()]);
      h = in.next_halfedge_handle(h);
    } while (h != h0);
    key[f] = k;
  }
  order_by_key(key, nv + 1, fold, r.fnew);
  std::vector<int>().swap(key);

  auto hnew = [&](Mesh::HalfedgeHandle h) {
    return h.is_valid() ? Mesh::HalfedgeHandle(2 * enew[h.idx() >> 1] + (h.idx() & 1)) : Mesh::HalfedgeHandle();
  };
  Mesh& m = r.mesh;
  m.reserve(nv, ne, nf);
  for (int j = 0; j < nv; ++j) m.new_vertex(in.point(Mesh::VertexHandle(r.vold[j])));
  for (int j = 0; j < ne; ++j) {
    const Mesh::HalfedgeHandle h = in.halfedge_handle(Mesh::EdgeHandle(eold[j]), 0);
    m.new_edge(Mesh::VertexHandle(r.vnew[in.from_vertex_handle(h).idx()]),
               Mesh::VertexHandle(r.vnew[in.to_vertex_handle(h).idx()]));
  }
  for (int j = 0; j < nf; ++j) m.new_face();
  for (int j = 0; j < nv; ++j) m.set_halfedge_handle(Mesh::VertexHandle(j), hnew(in.halfedge_handle(Mesh::VertexHandle(r.vold[j]))));
  for (int j = 0; j < nf; ++j) m.set_halfedge_handle(Mesh::FaceHandle(j), hnew(in.halfedge_handle(Mesh::FaceHandle(fold[j]))));
  for (int j = 0; j < 2 * ne; ++j) {
    const Mesh::HalfedgeHandle h(2 * eold[j >> 1] + (j & 1)), nh(j);
    const Mesh::FaceHandle f = in.face_handle(h);
    if (f.is_valid()) m.set_face_handle(nh, Mesh::FaceHandle(r.fnew[f.idx()]));
    const Mesh::HalfedgeHandle next = in.next_halfedge_handle(h), prev = in.prev_halfedge_handle(h);
    if (next.is_valid()) m.set_next_halfedge_handle(nh, hnew(next));
    if (prev.is_valid()) m.set_prev_halfedge_handle(nh, hnew(prev));
  }
  m.request_vertex_status();
  m.request_edge_status();
  m.request_halfedge_status();
  m.request_face_status();
  if (in.has_vertex_status())
    for (int j = 0; j < nv; ++j) m.status(Mesh::VertexHandle(j)) = in.status(Mesh::VertexHandle(r.vold[j]));
  if (in.has_edge_status())
    for (int j = 0; j < ne; ++j) m.status(Mesh::EdgeHandle(j)) = in.status(Mesh::EdgeHandle(eold[j]));
  if (in.has_halfedge_status())
    for (int j = 0; j < 2 * ne; ++j) m.status(Mesh::HalfedgeHandle(j)) = in.status(Mesh::HalfedgeHandle(2 * eold[j >> 1] + (j & 1)));
  if (in.has_face_status())
    for (int j = 0; j < nf; ++j) m.status(Mesh::FaceHandle(j)) = in.status(Mesh::FaceHandle(fold[j]));
  return r;
}

// Each vertex's file vertex: `meshsal.source_vertex` when it follows the contract (vertices
// 0..n_source-1 are themselves, the copies after them map below n_source), else every vertex its
// own (a mesh built or edited in code, e.g. subdivided after reading, whose map is stale).
std::vector<int> source_of(const Mesh& mesh) {
  const int n = static_cast<int>(mesh.n_vertices());
  std::vector<int> src(n);
  for (int i = 0; i < n; ++i) src[i] = i;
  OpenMesh::VPropHandleT<int> hs;
  if (!mesh.get_property_handle(hs, props::source_vertex.name)) return src;
  const int ns = static_cast<int>(std::min<std::size_t>(source_vertex_count(mesh), mesh.n_vertices()));
  bool ok = true;
  for (auto v : mesh.vertices()) {
    const int s = mesh.property(hs, v);
    ok &= v.idx() < ns ? s == v.idx() : (s >= 0 && s < ns);
  }
  if (!ok) {
    log_warning("simplify: meshsal.source_vertex does not describe this mesh (edited after reading?); "
                "every vertex is taken as its own");
    return src;
  }
  for (auto v : mesh.vertices()) src[v.idx()] = mesh.property(hs, v);
  return src;
}

struct FloatMap {
  std::string name;
  bool persistent;
  std::vector<float> values;  // per output vertex
};

}  // namespace

int simplify_target_faces(const SimplifyOptions& o, int mesh_faces) {
  if (o.faces < 0) throw OptionError("simplify: faces must be at least 1 (or 0 to use the ratio)");
  if (o.faces > 0) {
    if (o.faces > mesh_faces)
      throw InputError("simplify: the target of " + std::to_string(o.faces) +
                       " faces exceeds the mesh's " + std::to_string(mesh_faces) + " faces");
    return o.faces;
  }
  if (!(o.ratio > 0.0 && o.ratio <= 1.0))
    throw OptionError("simplify: ratio must be in (0, 1]");
  const double t = std::round(o.ratio * mesh_faces);
  return std::max(1, static_cast<int>(std::min<double>(t, mesh_faces)));
}

SimplifyResult simplify(Mesh& mesh, const SimplifyOptions& o) {
  if (!(std::isfinite(o.saliency_weight) && o.saliency_weight >= 0.0))
    throw OptionError("simplify: saliency_weight must be a finite number >= 0");
  if (!(o.max_normal_deviation > 0.0 && o.max_normal_deviation <= 180.0))
    throw OptionError("simplify: max_normal_deviation must be in (0, 180] degrees");
  if (mesh.n_faces() == 0) throw InputError("simplify: the mesh has no faces");

  SimplifyResult r;
  r.input_faces = static_cast<int>(mesh.n_faces());
  r.input_vertices = static_cast<int>(mesh.n_vertices());
  r.target_faces = simplify_target_faces(o, r.input_faces);

  // The map: required when it steers, checked (finite) whenever it is there (it is carried).
  OpenMesh::VPropHandleT<float> hmap;
  const bool has_map = mesh.get_property_handle(hmap, o.property);
  if (o.saliency_weight > 0.0 || has_map) {
    if (!has_map) {
      if (auto t = props::stored_type(mesh, props::Entity::Vertex, o.property))
        throw InputError("simplify: vertex property '" + o.property + "' has type " + *t +
                         ", expected float");
      throw MissingPropertyError("simplify: input lacks the saliency map, vertex property '" +
                                     o.property + "' (float); run meshsal or meshsal-smooth first",
                                 o.property, "smooth");
    }
    validate_map(mesh, o.property.c_str(), "simplify");
  }

  const int nv = r.input_vertices;
  const std::vector<int> src = source_of(mesh);
  // Non-manifold spots: every vertex whose file vertex has copies (the file vertex too).
  std::vector<int> copies(nv, 0);
  for (int v = 0; v < nv; ++v)
    if (src[v] != v) ++copies[src[v]];
  std::vector<int> group(nv, -1);
  bool any_group = false;
  for (int v = 0; v < nv; ++v)
    if (copies[src[v]] > 0) group[v] = src[v], any_group = true;

  std::vector<double> weights;
  if (o.saliency_weight > 0.0) {
    float lo = mesh.property(hmap, Mesh::VertexHandle(0)), hi = lo;
    for (auto v : mesh.vertices()) {
      lo = std::min(lo, mesh.property(hmap, v));
      hi = std::max(hi, mesh.property(hmap, v));
    }
    weights.assign(nv, 1.0);
    if (hi > lo) {
      const double span = double(hi) - double(lo);
      for (auto v : mesh.vertices())
        weights[v.idx()] = 1.0 + o.saliency_weight * ((double(mesh.property(hmap, v)) - lo) / span);
    }
  }

  std::vector<char> lock(nv, 0);
  for (auto v : mesh.vertices()) {
    lock[v.idx()] = group[v.idx()] >= 0 || (o.keep_boundary && mesh.is_boundary(v));
    r.locked += lock[v.idx()];
  }

  Timer timer;  // the decimation, the renumbering included
  Reordered ro = reordered(mesh);
  Mesh& dm = ro.mesh;
  dm.request_face_normals();
  {
    const int nf = static_cast<int>(dm.n_faces());
#pragma omp parallel for schedule(static, 8192)
    for (int f = 0; f < nf; ++f) dm.set_normal(Mesh::FaceHandle(f), dm.calc_face_normal(Mesh::FaceHandle(f)));
  }
  for (int v = 0; v < nv; ++v) dm.status(Mesh::VertexHandle(ro.vnew[v])).set_locked(lock[v]);
  {
    std::vector<int> dgroup;
    if (any_group) {
      dgroup.assign(nv, -1);
      for (int v = 0; v < nv; ++v) dgroup[ro.vnew[v]] = group[v];
    }
    std::vector<double> dweights;
    if (!weights.empty()) {
      dweights.resize(nv);
      for (int v = 0; v < nv; ++v) dweights[ro.vnew[v]] = weights[v];
    }
    Decimation dec(dm, dweights, std::move(dgroup), o.max_normal_deviation, ro.vnew, ro.fold);
    r.collapses = static_cast<int>(dec.decimate_to_faces(static_cast<std::size_t>(r.target_faces)));
  }
  r.seconds = timer.seconds();

  // ---- the output, rebuilt as a file would be read (simplify.h), in the input's order -----------
  std::vector<int> rep(nv, -1);  // per file vertex: its first kept, non-isolated vertex
  for (int v = 0; v < nv; ++v) {
    const Mesh::VertexHandle dv(ro.vnew[v]);
    if (!dm.status(dv).deleted() && !dm.is_isolated(dv) && rep[src[v]] < 0) rep[src[v]] = v;
  }
  std::vector<int> out_of_source(nv, -1);
  for (int s = 0; s < nv; ++s)
    if (rep[s] >= 0) {
      out_of_source[s] = static_cast<int>(r.kept.size());
      r.kept.push_back(s);
    }
  const int k = static_cast<int>(r.kept.size());

  Mesh out;
  out.reserve(k, 3 * (r.target_faces + 2) / 2, r.target_faces + 2);
  for (int i = 0; i < k; ++i) out.add_vertex(mesh.point(Mesh::VertexHandle(rep[r.kept[i]])));
  std::vector<int> out_source(k);
  for (int i = 0; i < k; ++i) out_source[i] = i;
  std::vector<Mesh::VertexHandle> tri(3);
  int dropped = 0;
  for (const int fi : ro.fnew) {
    const Mesh::FaceHandle f(fi);
    if (dm.status(f).deleted()) continue;
    int c = 0;
    for (auto v : dm.fv_range(f)) tri[c++] = Mesh::VertexHandle(out_of_source[src[ro.vold[v.idx()]]]);
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
      ++dropped;  // cannot happen (the group check), kept as a guard
      continue;
    }
    if (out.add_face(tri).is_valid()) continue;
    for (auto& vh : tri) {  // a non-manifold spot: the face gets its own vertices (as io.cpp does)
      const int s = out_source[vh.idx()];
      const Vec3 p = out.point(vh);
      vh = out.add_vertex(p);
      out_source.push_back(s);
    }
    if (!out.add_face(tri).is_valid()) throw Error("simplify: internal: could not add a separated face");
  }
  if (dropped) log_warning("simplify: " + std::to_string(dropped) + " faces became degenerate and were dropped");

  // float vertex maps follow the kept vertices (a copy takes its file vertex's value)
  std::vector<FloatMap> maps;
  for (auto it = mesh.vprops_begin(); it != mesh.vprops_end(); ++it) {
    auto* p = dynamic_cast<OpenMesh::PropertyT<float>*>(*it);
    if (!p) continue;
    FloatMap fm{p->name(), p->persistent(), {}};
    fm.values.resize(out.n_vertices());
    for (std::size_t i = 0; i < out.n_vertices(); ++i) fm.values[i] = (*p)[rep[r.kept[out_source[i]]]];
    maps.push_back(std::move(fm));
  }
  for (const FloatMap& fm : maps) {
    OpenMesh::VPropHandleT<float> h;
    out.add_property(h, fm.name);
    out.property(h).set_persistent(fm.persistent);
    for (std::size_t i = 0; i < out.n_vertices(); ++i) out.property(h, Mesh::VertexHandle(int(i))) = fm.values[i];
  }
  // the run records (and any other meshsal string or int of the mesh, but the vertex count)
  for (auto it = mesh.mprops_begin(); it != mesh.mprops_end(); ++it) {
    if (!*it) continue;
    const std::string name = (*it)->name();
    if (name.rfind("meshsal.", 0) != 0 || name == props::source_vertex_count.name) continue;
    if (auto* ps = dynamic_cast<OpenMesh::PropertyT<std::string>*>(*it)) {
      OpenMesh::MPropHandleT<std::string> h;
      out.add_property(h, name);
      out.mproperty(h).set_persistent(true);
      out.property(h) = (*ps)[0];
    } else if (auto* pi = dynamic_cast<OpenMesh::PropertyT<int>*>(*it)) {
      OpenMesh::MPropHandleT<int> h;
      out.add_property(h, name);
      out.mproperty(h).set_persistent(true);
      out.property(h) = (*pi)[0];
    }
  }
  auto hs = props::get_or_add(out, props::source_vertex);
  for (auto v : out.vertices()) out.property(hs, v) = out_source[v.idx()];
  out.property(props::get_or_add(out, props::source_vertex_count)) = k;

  r.output_faces = static_cast<int>(out.n_faces());
  r.output_vertices = static_cast<int>(out.n_vertices());
  r.reached = r.output_faces <= r.target_faces;

  RunRecord rec("simplify");
  rec.option("target_faces", r.target_faces)
      .option("saliency_weight", o.saliency_weight)
      .option("property", o.property)
      .option("keep_boundary", o.keep_boundary)
      .option("max_normal_deviation", o.max_normal_deviation)
      .result("input_faces", r.input_faces)
      .result("output_faces", r.output_faces)
      .result("output_vertices", r.output_vertices)
      .result("collapses", r.collapses);
  store_run_record(out, rec);

  mesh = out;
  if (!r.reached)
    log_warning("simplify: stopped at " + std::to_string(r.output_faces) + " faces (target " +
                std::to_string(r.target_faces) + "): no further collapse keeps the mesh manifold " +
                "and its normals" + (o.keep_boundary ? " and its boundary" : ""));
  log_info("simplify: " + std::to_string(r.input_faces) + " -> " + std::to_string(r.output_faces) +
           " faces in " + std::to_string(r.seconds) + " s");
  return r;
}

}  // namespace meshsal
