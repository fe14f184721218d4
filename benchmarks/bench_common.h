// benchmarks/bench_common.h: what the benchmark programs share (medians, CPU time, peak memory,
// the ≥ 1 M-vertex mesh made by subdividing a real one).
#pragma once

#include <meshsal/mesh.h>

#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/Sqrt3T.hh>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <exception>
#include <utility>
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

/// `steps` rounds of one of OpenMesh's uniform subdivision schemes, statuses requested and the
/// mesh garbage-collected after.
template <class Scheme>
Mesh subdivided_by(Mesh mesh, int steps) {
  mesh.request_vertex_status();
  mesh.request_edge_status();
  mesh.request_face_status();
  Scheme scheme;
  scheme.attach(mesh);
  scheme(static_cast<std::size_t>(steps));
  scheme.detach();
  mesh.garbage_collection();
  return mesh;
}

/// `steps` rounds of √3 subdivision (vertices ~ x3 a round): igea (134 K) twice gives 1.21 M
/// vertices, a real shape at a million-vertex size.
inline Mesh subdivided(Mesh mesh, int steps) {
  return subdivided_by<OpenMesh::Subdivider::Uniform::Sqrt3T<Mesh, double>>(std::move(mesh), steps);
}

/// `steps` rounds of Loop subdivision (vertices ~ x4 a round), as `make_meshes loop`:
/// psb_361_vase three times gives 951 480 vertices, the million-vertex mesh of the issues' tables.
inline Mesh loop_subdivided(Mesh mesh, int steps) {
  return subdivided_by<OpenMesh::Subdivider::Uniform::LoopT<Mesh, double>>(std::move(mesh), steps);
}

/// Runs `work` in a child process and waits for it, so that the child's peak resident size
/// (getrusage) is its own, and returns the N values `work` returns (through a pipe); an exception
/// in the child is printed as "<label>: <what>" on stderr and gives N values of -1.
template <std::size_t N, class F>
std::array<double, N> in_child_values(const char* label, F&& work) {
  std::array<double, N> values;
  values.fill(-1);
  constexpr std::size_t bytes = N * sizeof(double);
  int fd[2];
  if (pipe(fd) != 0) return values;
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    std::array<double, N> got;
    got.fill(-1);
    int code = 0;
    try {
      got = work();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", label, e.what());
      code = 1;
    }
    std::fflush(stdout);
    if (bytes > 0 && write(fd[1], got.data(), bytes) != static_cast<ssize_t>(bytes)) code = 1;
    _exit(code);
  }
  close(fd[1]);
  if (pid > 0 && bytes > 0 && read(fd[0], values.data(), bytes) != static_cast<ssize_t>(bytes)) values.fill(-1);
  close(fd[0]);
  int status = 0;
  if (pid > 0) waitpid(pid, &status, 0);
  return values;
}

/// in_child_values for work that returns nothing (it prints its own results).
template <class F>
void in_child(const char* label, F&& work) {
  in_child_values<0>(label, [&] {
    work();
    return std::array<double, 0>{};
  });
}

}  // namespace meshsal::bench
