// bench_render [DATA_DIR] [RUNS]: time of meshsal::render (default options: 1200 x 900, six views,
// 2 x 2 supersampling) on psb_361_vase (15 K vertices), igea (134 K) and igea subdivided twice
// with OpenMesh's sqrt(3) subdivider (1.2 M), coloured by a float property; median of RUNS runs.
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/render.h>

#include "bench_common.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace {

double median_seconds(const meshsal::Mesh& mesh, const meshsal::RenderOptions& o, int runs) {
  std::vector<double> t;
  for (int r = 0; r < runs; ++r) {
    meshsal::Timer timer;
    const meshsal::Image image = meshsal::render(mesh, o);
    t.push_back(timer.seconds());
    if (image.rgb.empty()) std::abort();
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void bench_mesh(const std::string& name, meshsal::Mesh& mesh, int runs) {
  // A float property to colour by (the height), so that the colour-map path is timed.
  auto h = meshsal::props::get_or_add(mesh, meshsal::props::saliency);
  for (auto v : mesh.vertices()) mesh.property(h, v) = static_cast<float>(mesh.point(v)[1]);
  meshsal::RenderOptions o;
  o.property = meshsal::props::saliency.name;
  const double grid = median_seconds(mesh, o, runs);
  o.views = 1;
  const double single = median_seconds(mesh, o, runs);
  std::printf("%-22s %9zu %9zu   %8.3f   %8.3f\n", name.c_str(), mesh.n_vertices(), mesh.n_faces(),
              grid, single);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : "../shared/data";
  const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  std::printf("render, 1200x900, supersample 2, %d thread(s), median of %d runs (seconds)\n", threads, runs);
  std::printf("%-22s %9s %9s   %8s   %8s\n", "mesh", "vertices", "faces", "6 views", "1 view");
  try {
    meshsal::Mesh vase, igea;
    meshsal::read_mesh(data + "/meshes/psb_361_vase.off", vase);
    bench_mesh("psb_361_vase", vase, runs);
    meshsal::read_mesh(data + "/meshes/igea.off", igea);
    bench_mesh("igea", igea, runs);
    meshsal::Mesh big = meshsal::bench::subdivided(igea, 2);
    bench_mesh("igea sqrt3 x2", big, runs);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
