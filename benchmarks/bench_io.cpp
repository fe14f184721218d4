// bench_io: reading speed of meshsal's own readers (docs/robustness.md) against OpenMesh's, on a
// large mesh: psb_361_vase subdivided with √3 (--rounds R, default 3: 401 K vertices; the docs'
// figures use 4: 1.20 M), carrying the properties a saliency run writes (25 descriptor values,
// ids and maps a vertex, run records), so that the `.om` is the size a stage hands the next.
//   bench_io [--runs N] [--mesh PATH] [--rounds R] [--tmp DIR]
// Prints, per format, the median wall time of N reads with meshsal::read_mesh (what every stage
// does) and with OpenMesh's reader of the same bytes (OpenMesh::IO::read_mesh, what meshsal used
// until 2026-12-15), and their ratio.
#include "bench_common.h"

#include <meshsal/io.h>
#include <meshsal/properties.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <random>
#include <string>

using namespace meshsal;

namespace {

void add_stage_properties(Mesh& m) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto z = props::get_or_add(m, props::zernike);
  auto seg = props::get_or_add(m, props::segment);
  auto patch = props::get_or_add(m, props::patch);
  auto bg = props::get_or_add(m, props::saliency_background);
  auto fg = props::get_or_add(m, props::saliency_foreground);
  auto sal = props::get_or_add(m, props::saliency);
  auto src = props::get_or_add(m, props::source_vertex);
  for (auto v : m.vertices()) {
    std::vector<float>& d = m.property(z, v);
    d.resize(25);
    for (float& x : d) x = u(rng);
    m.property(seg, v) = v.idx() % 20;
    m.property(patch, v) = v.idx() % 1000;
    m.property(bg, v) = u(rng);
    m.property(fg, v) = u(rng);
    m.property(sal, v) = u(rng);
    m.property(src, v) = v.idx();
  }
  m.property(props::get_or_add(m, props::source_vertex_count)) = static_cast<int>(m.n_vertices());
  RunRecord r("describe");
  r.option("radius", 0.03);
  store_run_record(m, r);
}

double time_reads(int runs, const std::function<void()>& read) {
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const double s = bench::now();
    read();
    t.push_back(bench::now() - s);
  }
  return bench::median(t);
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5, rounds = 3;
  std::string mesh_path = "../shared/data/meshes/psb_361_vase.off", tmp = "/tmp";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) { std::cerr << a << " needs a value\n"; std::exit(2); }
      return argv[++i];
    };
    if (a == "--runs") runs = std::atoi(next().c_str());
    else if (a == "--mesh") mesh_path = next();
    else if (a == "--rounds") rounds = std::atoi(next().c_str());
    else if (a == "--tmp") tmp = next();
    else { std::cerr << "usage: bench_io [--runs N] [--mesh PATH] [--rounds R] [--tmp DIR]\n"; return 2; }
  }
  omlog().disable();
  omerr().disable();
  Mesh m;
  try {
    read_mesh(mesh_path, m);
  } catch (const std::exception& e) {
    std::cerr << "bench_io: " << e.what() << " (needs ../shared/data; --mesh PATH for another mesh)\n";
    return 1;
  }
  if (rounds > 0) m = bench::subdivided(m, rounds);
  add_stage_properties(m);
  std::printf("bench_io: %zu vertices, %zu faces, median of %d reads each\n", m.n_vertices(), m.n_faces(), runs);
  std::printf("%-6s %10s %12s %14s %8s\n", "format", "MiB", "meshsal s", "OpenMesh s", "ratio");

  for (const std::string fmt : {"om", "ply", "off", "obj", "stl"}) {
    const std::string path = tmp + "/bench_io." + fmt;
    // .om as the stages write it; PLY and STL binary, OFF and OBJ text
    const OpenMesh::IO::Options wopt = fmt == "ply" || fmt == "stl" ? OpenMesh::IO::Options::Binary
                                                                    : OpenMesh::IO::Options::Default;
    if (fmt == "om") {
      write_mesh(m, path);
    } else if (!OpenMesh::IO::write_mesh(m, path, wopt)) {
      std::fprintf(stderr, "bench_io: could not write %s\n", path.c_str());
      continue;
    }
    std::ifstream f(path, std::ios::binary | std::ios::ate);
    const double mib = static_cast<double>(f.tellg()) / (1024.0 * 1024.0);
    const double ours = time_reads(runs, [&] {
      Mesh r;
      read_mesh(path, r);
    });
    const double theirs = time_reads(runs, [&] {
      Mesh r;
      OpenMesh::IO::Options opt = fmt == "om" ? OpenMesh::IO::Options::Custom : OpenMesh::IO::Options::Default;
      OpenMesh::IO::read_mesh(r, path, opt);
    });
    std::printf("%-6s %10.1f %12.3f %14.3f %8.2f\n", fmt.c_str(), mib, ours, theirs, ours / theirs);
    std::remove(path.c_str());
  }
  return 0;
}
