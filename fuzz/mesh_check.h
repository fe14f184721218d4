// fuzz/mesh_check.h: what a successful read promises the stages, checked by the fuzz targets and
// by tests/test_fuzz_cases.cpp: every face a closed loop of 3 halfedges inside the arrays, every
// vertex's outgoing halfedge leaving it. A violation prints one line and aborts (a finding).
#pragma once

#include <meshsal/mesh.h>

#include <cstdio>
#include <cstdlib>

namespace meshsal::fuzz {

[[noreturn]] inline void fail(const char* what, int index) {
  std::fprintf(stderr, "fuzz: read_mesh returned an inconsistent mesh: %s (element %d)\n", what,
               index);
  std::abort();
}

inline void check_mesh(const Mesh& m) {
  const auto nv = static_cast<int>(m.n_vertices());
  const auto nh = static_cast<int>(m.n_halfedges());
  auto ok = [](auto h, int n) { return h.is_valid() && h.idx() < n; };
  for (auto f : m.faces()) {
    const auto h0 = m.halfedge_handle(f);
    if (!ok(h0, nh)) fail("a face's halfedge is out of range", f.idx());
    auto h = h0;
    int k = 0;
    do {
      if (m.face_handle(h) != f) fail("a halfedge of a face's loop belongs to another face", f.idx());
      if (!ok(m.to_vertex_handle(h), nv)) fail("a halfedge points to no vertex", h.idx());
      h = m.next_halfedge_handle(h);
      if (!ok(h, nh)) fail("a next halfedge is out of range", f.idx());
    } while (h != h0 && ++k < 3);
    if (h != h0) fail("a face is not a closed loop of 3 halfedges", f.idx());
  }
  for (auto v : m.vertices()) {
    const auto h = m.halfedge_handle(v);
    if (!h.is_valid()) continue;  // isolated
    if (h.idx() >= nh) fail("a vertex's halfedge is out of range", v.idx());
    if (m.from_vertex_handle(h) != v) fail("a vertex's halfedge does not leave it", v.idx());
  }
}

}  // namespace meshsal::fuzz
