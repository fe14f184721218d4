// bench_simplify [DATA_DIR] [--weight W] [--no-big] [--only NAME] [--big-mesh FILE.om] [--big-out PREFIX]
//                [--vase-mesh FILE.om] [--runs N]
// (--only none: the speed part alone): saliency-guided simplification
// (meshsal/simplify.h) against plain quadric decimation (W = 0) at the same face count.
//
// Quality: on the vase, the armadillo, igea (DATA_DIR/meshes) and the gaze meshes (DATA_DIR/gaze)
// at 10 %, 5 % and 2 % of the faces, the one-sided distance from the original surface to the
// simplified one: each original vertex (in a face) to the nearest point of the simplified
// triangles (a BVH, libsaliency/src/spatial.h), in % of the bounding-box diagonal, mean and 95th
// percentile, over the top 20 % of the vertices by a map and over the other 80 %. The map that
// splits is meshsal's default map (the whole job of `meshsal`, which also guides), and on the gaze
// meshes also the human fixation time (its `nan` vertices left out).
// Speed: two meshes on either side of a million vertices, each to 1 % of its faces, the
// decimation alone (SimplifyResult::seconds, the map computed before), wall and CPU seconds,
// medians of --runs N (default 3), the weights' runs interleaved (W, 0, W, 0, ...) so that a slow
// spell of the machine falls on both; skipped with --no-big:
//  - psb_361_vase subdivided three times with Loop (951 K vertices: the million-vertex mesh of
//    issue 18's table and benchmarks/report.sh's bars);
//  - igea subdivided twice (√3, 1.21 M vertices).
// --big-mesh FILE.om (igea) and --vase-mesh FILE.om: the subdivided mesh with its map is read from
// FILE when it exists, else made and written there (the map of a million vertices takes a minute
// or more); --big-out PREFIX writes igea's results to PREFIX_wW.om (the first run's; to compare
// outputs across versions with cmp).
// Prints Markdown tables. Without DATA_DIR (default ../shared/data) every part says it is skipped.
#include "bench_common.h"

#include "job.h"

#include "../libsaliency/src/spatial.h"

#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/simplify.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>
#include <sys/stat.h>
#include <vector>

using namespace meshsal;

namespace {

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

double diagonal(const Mesh& m) {
  Vec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (auto v : m.vertices()) lo.minimize(m.point(v)), hi.maximize(m.point(v));
  return (hi - lo).norm();
}

// The default map of `meshsal` (apps/job.h), on the mesh as read.
void compute_map(Mesh& m) {
  cli::JobOptions job;
  cli::run_job(m, job, job.fusion.resolved());
}

// Distance from each file vertex of `orig` that lies in a face to the surface of `simp`; NaN for
// the others.
std::vector<double> distances(const Mesh& orig, const Mesh& simp) {
  std::vector<Vec3> pts(simp.n_vertices());
  for (auto v : simp.vertices()) pts[v.idx()] = simp.point(v);
  std::vector<int> tris;
  std::vector<int> faces;
  for (auto f : simp.faces()) {
    for (auto v : simp.fv_range(f)) tris.push_back(v.idx());
    faces.push_back(f.idx());
  }
  const detail::TriangleBVH bvh(pts, tris, faces);
  const std::size_t n = source_vertex_count(orig);
  std::vector<double> d(n, std::nan(""));
  const double start = 1e-3 * diagonal(orig);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
    const Mesh::VertexHandle v(static_cast<int>(i));
    if (orig.is_isolated(v)) continue;
    const Vec3 q = orig.point(v);
    double best2 = std::numeric_limits<double>::infinity();
    for (double r = start; !std::isfinite(best2); r *= 4) {
      bvh.for_each_within(q, r, [&](int fi) {
        const int* t = &tris[3 * fi];
        best2 = std::min(best2, detail::point_triangle_distance2(q, pts[t[0]], pts[t[1]], pts[t[2]]));
      });
    }
    d[i] = std::sqrt(best2);
  }
  return d;
}

struct Stats {
  double mean = 0, p95 = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  std::sort(v.begin(), v.end());
  s.p95 = v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * v.size())) - 1)];
  return s;
}

// Top 20 % (by `split`, NaN left out) and the rest.
void split_stats(const std::vector<double>& d, const std::vector<double>& split, double diag, Stats& top,
                 Stats& rest) {
  std::vector<double> vals;
  for (std::size_t i = 0; i < d.size(); ++i)
    if (std::isfinite(d[i]) && std::isfinite(split[i])) vals.push_back(split[i]);
  std::vector<double> sorted = vals;
  std::sort(sorted.begin(), sorted.end());
  const double cut = sorted.empty() ? 0 : sorted[static_cast<std::size_t>(0.8 * (sorted.size() - 1))];
  std::vector<double> a, b;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!std::isfinite(d[i]) || !std::isfinite(split[i])) continue;
    (split[i] > cut ? a : b).push_back(100.0 * d[i] / diag);
  }
  top = stats(a), rest = stats(b);
}

std::vector<double> read_values(const std::string& path, std::size_t n) {
  std::ifstream f(path);
  std::vector<double> v;
  std::string line;
  while (std::getline(f, line)) v.push_back(line == "nan" ? std::nan("") : std::strtod(line.c_str(), nullptr));
  v.resize(n, std::nan(""));
  return v;
}

void bench_mesh(const std::string& name, const std::string& path, const std::string& fixation, double w) {
  Mesh orig;
  read_mesh(path, orig);
  compute_map(orig);
  const double diag = diagonal(orig);
  const std::vector<double> ours = source_values(orig, props::saliency.name);
  std::vector<double> human;
  if (!fixation.empty()) human = read_values(fixation, source_vertex_count(orig));
  for (double ratio : {0.10, 0.05, 0.02}) {
    SimplifyOptions plain, guided;
    plain.ratio = guided.ratio = ratio;
    plain.saliency_weight = 0.0;
    guided.saliency_weight = w;
    Mesh a = orig, b = orig;
    const SimplifyResult ra = simplify(a, plain);
    const SimplifyResult rb = simplify(b, guided);
    const std::vector<double> da = distances(orig, a), db = distances(orig, b);
    auto row = [&](const char* by, const std::vector<double>& split) {
      Stats at, ar, bt, br;
      split_stats(da, split, diag, at, ar);
      split_stats(db, split, diag, bt, br);
      std::printf("| %s | %zu | %g %% (%d) | %s | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f |\n",
                  name.c_str(), source_vertex_count(orig), 100 * ratio, rb.output_faces, by, at.mean, at.p95,
                  bt.mean, bt.p95, ar.mean, ar.p95, br.mean, br.p95);
    };
    row("ours", ours);
    if (!human.empty()) row("fixation", human);
    std::fflush(stdout);
    (void)ra;
  }
}

// The speed rows of one mesh: `source` subdivided `rounds` times (or read from `cache`, written
// there when absent), to 1 % of its faces at W = `w` and W = 0, `runs` runs of each interleaved.
void speed_rows(const char* label, const std::string& source, Mesh (*subdivide)(Mesh, int), int rounds,
                const std::string& cache, const std::string& out_prefix, double w, int runs) {
  if (!exists(source)) {
    std::printf("SKIPPED: %s is absent: no speed figure for %s\n", source.c_str(), label);
    return;
  }
  Mesh m;
  if (!cache.empty() && exists(cache)) {
    read_mesh(cache, m);
  } else {
    read_mesh(source, m);
    m = subdivide(m, rounds);
    props::remove(m, props::source_vertex);  // stale after subdividing: the mesh is its own file now
    props::remove(m, props::source_vertex_count);
    compute_map(m);
    if (!cache.empty()) write_mesh(m, cache);
  }
  // the cached file carries the source ids the map's writing added: the mesh is its own file
  props::remove(m, props::source_vertex);
  props::remove(m, props::source_vertex_count);
  std::vector<double> weights{w};
  if (w != 0.0) weights.push_back(0.0);
  std::vector<std::vector<double>> wall(weights.size()), cpu(weights.size());
  std::vector<SimplifyResult> r(weights.size());
  for (int run = 0; run < runs; ++run)
    for (std::size_t k = 0; k < weights.size(); ++k) {
      Mesh c = m;
      SimplifyOptions o;
      o.ratio = 0.01;
      o.saliency_weight = weights[k];
      const double cpu0 = bench::cpu_seconds();
      r[k] = simplify(c, o);
      cpu[k].push_back(bench::cpu_seconds() - cpu0);  // includes the output's rebuild (small)
      wall[k].push_back(r[k].seconds);
      if (!out_prefix.empty() && run == 0)
        write_mesh(c, out_prefix + "_w" + std::to_string(static_cast<int>(weights[k])) + ".om");
    }
  for (std::size_t k = 0; k < weights.size(); ++k) {
    std::string all;
    for (double t : wall[k]) {
      char b[32];
      std::snprintf(b, sizeof b, "%s%.2f", all.empty() ? "" : " ", t);
      all += b;
    }
    std::printf("| %s | %zu | %d | %d | %g | %.2f | %s | %.2f |\n", label, m.n_vertices(), r[k].input_faces,
                r[k].output_faces, weights[k], bench::median(wall[k]), all.c_str(), bench::median(cpu[k]));
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = "../shared/data", only, big_mesh, big_out, vase_mesh;
  int runs = 3;
  double w = SimplifyOptions{}.saliency_weight;
  bool big = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--weight" && i + 1 < argc) w = std::atof(argv[++i]);
    else if (a == "--no-big") big = false;
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else if (a == "--big-mesh" && i + 1 < argc) big_mesh = argv[++i];
    else if (a == "--big-out" && i + 1 < argc) big_out = argv[++i];
    else if (a == "--vase-mesh" && i + 1 < argc) vase_mesh = argv[++i];
    else if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else data = a;
  }
  set_log_level(LogLevel::Warning);
  if (!exists(data + "/meshes")) {
    std::printf("SKIPPED: %s/meshes is absent: no quality or speed figures\n", data.c_str());
    return 0;
  }
  std::printf("Guided: W = %g; plain: W = 0 at the same face count. Distance from each original vertex to\n"
              "the simplified surface, %% of the bounding-box diagonal, mean / 95th percentile.\n\n", w);
  std::printf("| mesh | vertices | faces kept | split by | top 20 %% plain | top 20 %% guided | rest plain | rest guided |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  struct Item {
    std::string name, path, fixation;
  };
  std::vector<Item> items = {{"vase", data + "/meshes/psb_361_vase.off", ""},
                             {"armadillo", data + "/meshes/psb_281_armadillo.off", ""},
                             {"igea", data + "/meshes/igea.off", ""}};
  if (exists(data + "/gaze/meshes")) {
    for (const char* g : {"bunny", "dragon", "horse", "igea", "vase", "hand", "octopus", "fandisk", "rockerarm",
                          "meca", "sofa", "michael3", "james", "car"})
      items.push_back({std::string("gaze ") + g, data + "/gaze/meshes/" + g + ".obj",
                       data + "/gaze/per_vertex/" + g + "_fixation_time.txt"});
  } else {
    std::printf("SKIPPED: %s/gaze is absent: no rows split by human fixations\n", data.c_str());
  }
  for (const Item& it : items) {
    if (!only.empty() && it.name.find(only) == std::string::npos) continue;
    if (!exists(it.path)) {
      std::printf("SKIPPED: %s is absent\n", it.path.c_str());
      continue;
    }
    try {
      bench_mesh(it.name, it.path, it.fixation, w);
    } catch (const std::exception& e) {
      std::printf("| %s | error: %s |\n", it.name.c_str(), e.what());
    }
  }
  if (!big) return 0;
  std::printf("\n| speed: mesh | vertices | faces | to | W | decimation wall s (median) | runs | CPU s (median) |\n"
              "|---|---|---|---|---|---|---|---|\n");
  speed_rows("vase, Loop x3", data + "/meshes/psb_361_vase.off", bench::loop_subdivided, 3, vase_mesh, "", w,
             runs);
  speed_rows("igea, sqrt3 x2", data + "/meshes/igea.off", bench::subdivided, 2, big_mesh, big_out, w, runs);
  return 0;
}
