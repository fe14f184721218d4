// The whole job on real meshes: describe → segment → saliency → smooth, in the library and through
// the executables (pipes and the all-in-one `meshsal`), and the stages' refusals of wrong inputs.
#include "helpers.h"

#include <meshsal/describe.h>
#include <meshsal/fusion.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

using namespace meshsal;

namespace {

// The invariance tests run at the default σ² = 0.1. At the paper's literal (2/3)·10⁻²,
// exp(−150·d̂) gives the few patches far from all others absorbed times of 1e20 and more, S_b is
// ~0 except at one patch, there is a single foreground seed, and the map hangs on which patch
// that is (measured on the bird: Pearson −0.98 for the transformed copy, 0.29 across
// resolutions), which is why it is not the default. See docs/saliency.md.
SaliencyOptions wide_sigma() { return SaliencyOptions(); }

std::vector<double> final_map(Mesh& m, const SaliencyOptions& so = {}, bool fused = false) {
  describe(m);
  segment(m);
  saliency(m, so);
  smooth(m);
  if (fused) fuse(m);
  auto h = props::find(m, props::saliency).value();
  std::vector<double> s;
  for (auto v : m.vertices()) s.push_back(m.property(h, v));
  return s;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b, std::size_t n) {
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < n; ++i) ma += a[i], mb += b[i];
  ma /= double(n), mb /= double(n);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i)
    sab += (a[i] - ma) * (b[i] - mb), saa += (a[i] - ma) * (a[i] - ma), sbb += (b[i] - mb) * (b[i] - mb);
  return sab / std::sqrt(saa * sbb);
}

std::vector<double> read_values(const std::string& path) {
  std::ifstream f(path);
  std::vector<double> v;
  double x;
  while (f >> x) v.push_back(x);
  return v;
}

}  // namespace

TEST_CASE("the map of a real mesh is finite, spans [0,1] and is not constant") {
  const std::string path = test::shared_mesh("psb_241_bird.off");
  MESHSAL_REQUIRE_DATA(path);
  Mesh m;
  read_mesh(path, m);
  const std::vector<double> s = final_map(m);
  for (double x : s) REQUIRE(std::isfinite(x));
  CHECK(*std::min_element(s.begin(), s.end()) == 0.0);
  CHECK(*std::max_element(s.begin(), s.end()) == 1.0);
  std::vector<double> sorted = s;
  std::sort(sorted.begin(), sorted.end());
  CHECK(sorted[sorted.size() / 10] < sorted[sorted.size() * 9 / 10]);  // not a two-valued spike
}

TEST_CASE("a rotated, translated, scaled copy gets the same map") {
  const std::string path = test::shared_mesh("psb_241_bird.off");
  MESHSAL_REQUIRE_DATA(path);
  Mesh a;
  read_mesh(path, a);
  Mesh b = test::transformed(a, 11, 3.7, Vec3(10, -4, 2));
  const std::vector<double> sa = final_map(a, wide_sigma()), sb = final_map(b, wide_sigma());
  const double r = pearson(sa, sb, sa.size());
  INFO("per-vertex Pearson " << r);
  CHECK(r >= 0.95);
}

TEST_CASE("the default (fused) map of real meshes does not depend on the file's axes") {
  // rotation, translation and uniform scale; the patches differ slightly between the copies
  // (Ncut and patch growth round differently), which the fusion's smoothing of its patch cues
  // absorbs: measured 0.996 (hand) and 0.999 (bird) with the weights of session 17
  for (const char* name : {"psb_241_bird.off", "psb_181_hand.off"}) {
    const std::string path = test::shared_mesh(name);
    MESHSAL_REQUIRE_DATA(path);
    Mesh a;
    read_mesh(path, a);
    Mesh b = test::transformed(a, 5, 0.37, Vec3(-3, 8, 1));
    const std::vector<double> sa = final_map(a, {}, true), sb = final_map(b, {}, true);
    const double r = pearson(sa, sb, sa.size());
    INFO(name << ": per-vertex Pearson " << r);
    CHECK(r >= 0.99);
  }
}

TEST_CASE("the same shape at two resolutions agrees at the coarse vertices") {
  // One Loop subdivision keeps the coarse vertices first (moved by the Loop mask), 4x the faces.
  // Segments and patches are recomputed at each resolution, so patch borders differ: the bound
  // is on the correlation, not on each value.
  const std::string path = test::shared_mesh("psb_241_bird.off");
  MESHSAL_REQUIRE_DATA(path);
  Mesh coarse;
  read_mesh(path, coarse);
  Mesh fine = coarse;
  OpenMesh::Subdivider::Uniform::LoopT<Mesh, double> loop;
  loop.attach(fine);
  loop(1);
  loop.detach();
  const std::size_t n = coarse.n_vertices();
  const std::vector<double> sc = final_map(coarse, wide_sigma()), sf = final_map(fine, wide_sigma());
  const double r = pearson(sc, sf, n);
  INFO("Pearson at the " << n << " coarse vertices: " << r);
  CHECK(r >= 0.95);  // measured 0.99 on the bird
}

TEST_CASE("piping the four stages gives what meshsal gives, value for value") {
  const std::string path = test::shared_mesh("psb_241_bird.off");
  MESHSAL_REQUIRE_DATA(path);
  const std::string dir = test::temp_dir();
  const std::string piped = dir + "/piped.txt", whole = dir + "/whole.txt";
  const std::string cmd = test::app("meshsal-describe") + " " + path + " - | " + test::app("meshsal-segment") +
                          " - - | " + test::app("meshsal-saliency") + " - - | " + test::app("meshsal-smooth") +
                          " - " + piped;
  REQUIRE(test::run_command(cmd) == 0);
  REQUIRE(test::run_command(test::app("meshsal") + " " + path + " " + whole + " --keep " + dir + "/keep") == 0);
  const std::vector<double> a = read_values(piped), b = read_values(whole);
  REQUIRE(a.size() == b.size());
  REQUIRE(!a.empty());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  CHECK(differ == 0);
  for (const char* stage : {"describe", "segment", "saliency"}) {
    Mesh k;
    CHECK_NOTHROW(read_mesh(dir + "/keep/" + stage + ".om", k));
    CHECK(!run_record(k, stage).empty());
  }
  // the .ply output: a binary PLY with colours and quality
  REQUIRE(test::run_command(test::app("meshsal-smooth") + " " + dir + "/keep/saliency.om " + dir + "/out.ply") == 0);
  std::ifstream ply(dir + "/out.ply", std::ios::binary);
  std::string header((std::istreambuf_iterator<char>(ply)), {});
  CHECK(header.find("property float quality") != std::string::npos);
  CHECK(header.find("property uchar red") != std::string::npos);
}

TEST_CASE("each stage refuses a file from the wrong earlier stage, naming the stage to run first") {
  const std::string mesh = test::bundled_mesh();
  const std::string dir = test::temp_dir();
  REQUIRE(test::run_command(test::app("meshsal-describe") + " " + mesh + " " + dir + "/d.om") == 0);
  struct Case {
    const char* app;
    std::string input;
    const char* first;
  };
  const std::vector<Case> cases = {
      {"meshsal-segment", mesh, "meshsal-describe"},
      {"meshsal-saliency", mesh, "meshsal-describe"},
      {"meshsal-saliency", dir + "/d.om", "meshsal-segment"},
      {"meshsal-smooth", mesh, "meshsal-saliency"},
      {"meshsal-smooth", dir + "/d.om", "meshsal-saliency"},
  };
  for (const Case& c : cases) {
    std::string out;
    const int code = test::run_command(test::app(c.app) + " " + c.input + " " + dir + "/x.om 2>&1", &out);
    INFO(c.app << " " << c.input << ": " << out);
    CHECK(code == 65);
    CHECK(out.find(c.first) != std::string::npos);
  }
  // segment's output lacks the saliency: smooth names saliency
  REQUIRE(test::run_command(test::app("meshsal-segment") + " " + dir + "/d.om " + dir + "/s.om") == 0);
  std::string out;
  CHECK(test::run_command(test::app("meshsal-smooth") + " " + dir + "/s.om " + dir + "/x.txt 2>&1", &out) == 65);
  CHECK(out.find("meshsal-saliency") != std::string::npos);
  // a wrong output extension is a usage error before any work
  CHECK(test::run_command(test::app("meshsal-smooth") + " " + dir + "/s.om " + dir + "/x.png 2>/dev/null") == 64);
}
