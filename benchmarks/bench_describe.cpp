// bench_describe [MESHES_DIR] [--runs N] [--big-runs M] [--no-big]: wall and CPU seconds of the
// describe stage, descriptors stored in meshsal.zernike as the stage does (median of N runs, of
// M = 3 for the 1.2 M-vertex mesh; each run in a fresh forked process, so that it allocates what a
// `meshsal-describe` run allocates), and peak memory, on psb_361_vase (15 K), psb_281_armadillo
// (25 K), igea (134 K) and igea subdivided twice with √3 (1.21 M). Each mesh is read in its own
// child process so that its peak resident size is its own.
#include "bench_common.h"

#include <meshsal/describe.h>
#include <meshsal/io.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

using namespace meshsal;

namespace {
void run(const std::string& label, const std::string& path, int subdivisions, int runs) {
  bench::in_child("bench_describe", [&] {
    Mesh mesh;
    read_mesh(path, mesh);
    if (subdivisions) mesh = bench::subdivided(mesh, subdivisions);
    std::vector<double> wall, cpu, peak;
    for (int i = 0; i < runs; ++i) {
      // one run in a process of its own (forked with the mesh in memory), as a fresh
      // `meshsal-describe` runs it: the property and every buffer allocated anew
      const auto m = bench::in_child_values<3>("bench_describe", [&] {
        const double w0 = bench::now(), c0 = bench::cpu_seconds();
        describe(mesh, DescribeOptions());  // the stage: descriptors into meshsal.zernike
        return std::array<double, 3>{bench::now() - w0, bench::cpu_seconds() - c0, bench::peak_mib()};
      });
      if (m[0] < 0) throw std::runtime_error("a run failed");
      wall.push_back(m[0]), cpu.push_back(m[1]), peak.push_back(m[2]);
    }
    std::printf("| %-22s | %9zu | %8.3f | %8.3f | %7.0f |\n", label.c_str(), mesh.n_vertices(),
                bench::median(wall), bench::median(cpu), *std::max_element(peak.begin(), peak.end()));
  });
}
}  // namespace

int main(int argc, char** argv) {
  std::string dir = "../shared/data/meshes";
  int runs = 5, big_runs = 3;
  bool big = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--big-runs") && i + 1 < argc) big_runs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-big")) big = false;
    else dir = argv[i];
  }
  if (runs < 1 || big_runs < 1) {
    std::fprintf(stderr, "bench_describe: --runs and --big-runs must be at least 1\n");
    return 2;
  }
  std::printf("describe (default options), median of %d runs (%d for the 1.2 M mesh); wall and CPU seconds, "
              "peak MiB\n", runs, big_runs);
  std::printf("| %-22s | %9s | %8s | %8s | %7s |\n|---|---|---|---|---|\n", "mesh", "vertices", "wall s",
              "cpu s", "peak MiB");
  run("psb_361_vase", dir + "/psb_361_vase.off", 0, runs);
  run("psb_281_armadillo", dir + "/psb_281_armadillo.off", 0, runs);
  run("igea", dir + "/igea.off", 0, runs);
  if (big) run("igea, sqrt3 x2", dir + "/igea.off", 2, big_runs);
}
