// bench_segment [MESHES_DIR] [--runs N] [--only NAME] [--method auto|direct|multilevel]:
// wall time of the segment stage's two parts (segments, patches) on real meshes and on a
// ≥ 1 M-vertex mesh (igea subdivided twice with OpenMesh's √3 scheme), median of N runs (1 run for
// the big mesh), with the Ncut of the result and of a geodesic-Voronoi partition with as many
// parts, the process CPU time of the whole stage (both threads) and the peak memory. Each mesh
// runs in its own child process, so that its peak resident size (getrusage ru_maxrss, which
// includes reading, describing and subdividing) is its own.
#include "bench_common.h"

#include <meshsal/describe.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/segment.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace meshsal;
using bench::subdivided;
using bench::cpu_seconds;
using bench::median;

namespace {

void bench_mesh(const std::string& dir, const std::string& name, int subdivisions, int runs,
           const SegmentOptions& opt) {
  Mesh mesh;
  read_mesh(dir + "/" + name, mesh);
  if (subdivisions) mesh = subdivided(mesh, subdivisions);
  describe(mesh);
  std::vector<double> seg_s, patch_s, cpu_s;
  SegmentResult r;
  for (int i = 0; i < runs; ++i) {
    const double cpu0 = cpu_seconds();
    r = segment(mesh, opt);
    cpu_s.push_back(cpu_seconds() - cpu0);
    seg_s.push_back(r.seconds_segments);
    patch_s.push_back(r.seconds_patches);
  }
  const double voronoi = ncut_value(mesh, geodesic_voronoi(mesh, r.segments), opt);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("%-22s %9zu %5d %5d %7.3f %7.3f %7.3f %7.3f %8.3f %9.3f %8.0f\n",
              (name + (subdivisions ? " sqrt3^" + std::to_string(subdivisions) : "")).c_str(),
              mesh.n_vertices(), r.segments, r.patches, median(seg_s), median(patch_s),
              median(seg_s) + median(patch_s), median(cpu_s), r.ncut, voronoi,
              usage.ru_maxrss / 1024.0);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = "../shared/data/meshes", only;
  int runs = 3;
  SegmentOptions opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--debug") set_log_level(LogLevel::Debug);
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else if (a == "--method" && i + 1 < argc) {
      const std::string m = argv[++i];
      opt.method = m == "direct" ? SegmentMethod::Direct
                   : m == "multilevel" ? SegmentMethod::Multilevel : SegmentMethod::Auto;
    } else dir = a;
  }
  struct Case {
    std::string name;
    int subdivisions, runs;
  };
  const std::vector<Case> cases{{"psb_361_vase.off", 0, runs},
                                {"psb_281_armadillo.off", 0, runs},
                                {"igea.off", 0, runs},
                                {"igea.off", 2, 1}};
  std::printf("%-22s %9s %5s %5s %7s %7s %7s %7s %8s %9s %8s\n", "mesh", "vertices", "segs",
              "ptchs", "seg_s", "patch_s", "total_s", "cpu_s", "ncut", "voronoi", "peak_MiB");
  for (const Case& c : cases) {
    const std::string label = c.name + (c.subdivisions ? "^" + std::to_string(c.subdivisions) : "");
    if (!only.empty() && label != only) continue;
    bench::in_child("bench_segment", [&] { bench_mesh(dir, c.name, c.subdivisions, c.runs, opt); });
  }
  return 0;
}
