// benchmarks/bench_common.h: what the benchmark programs share (medians, CPU time, peak memory,
// the ≥ 1 M-vertex mesh made by subdividing a real one).
#pragma once

#include <meshsal/mesh.h>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/Sqrt3T.hh>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <vector>

namespace meshsal::bench {

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// User + system seconds of this process (on a shared machine wall time includes waiting).
inline double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

/// Peak resident memory of this process so far, MiB.
inline double peak_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

/// `steps` rounds of OpenMesh's √3 subdivision (vertices ~ x3 a round): igea (134 K) twice gives
/// 1.21 M vertices, a real shape at a million-vertex size.
inline Mesh subdivided(const Mesh& in, int steps) {
  OpenMesh::TriMesh_ArrayKernelT<> tmp;
  for (auto v : in.vertices()) tmp.add_vertex(OpenMesh::vector_cast<OpenMesh::Vec3f>(in.point(v)));
  for (auto f : in.faces()) {
    std::vector<OpenMesh::VertexHandle> fv;
    for (auto v : in.fv_range(f)) fv.emplace_back(v.idx());
    tmp.add_face(fv);
  }
  OpenMesh::Subdivider::Uniform::Sqrt3T<OpenMesh::TriMesh_ArrayKernelT<>> sqrt3;
  sqrt3.attach(tmp);
  sqrt3(static_cast<std::size_t>(steps));
  sqrt3.detach();
  Mesh out;
  for (auto v : tmp.vertices()) out.add_vertex(OpenMesh::vector_cast<Vec3>(tmp.point(v)));
  for (auto f : tmp.faces()) {
    std::vector<Mesh::VertexHandle> fv;
    for (auto v : tmp.fv_range(f)) fv.emplace_back(v.idx());
    out.add_face(fv);
  }
  return out;
}

}  // namespace meshsal::bench
