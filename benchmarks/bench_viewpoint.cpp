// bench_viewpoint [GAZE_DIR] [--runs N] [--only NAME] [--speed-only]: what the best view (viewpoint.h) shows of
// where people looked, and how long the search takes. Printed, never asserted.
//
// For each gaze mesh (GAZE_DIR, default ../shared/data/gaze: meshes/<name>.obj and
// per_vertex/<name>_fixation_time.txt, one value per file vertex, nan left out) and each map —
// meshsal's (the default whole job, apps/job.h), Lee 2005's (baselines.h), |H| (mean curvature) —
// the share of the human fixation time that is visible in:
//   best:  the view best_views chooses for the map (default options: 500 candidates, refined);
//   axis:  the best of the six axis views (±x, ±y, ±z) by the same visible saliency of the map;
// against the mean over 100 random directions (uniform on the sphere, fixed seed; the same for
// every map) and the best view of the fixation map itself (an upper reference).
// Share = Σ fixation time of the file vertices visible from the view / Σ over all of them; a file
// vertex is visible when some sample of a 512² id buffer shows one of its faces (one of its
// copies' faces at non-manifold spots).
// Speed: the median of N runs (default 5) of best_views with meshsal's map on the first mesh with
// about 20 K vertices (all cores, then one thread).
#include "bench_common.h"
#include "job.h"

#include <meshsal/baselines.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/viewpoint.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using namespace meshsal;
namespace fs = std::filesystem;

namespace {

std::vector<double> read_values(const std::string& path) {
  std::ifstream in(path);
  std::vector<double> v;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    v.push_back(line.find("nan") != std::string::npos ? std::nan("") : std::atof(line.c_str()));
  }
  return v;
}

/// Per mesh vertex: its file vertex.
std::vector<int> file_vertex(const Mesh& mesh) {
  std::vector<int> src(mesh.n_vertices());
  const auto h = props::find(mesh, props::source_vertex);
  for (auto v : mesh.vertices()) src[v.idx()] = h ? mesh.property(*h, v) : v.idx();
  return src;
}

struct Fixation {
  std::vector<double> time;  ///< per file vertex (nan: no value)
  std::vector<int> src;      ///< per mesh vertex: file vertex
  double total = 0;
  /// Share of the fixation time visible from `eye`.
  double share(const Mesh& mesh, const Vec3& eye) const {
    ViewpointOptions o;
    o.resolution = 512;
    const std::vector<std::uint8_t> seen = visible_vertices(mesh, eye, o);
    std::vector<std::uint8_t> file_seen(time.size(), 0);
    for (std::size_t v = 0; v < seen.size(); ++v)
      if (seen[v] && src[v] >= 0 && static_cast<std::size_t>(src[v]) < time.size()) file_seen[src[v]] = 1;
    double s = 0;
    for (std::size_t i = 0; i < time.size(); ++i)
      if (file_seen[i] && std::isfinite(time[i])) s += time[i];
    return total > 0 ? s / total : 0.0;
  }
};

const std::vector<Vec3> kAxes = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0),
                                 Vec3(0, -1, 0), Vec3(0, 0, 1),  Vec3(0, 0, -1)};

Vec3 best_axis(const Mesh& mesh, const std::vector<double>& map) {
  const std::vector<double> s = visible_saliency(mesh, map, kAxes);
  std::size_t arg = 0;
  for (std::size_t k = 1; k < s.size(); ++k)
    if (s[k] > s[arg]) arg = k;
  return kAxes[arg];
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = "../shared/data/gaze", only;
  int runs = 5;
  bool speed_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else if (a == "--speed-only") speed_only = true;
    else dir = a;
  }
  if (!fs::is_directory(fs::path(dir) / "meshes")) {
    std::printf("SKIPPED: %s/meshes is absent (the gaze data of ../shared/data)\n", dir.c_str());
    return 0;
  }
  set_log_level(LogLevel::Warning);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "meshes"))
    if (e.path().extension() == ".obj") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());

  std::vector<Vec3> random_eyes;
  std::mt19937 rng(2026);
  std::normal_distribution<double> normal(0.0, 1.0);
  while (random_eyes.size() < 100) {
    const Vec3 d(normal(rng), normal(rng), normal(rng));
    if (d.norm() > 1e-9) random_eyes.push_back(d / d.norm());
  }

  std::printf("Share of human fixation time visible in one view (%s; 512^2 id buffer)\n\n", dir.c_str());
  std::printf("| mesh | vertices | random (mean of 100) | meshsal: best | meshsal: axis | Lee 2005: best | Lee 2005: axis | |H|: best | |H|: axis | fixation map: best |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<double> sum(8, 0.0);
  int counted = 0;
  std::string speed_mesh;
  for (const std::string& name : names) {
    if (!only.empty() && name != only) continue;
    if (speed_only) {
      if (speed_mesh.empty()) speed_mesh = name;
      continue;
    }
    const std::string fix_path = (fs::path(dir) / "per_vertex" / (name + "_fixation_time.txt")).string();
    if (!fs::exists(fix_path)) continue;
    Mesh mesh;
    read_mesh((fs::path(dir) / "meshes" / (name + ".obj")).string(), mesh);
    Fixation fx;
    fx.time = read_values(fix_path);
    fx.src = file_vertex(mesh);
    for (double t : fx.time)
      if (std::isfinite(t)) fx.total += t;
    // the maps, per mesh vertex
    Mesh job_mesh = mesh;
    cli::JobOptions job;
    cli::run_job(job_mesh, job, job.fusion.resolved());
    const std::vector<double> ours = vertex_map(job_mesh, props::saliency.name);
    const std::vector<double> lee = lee2005_map(mesh);
    std::vector<double> absh = mean_curvature(mesh);
    for (double& h : absh) h = std::abs(h);
    std::vector<double> fixmap(mesh.n_vertices(), 0.0);
    for (std::size_t v = 0; v < fixmap.size(); ++v)
      if (fx.src[v] >= 0 && static_cast<std::size_t>(fx.src[v]) < fx.time.size()) fixmap[v] = fx.time[fx.src[v]];

    double random_mean = 0;
    for (const Vec3& e : random_eyes) random_mean += fx.share(mesh, e);
    random_mean /= random_eyes.size();
    std::vector<double> row = {random_mean};
    for (const std::vector<double>* map : std::vector<const std::vector<double>*>{&ours, &lee, &absh}) {
      const ViewpointResult r = best_views(mesh, *map);
      row.push_back(fx.share(mesh, r.views[0].eye));
      row.push_back(fx.share(mesh, best_axis(mesh, *map)));
    }
    row.push_back(fx.share(mesh, best_views(mesh, fixmap).views[0].eye));
    std::printf("| %s | %zu |", name.c_str(), mesh.n_vertices());
    for (double x : row) std::printf(" %.3f |", x);
    std::printf("\n");
    std::fflush(stdout);
    for (std::size_t k = 0; k < row.size(); ++k) sum[k] += row[k];
    ++counted;
    if (speed_mesh.empty() && mesh.n_vertices() >= 19000 && mesh.n_vertices() <= 21000) speed_mesh = name;
  }
  if (speed_only && only.empty()) speed_mesh = "bunny";
  if (counted > 0) {
    std::printf("| **mean** | |");
    for (double x : sum) std::printf(" **%.3f** |", x / counted);
    std::printf("\n");
  }

  if (speed_mesh.empty()) return 0;
  Mesh mesh;
  read_mesh((fs::path(dir) / "meshes" / (speed_mesh + ".obj")).string(), mesh);
  {
    cli::JobOptions job;
    cli::run_job(mesh, job, job.fusion.resolved());
  }
  const std::vector<double> map = vertex_map(mesh, props::saliency.name);
  const int threads = omp_get_max_threads();
  std::printf("\nSpeed: best_views on %s (%zu vertices, %zu faces), 500 candidates + refinement, "
              "median of %d runs:\n", speed_mesh.c_str(), mesh.n_vertices(), mesh.n_faces(), runs);
  for (int t : {threads, 1}) {
    omp_set_num_threads(t);
    std::vector<double> times;
    std::size_t evaluations = 0;
    std::vector<double> cpu;
    for (int r = 0; r < runs; ++r) {
      const double t0 = bench::now(), c0 = bench::cpu_seconds();
      evaluations = best_views(mesh, map).evaluations;
      times.push_back(bench::now() - t0);
      cpu.push_back(bench::cpu_seconds() - c0);
    }
    std::printf("  %d thread(s): %.3f s wall, %.3f s CPU (%zu views scored; wall of each run:", t,
                bench::median(times), bench::median(cpu), evaluations);
    for (double x : times) std::printf(" %.3f", x);
    std::printf(")\n");
    if (threads == 1) break;
  }
  omp_set_num_threads(threads);
  return 0;
}
