// bench_pipeline [DATA_DIR] [--big] [--markov] [--sigma2 S] (--markov: only the Markov table): per-stage and total times of the whole job
// (describe, segment, saliency, smooth, fusion) on the paper's Table 1 meshes and igea, medians of 3 runs
// (1 run for the ≥ 1 M-vertex igea subdivided twice with Sqrt3, only with --big), and the peak
// resident memory of the process (getrusage). Prints a Markdown table, then the saliency stage's
// parts on the vase (3000 patches): the descriptor graph and both Markov passes together
// (background and foreground absorbed times, seed selection included), medians of 9 runs.
#include "bench_common.h"
#include "stage_times.h"
#include "hugepages.h"  // apps/: the programs' huge-page setting, so that the figures are theirs

#include <meshsal/describe.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/markov.h>
#include <meshsal/properties.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace meshsal;
using bench::median;
using bench::peak_mib;

namespace {

void bench_mesh(const std::string& name, const Mesh& input, int runs, const SaliencyOptions& so) {
  std::vector<double> t[6];
  for (int r = 0; r < runs; ++r) {
    Mesh m = input;
    const auto times = bench::stage_times(m, so);
    for (int k = 0; k < 6; ++k) t[k].push_back(times[k]);
  }
  std::printf("| %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.0f |\n", name.c_str(), input.n_vertices(),
              median(t[0]), median(t[1]), median(t[2]), median(t[3]), median(t[4]), median(t[5]), peak_mib());
  std::fflush(stdout);
}

// The saliency stage's parts on a segmented mesh: patch_setup (patch descriptors and seeds, not
// timed), then the graph and the two passes.
void bench_markov(const std::string& name, const Mesh& input, const SaliencyOptions& so, int runs) {
  Mesh m = input;
  describe(m);
  segment(m);
  SaliencyResult setup_result;
  const PatchSetup setup = patch_setup(m, so, setup_result);  // what the stage does first
  const std::vector<double>& z = setup.descriptors;
  const std::vector<int>& seeds = setup.background_seeds;
  const std::size_t n = setup_result.patches, dim = setup.dim;
  // absorbing_passes is what the stage runs after the seeds: the graph and both passes ("graph +
  // both passes"). The graph alone is timed in the form Auto picks for it (packed when at least
  // 1/16 full), and "both passes" is the difference of the two.
  std::vector<double> tg, tall, tm;
  std::size_t fg = 0;
  bool packed = false;
  for (int r = 0; r < runs; ++r) {
    SaliencyResult res;
    Timer t1;
    if (so.solver == MarkovSolver::Auto && n <= static_cast<std::size_t>(kMaxDenseNodes)) {
      const DenseAffinity g = dense_patch_graph(z, dim, so, &res);
      packed = dense_enough(n, res.edges_kept);
    }
    if (!packed) patch_graph(z, dim, so, &res);
    tg.push_back(t1.seconds());
    Timer t2;
    absorbing_passes(z, dim, seeds, so, res);
    tall.push_back(t2.seconds());
    tm.push_back(tall.back() - tg.back());
    fg = res.foreground_seeds;
  }
  std::printf("| %s | %zu | %zu | %zu | %s | %.3f | %.3f | %.3f |\n", name.c_str(), n, seeds.size(), fg,
              packed ? "packed float" : "edge list", median(tg), median(tm), median(tall));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  meshsal::cli::reexec_with_huge_pages(argv);
  std::string data = "../shared/data/meshes";
  bool big = false, markov_only = false;
  SaliencyOptions so;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--big") big = true;
    else if (a == "--markov") markov_only = true;
    else if (a == "--sigma2" && i + 1 < argc) so.sigma2 = std::atof(argv[++i]);
    else data = a;
  }
  set_log_level(LogLevel::Quiet);
  std::printf("sigma2 = %g\n\n| mesh | vertices | describe s | segment s | saliency s | smooth s | fusion s | total s | peak MiB |\n"
              "|---|---|---|---|---|---|---|---|---|\n", so.sigma2);
  for (const char* name : {"psb_241_bird.off", "psb_181_hand.off", "psb_361_vase.off", "psb_1_human.off",
                           "psb_281_armadillo.off", "igea.off"}) {
    if (markov_only) break;
    Mesh m;
    read_mesh(data + "/" + name, m);
    bench_mesh(name, m, 3, so);
  }
  {
    std::printf("\nMarkov passes (medians of 9)\n\n| mesh | patches | background seeds | foreground seeds | graph form | graph s | "
                "both Markov passes s | graph + both passes s |\n|---|---|---|---|---|---|---|---|\n");
    Mesh m;
    read_mesh(data + "/psb_361_vase.off", m);
    bench_markov("psb_361_vase.off", m, so, 9);
  }
  if (big) {
    Mesh m;
    read_mesh(data + "/igea.off", m);
    bench_mesh("igea, Sqrt3 x2", bench::subdivided(m, 2), 1, so);
  }
}
