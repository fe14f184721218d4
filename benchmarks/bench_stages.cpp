// bench_stages MESH [--runs N] [--lee-runs L] [--sigma2 S] [--share-spacing D] [--label NAME]: one
// Markdown row with the median wall time of each stage of the whole job (describe, segment,
// saliency, smooth, fusion, total) over N runs on one mesh (describe with --share-spacing D,
// describe.h; default 0), the Lee 2005 baseline's median time over L runs (default N, 0 for none;
// its cost grows with the square of the vertex count at its fixed relative scales), and the peak
// resident memory of this process (getrusage ru_maxrss, so run one mesh per process, as
// benchmarks/report.sh does). Every run reads the file afresh (not timed) and holds only that
// mesh, so the peak is about that of one whole job or one Lee 2005 run, whichever is larger, as
// for `meshsal MESH OUT` (until 2026-12-17 the input stayed in memory beside each run's copy); the
// heap earlier runs leave adds a little (igea Loop x1: 386 MiB over 3 runs, 358 MiB for one).
// bench_pipeline runs a fixed list of meshes in one process (its peak is cumulative); this is the
// per-file form the report's Table 1 and scaling series need.
#include "bench_common.h"
#include "stage_times.h"
#include "hugepages.h"  // apps/: the programs' huge-page setting, so that the figures are theirs

#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

using namespace meshsal;
using bench::median;
using bench::peak_mib;

int main(int argc, char** argv) {
  meshsal::cli::reexec_with_huge_pages(argv);
  std::string path, label;
  int runs = 3, lee_runs = -1;
  SaliencyOptions so;
  DescribeOptions dopt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--lee-runs" && i + 1 < argc) lee_runs = std::max(0, std::atoi(argv[++i]));
    else if (a == "--sigma2" && i + 1 < argc) so.sigma2 = std::atof(argv[++i]);
    else if (a == "--share-spacing" && i + 1 < argc) dopt.share_spacing = std::atof(argv[++i]);
    else if (a == "--label" && i + 1 < argc) label = argv[++i];
    else path = a;
  }
  if (path.empty()) {
    std::fprintf(stderr, "usage: bench_stages MESH [--runs N] [--lee-runs L] [--sigma2 S] [--share-spacing D] [--label NAME]\n");
    return 64;
  }
  if (label.empty()) label = path.substr(path.find_last_of('/') + 1);
  set_log_level(LogLevel::Quiet);
  try {
    std::size_t n_vertices = 0;
    std::vector<double> t[7];
    for (int r = 0; r < runs; ++r) {
      {
        Mesh m;
        read_mesh(path, m);
        n_vertices = m.n_vertices();
        const auto times = bench::stage_times(m, so, dopt);
        for (int k = 0; k < 6; ++k) t[k].push_back(times[k]);
      }
      if (r >= (lee_runs < 0 ? runs : lee_runs)) continue;
      Mesh l;
      read_mesh(path, l);
      Timer s5;
      lee2005(l);
      t[6].push_back(s5.seconds());
    }
    char lee[32] = "-";
    if (!t[6].empty()) std::snprintf(lee, sizeof lee, "%.3f", median(t[6]));
    std::printf("| %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.0f | %s |\n", label.c_str(), n_vertices,
                median(t[0]), median(t[1]), median(t[2]), median(t[3]), median(t[4]), median(t[5]), peak_mib(),
                lee);
  } catch (const std::exception& e) {
    // A failed run is a result of the report: one row saying so (stdout), the reason on stderr.
    std::fprintf(stderr, "bench_stages: %s: %s\n", path.c_str(), e.what());
    std::printf("| %s | | failed: %s | | | | | | %.0f | |\n", label.c_str(), e.what(), peak_mib());
    return 70;
  }
  return 0;
}
