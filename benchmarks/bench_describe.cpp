// bench_describe [MESHES_DIR] [--runs N] [--no-big]: wall and CPU seconds of the describe stage
// (median of N runs; 1 run for the 1.2 M-vertex mesh) and peak memory, on psb_361_vase (15 K),
// psb_281_armadillo (25 K), igea (134 K) and igea subdivided twice with √3 (1.21 M). Each mesh runs
// in its own child process so that its peak resident size is its own.
#include "bench_common.h"

#include <meshsal/describe.h>
#include <meshsal/io.h>

#include <cstdio>
#include <cstring>
#include <string>

using namespace meshsal;

namespace {
void run(const std::string& label, const std::string& path, int subdivisions, int runs) {
  bench::in_child("bench_describe", [&] {
    Mesh mesh;
    read_mesh(path, mesh);
    if (subdivisions) mesh = bench::subdivided(mesh, subdivisions);
    std::vector<double> wall, cpu;
    for (int i = 0; i < runs; ++i) {
      const double w0 = bench::now(), c0 = bench::cpu_seconds();
      zernike_descriptors(mesh, DescribeOptions());
      wall.push_back(bench::now() - w0);
      cpu.push_back(bench::cpu_seconds() - c0);
    }
    std::printf("| %-22s | %9zu | %8.3f | %8.3f | %7.0f |\n", label.c_str(), mesh.n_vertices(),
                bench::median(wall), bench::median(cpu), bench::peak_mib());
  });
}
}  // namespace

int main(int argc, char** argv) {
  std::string dir = "../shared/data/meshes";
  int runs = 5;
  bool big = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-big")) big = false;
    else dir = argv[i];
  }
  std::printf("describe (default options), median of %d runs; wall and CPU seconds, peak MiB\n", runs);
  std::printf("| %-22s | %9s | %8s | %8s | %7s |\n|---|---|---|---|---|\n", "mesh", "vertices", "wall s",
              "cpu s", "peak MiB");
  run("psb_361_vase", dir + "/psb_361_vase.off", 0, runs);
  run("psb_281_armadillo", dir + "/psb_281_armadillo.off", 0, runs);
  run("igea", dir + "/igea.off", 0, runs);
  if (big) run("igea, sqrt3 x2", dir + "/igea.off", 2, 1);
}
