// The fusion that makes the default map (fusion.h): training closed form, the map as the weighted
// cue sum, the chain kept aside, weights files, refusals.
#include "helpers.h"

#include "../libsaliency/src/kernels.h"
#include "../libsaliency/src/select.h"

#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/fusion.h>
#include <meshsal/geometry.h>
#include <meshsal/io.h>
#include <meshsal/prior.h>
#include <meshsal/properties.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <omp.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <thread>

using namespace meshsal;
using namespace meshsal::test;

namespace {

// The chain's stages on a small mesh, by default a two-part one (counts clamped to what it allows).
Mesh chained_dumbbell(Mesh m = dumbbell(3)) {
  describe(m);
  SegmentOptions so;
  so.segments = 8;
  so.patches = 120;
  segment(m, so);
  saliency(m);
  smooth(m);
  return m;
}

std::vector<double> vertex_values(const Mesh& m, const props::Property<float, props::Entity::Vertex>& p) {
  const auto h = props::require(m, p, "test");
  std::vector<double> v;
  for (auto vh : m.vertices()) v.push_back(m.property(h, vh));
  return v;
}

// `meshes` "meshes" of n vertices each with independent normal cues, and the target t(x, i) of
// each vertex (x: its mesh's cue matrix, i: the vertex).
template <class Target>
void random_cues(unsigned seed, int meshes, std::size_t n, Target target, std::vector<std::vector<double>>& X,
                 std::vector<std::vector<double>>& y) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  for (int m = 0; m < meshes; ++m) {
    std::vector<double> x(n * kFusionCues), t(n);
    for (double& v : x) v = g(rng);
    for (std::size_t i = 0; i < n; ++i) t[i] = target(x, i);
    X.push_back(x), y.push_back(t);
  }
}

std::array<double, kFusionCues> one_hot(int k) {
  std::array<double, kFusionCues> w{};
  w[static_cast<std::size_t>(k)] = 1.0;
  return w;
}

}  // namespace

TEST_CASE("training recovers the weights of a target that is a linear mix of the cues") {
  // three "meshes" of independent normal cues; the target 2 c0 − c3 + 0.5 c8 (+ a constant) is
  // z-scored per mesh by the training, so the weights come back divided by its deviation
  std::vector<std::vector<double>> X, y;
  random_cues(7, 3, 4000, [](const std::vector<double>& x, std::size_t i) {
    return 5.0 + 2.0 * x[i * kFusionCues] - x[i * kFusionCues + 3] + 0.5 * x[i * kFusionCues + 8];
  }, X, y);
  for (auto& t : y) t[17] = std::nan("");  // no value: left out
  const auto w = train_fusion(X, y, 0.0);
  const double scale = w[0] / 2.0;
  CHECK(scale > 0.3);  // ≈ 1/sqrt(5.25), the target's deviation over the unit-variance cues
  CHECK(w[3] == Approx(-scale).margin(0.02));
  CHECK(w[8] == Approx(0.5 * scale).margin(0.02));
  for (int k : {1, 2, 4, 5, 6, 7, 9, 10, 11}) CHECK(std::abs(w[static_cast<std::size_t>(k)]) < 0.02);
  // a ridge shrinks every weight towards 0, never flips it
  const auto r = train_fusion(X, y, 100.0);
  CHECK(std::abs(r[0]) < std::abs(w[0]));
  CHECK(r[0] > 0);
  CHECK(r[3] < 0);
  CHECK_THROWS_AS(train_fusion(X, {y[0]}, 1.0), InputError);
  CHECK_THROWS_AS(train_fusion(X, y, -1.0), OptionError);
}

TEST_CASE("the fused map is the min-max normalised weighted sum of the cues, and keeps the chain") {
  Mesh m = chained_dumbbell();
  const std::vector<double> chain = vertex_values(m, props::saliency);
  const std::vector<double> cues = fusion_cues(m);
  const std::size_t n = m.n_vertices();
  const std::vector<char> active = in_face(m);
  // every cue is z-scored (patch cues after their smoothing: mean 0 up to the smoothing's drift)
  for (int k = 0; k < kFusionCues; ++k) {
    double s = 0;
    for (std::size_t i = 0; i < n; ++i) s += cues[i * kFusionCues + std::size_t(k)];
    INFO("cue " << fusion_cue_names()[std::size_t(k)]);
    CHECK(std::abs(s / double(n)) < 0.5);
  }
  const FusionOptions o;
  std::vector<double> expect(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < kFusionCues; ++k) expect[i] += o.weights[std::size_t(k)] * cues[i * kFusionCues + std::size_t(k)];
  minmax_normalise(expect, active);
  fuse(m, o);
  const std::vector<double> fused = vertex_values(m, props::saliency);
  // fuse smooths the patch cues' weighted sum once, fusion_cues each cue: the same by linearity
  for (std::size_t i = 0; i < n; ++i) REQUIRE(fused[i] == Approx(expect[i]).margin(1e-6));
  CHECK(*std::min_element(fused.begin(), fused.end()) == 0.0);
  CHECK(*std::max_element(fused.begin(), fused.end()) == 1.0);
  CHECK(vertex_values(m, props::saliency_chain) == std::vector<double>(chain.begin(), chain.end()));
  CHECK_THAT(run_record(m, "fusion"), Catch::Contains("\"w_coarse_local_contrast\""));
  // fusing again (other weights) starts from the kept chain map, not from the fused one: the
  // chain's weight alone gives the chain's map back, min-max normalised
  FusionOptions only_chain;
  only_chain.weights = one_hot(2);
  fuse(m, only_chain);
  std::vector<double> c = chain;
  minmax_normalise(c, active);
  const std::vector<double> again = vertex_values(m, props::saliency);
  for (std::size_t i = 0; i < n; ++i) REQUIRE(again[i] == Approx(c[i]).margin(1e-6));
  // a new smooth run drops the fusion's record and the kept chain
  smooth(m);
  CHECK(run_record(m, "fusion").empty());
  CHECK_FALSE(props::find(m, props::saliency_chain).has_value());
}

TEST_CASE("the coarse descriptors at a sample: sampled rows exact, the rest from a nearby sample") {
  Mesh m = chained_dumbbell();
  const std::size_t n = m.n_vertices();
  // describe's selection: the flagged rows are those of the full computation, the others 0
  DescribeOptions d;
  d.radius = 0.06;
  std::vector<unsigned char> only(n, 0);
  for (std::size_t i = 0; i < n; i += 7) only[i] = 1;
  const auto full = zernike_descriptors(m, d), part = zernike_descriptors(m, d, nullptr, &only);
  const std::size_t dim = full.size() / n;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < dim; ++k) REQUIRE(part[i * dim + k] == (only[i] ? full[i * dim + k] : 0.0f));
  // the compact form: the flagged rows only, in vertex order
  const auto compact = zernike_descriptors_of(m, d, only);
  std::size_t r = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (only[i]) {
      for (std::size_t k = 0; k < dim; ++k) REQUIRE(compact[r * dim + k] == full[i * dim + k]);
      ++r;
    }
  CHECK(compact.size() == r * dim);
  CHECK_THROWS_AS(zernike_descriptors_of(m, d, std::vector<unsigned char>(n + 1, 1)), OptionError);
  // the fusion's sample: every k-th vertex, k = ceil(n / coarse_samples)
  FusionOptions all, sampled;
  sampled.coarse_max_vertices = 10;
  sampled.coarse_samples = n / 5;
  FusionResult ra, rs;
  const auto ca = fusion_cues(m, all, &ra), cs = fusion_cues(m, sampled, &rs);
  const std::size_t stride = (n + sampled.coarse_samples - 1) / sampled.coarse_samples;
  CHECK(ra.coarse_samples == n);
  CHECK(rs.coarse_samples == (n + stride - 1) / stride);
  // the per-vertex coarse distance (cue 8) from the nearest sample follows the full one (this
  // small mesh, one vertex in 6 sampled: measured 0.89)
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = ca[i * kFusionCues + 8], b = cs[i * kFusionCues + 8];
    sab += a * b, saa += a * a, sbb += b * b;
  }
  CHECK(sab / std::sqrt(saa * sbb) > 0.8);
  // coarse sharing (describe.h's share_spacing at the coarse radius): fewer descriptors, cue 8
  // still follows the full one, and the option is in the run record
  FusionOptions shared;
  shared.coarse_share_spacing = 4;
  FusionResult rh;
  const auto ch = fusion_cues(m, shared, &rh);
  INFO("coarse descriptors shared: " << rh.coarse_samples << " of " << n);
  CHECK(rh.coarse_samples < n / 2);
  CHECK(rh.coarse_samples > 0);
  sab = saa = sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = ca[i * kFusionCues + 8], b = ch[i * kFusionCues + 8];
    sab += a * b, saa += a * a, sbb += b * b;
  }
  CHECK(sab / std::sqrt(saa * sbb) > 0.8);
  fuse(m, shared);
  CHECK_THAT(run_record(m, "fusion"), Catch::Contains("\"coarse_share_spacing\":4"));
}

TEST_CASE("the geometric cues made ahead, beside another thread's work, give fuse()'s bits") {
  const Mesh base = dumbbell(3);
  FusionOptions o;
  o.coarse_max_vertices = 200;  // the sampled coarse descriptors, shared along the edges
  o.coarse_samples = 40;
  Mesh a = chained_dumbbell(base);
  Mesh b = a;
  const FusionGeometry ahead(base, o);  // from the bare mesh, before any stage
  fuse(a, o);
  fuse(b, o, ahead);
  CHECK(vertex_values(a, props::saliency) == vertex_values(b, props::saliency));
  CHECK(run_record(a, "fusion") == run_record(b, "fusion"));
  // other weights: the same geometric cues serve
  FusionOptions w = o;
  w.weights = one_hot(13);
  Mesh c = chained_dumbbell(base), d = c;
  fuse(c, w);
  fuse(d, w, ahead);
  CHECK(vertex_values(c, props::saliency) == vertex_values(d, props::saliency));
  // made while another thread reads the same mesh (as the job's Ncut does)
  Mesh e = chained_dumbbell(base), f = e;
  std::vector<double> read_meanwhile;
  std::thread reader([&] { read_meanwhile = mean_curvature(f); });
  const FusionGeometry beside(f, o);
  reader.join();
  fuse(e, o);
  fuse(f, o, beside);
  CHECK(vertex_values(e, props::saliency) == vertex_values(f, props::saliency));
  CHECK(read_meanwhile == mean_curvature(base));
  // other radii or sample counts, another mesh, bad options
  FusionOptions r = o;
  r.coarse_radius *= 2;
  CHECK_THROWS_AS(fuse(e, r, ahead), OptionError);
  r = o;
  r.coarse_samples += 1;
  CHECK_THROWS_AS(fuse(e, r, ahead), OptionError);
  Mesh other = chained_dumbbell(dumbbell(2));
  CHECK_THROWS_AS(fuse(other, o, ahead), InputError);
  r = o;
  r.protrusion_radius = 0;
  CHECK_THROWS_AS(FusionGeometry(base, r), OptionError);
  Mesh bare = base;
  CHECK_THROWS_AS(fuse(bare, o, ahead), MissingPropertyError);
  FusionGeometry taken(base, o), moved = std::move(taken);
  CHECK_THROWS_AS(fuse(e, o, taken), std::logic_error);  // NOLINT(bugprone-use-after-move): what is tested
}

TEST_CASE("fusion refuses what it cannot use") {
  Mesh bare = dumbbell(2);
  CHECK_THROWS_AS(fuse(bare), MissingPropertyError);
  Mesh m = chained_dumbbell();
  FusionOptions bad;
  bad.weights[4] = std::nan("");
  CHECK_THROWS_AS(fuse(m, bad), OptionError);
  bad = FusionOptions();
  bad.coarse_radius = 0;
  CHECK_THROWS_AS(fuse(m, bad), OptionError);
  bad = FusionOptions();
  bad.coarse_share_spacing = -1;
  CHECK_THROWS_AS(fuse(m, bad), OptionError);
  height_prior(m, {0.5, UpAxis::PosY});
  CHECK_THROWS_AS(fuse(m), InputError);  // the map already has the prior mixed in
}

TEST_CASE("weights files: a round trip, and one-line refusals") {
  const std::string path = temp_dir() + "/weights.txt";
  std::array<double, kFusionCues> w{};
  for (int k = 0; k < kFusionCues; ++k) w[std::size_t(k)] = 0.125 * (k - 5);
  write_fusion_weights(w, path);
  CHECK(read_fusion_weights(path) == w);
  CHECK(read_fusion_weights(path) != default_fusion_weights());
  write_text(path, "curvature 1\n");
  CHECK_THROWS_WITH(read_fusion_weights(path), Catch::Contains("no weight for cue 'log_curvature'"));
  {  // a file from before spread_curvature and the protrusions (the last three cues) names the
     // first twelve: those three get 0
    std::string old;
    for (int k = 0; k < 12; ++k) old += std::string(fusion_cue_names()[std::size_t(k)]) + " 0.5\n";
    write_text(path, old);
    const auto r = read_fusion_weights(path);
    CHECK(r[0] == 0.5);
    CHECK(r[11] == 0.5);
    for (int k = 12; k < kFusionCues; ++k) CHECK(r[std::size_t(k)] == 0.0);
  }
  write_text(path, "curvature 1\ncurvature 2\n");
  CHECK_THROWS_WITH(read_fusion_weights(path), Catch::Contains("given twice"));
  write_text(path, "height 1\n");
  CHECK_THROWS_WITH(read_fusion_weights(path), Catch::Contains("unknown cue 'height'"));
  write_text(path, "curvature one\n");
  CHECK_THROWS_WITH(read_fusion_weights(path), Catch::Contains("line 1"));
  CHECK_THROWS_AS(read_fusion_weights(temp_dir() + "/absent.txt"), IOError);
}

TEST_CASE("the fused map has the same bits for any thread count, and a component without a sample") {
  // the dumbbell and a small far copy of it whose vertices (after the dumbbell's) hold no sample:
  // the copy computes its own coarse descriptors
  Mesh m = dumbbell(3);
  const std::size_t n0 = m.n_vertices();
  const Mesh far = transformed(dumbbell(1), 3u, 0.2, Vec3(40, 0, 0));
  for (auto v : far.vertices()) m.add_vertex(far.point(v));
  for (auto f : far.faces()) {
    std::vector<Mesh::VertexHandle> c;
    for (auto v : far.fv_range(f)) c.push_back(Mesh::VertexHandle(int(n0) + v.idx()));
    m.add_face(c);
  }
  m = chained_dumbbell(m);
  // a sample size whose every-k-th vertices all fall on the dumbbell
  const std::size_t n = m.n_vertices();
  FusionOptions o;
  o.coarse_max_vertices = 10;
  std::size_t stride = 0;
  for (std::size_t samples = 4; samples < 40 && !stride; ++samples) {
    const std::size_t k = (n + samples - 1) / samples;
    bool hit = false;
    for (std::size_t i = n0; i < n; ++i) hit = hit || i % k == 0;
    if (!hit) stride = k, o.coarse_samples = samples;
  }
  REQUIRE(stride > 0);
  omp_set_num_threads(1);
  FusionResult r1;
  const auto c1 = fusion_cues(m, o, &r1);
  omp_set_num_threads(2);
  FusionResult r2;
  const auto c2 = fusion_cues(m, o, &r2);
  CHECK(c1 == c2);
  CHECK(r1.coarse_samples == (n + stride - 1) / stride + (n - n0));  // the far copy's own
  for (double x : c1) REQUIRE(std::isfinite(x));
}

TEST_CASE("curvature_spread: the kurtosis of |H| in closed form, and cue 12 is cue 0 scaled by it") {
  // a two-point |H| (1 on a share p of the area, 0 elsewhere) has kurtosis 1 / (p (1 − p)) − 3
  const std::size_t n = 1000;
  std::vector<double> h(n, 0.0), area(n, 1.0);
  std::vector<char> active(n, 1);
  for (std::size_t i = 0; i < 100; ++i) h[i] = 1.0;
  auto expect = [](double p) {
    const double k = 1.0 / (p * (1.0 - p)) - 3.0;
    return 1.0 / (1.0 + (k / 10.0) * (k / 10.0));
  };
  CHECK(curvature_spread(h, area, active) == Approx(expect(0.1)).epsilon(1e-12));
  for (std::size_t i = 0; i < 100; ++i) area[i] = 2.0;  // area-weighted: p = 0.2 / 1.1
  CHECK(curvature_spread(h, area, active) == Approx(expect(0.2 / 1.1)).epsilon(1e-12));
  // inactive vertices do not count; scale does not matter
  std::vector<double> h3 = h;
  for (double& x : h3) x *= 1e3;
  h3.push_back(1e9), area.push_back(5.0), active.push_back(0);
  CHECK(curvature_spread(h3, area, active) == Approx(expect(0.2 / 1.1)).epsilon(1e-12));
  // curvature in a few spots: kurtosis ~ 1/p, so the spread goes to 0
  std::vector<double> spot(n, 0.0);
  spot[0] = 1.0;
  area.assign(n, 1.0), active.assign(n, 1);
  CHECK(curvature_spread(spot, area, active) < 1e-3);
  CHECK(curvature_spread(std::vector<double>(n, 0.25), area, active) == 0.0);  // constant
  CHECK_THROWS_AS(curvature_spread(spot, std::vector<double>(3, 1.0), active), InputError);

  Mesh m = chained_dumbbell();
  const std::vector<double> cues = fusion_cues(m);
  double ratio = std::nan(""), largest = 0;
  for (std::size_t i = 0; i < m.n_vertices(); ++i) {
    const double c0 = cues[i * kFusionCues], c12 = cues[i * kFusionCues + 12];
    largest = std::max(largest, std::abs(c0));
    if (std::abs(c0) > 0.5) {
      if (std::isnan(ratio)) ratio = c12 / c0;
      CHECK(c12 / c0 == Approx(ratio).epsilon(1e-12));  // one factor for the whole mesh
    }
  }
  CHECK(largest > 0.5);
  CHECK(ratio > 0.0);
  CHECK(ratio < 1.0);
  CHECK(default_fusion_weights()[12] == 0.0);  // the built-in map does not use it
}

TEST_CASE("training can hold cues at 0: the others are fitted as without those columns") {
  std::vector<std::vector<double>> X, y;
  random_cues(11, 2, 3000, [](const std::vector<double>& x, std::size_t i) {
    return x[i * kFusionCues] + x[i * kFusionCues + 12];
  }, X, y);
  const auto all = train_fusion(X, y, 1.0);
  CHECK(all[12] == Approx(all[0]).epsilon(0.05));
  const auto held = train_fusion(X, y, 1.0, {"spread_curvature"});
  CHECK(held[12] == 0.0);
  // the same fit as on cue matrices whose column 12 is zero
  std::vector<std::vector<double>> Z = X;
  for (auto& z : Z)
    for (std::size_t i = 12; i < z.size(); i += kFusionCues) z[i] = 0.0;
  const auto zeroed = train_fusion(Z, y, 1.0);
  for (int k = 0; k < 12; ++k) CHECK(held[std::size_t(k)] == Approx(zeroed[std::size_t(k)]).margin(1e-12));
  CHECK_THROWS_AS(train_fusion(X, y, 1.0, {"height"}), OptionError);
}

TEST_CASE("kth_smallest gives the order statistic of nth_element bit for bit") {
  std::mt19937_64 rng(18);
  std::vector<std::vector<double>> cases;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> v(200000);
  for (double& x : v) x = unit(rng);
  cases.push_back(v);  // spread over a few binades
  for (double& x : v) x = 1.0 + 1e-9 * unit(rng);
  cases.push_back(v);  // one binade, the top 32 bits nearly all equal
  for (double& x : v) x = std::floor(8 * unit(rng)) * 0.25;
  cases.push_back(v);  // heavy ties, zeros among them
  for (double& x : v) x = std::ldexp(unit(rng) - 0.5, static_cast<int>(unit(rng) * 200) - 100);
  cases.push_back(v);  // both signs, 200 binades
  cases.push_back(std::vector<double>(1000, 3.5));  // constant: everything stays a candidate
  cases.push_back({7.0});
  cases.push_back({2.0, -1.0});
  cases.push_back({0.0, 5.0, -0.0, 1e-310, std::numeric_limits<double>::infinity(), -2.0});
  for (const std::vector<double>& c : cases)
    for (std::size_t k : {std::size_t(0), c.size() / 3, c.size() / 2, c.size() - 1}) {
      std::vector<double> sorted = c;
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
      const double want = sorted[k], got = detail::kth_smallest(c, k);
      INFO(c.size() << " values, k = " << k);
      CHECK(got == want);  // a zero may come back as either sign, as from nth_element
      if (want != 0.0) CHECK(std::signbit(got) == std::signbit(want));
    }
}

TEST_CASE("product_abt gives the bits of Eigen's product") {
  std::mt19937_64 rng(25);
  std::normal_distribution<double> normal;
  // (rows of Z, rows taken as A, as B, depth): the fusion's tiles and sampled rows, and odd sizes
  for (auto [n, m, p, d] : std::vector<std::array<int, 4>>{
           {3000, 128, 128, 25}, {3000, 56, 128, 25}, {3000, 3000, 64, 25}, {37, 37, 5, 25},
           {9, 9, 9, 3}, {1, 1, 1, 1}, {20, 13, 7, 40}}) {
    Eigen::MatrixXd Z(n, d);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < d; ++k) Z(i, k) = normal(rng);
    const int a0 = (n - m) / 2, b0 = n - p;
    const Eigen::MatrixXd want = Z.middleRows(a0, m) * Z.middleRows(b0, p).transpose();
    Eigen::MatrixXd got(m, p);
    detail::product_abt(Z.data() + a0, n, m, Z.data() + b0, 1, n, p, d, got.data());
    INFO(m << " x " << p << ", depth " << d);
    CHECK(std::memcmp(want.data(), got.data(), sizeof(double) * static_cast<std::size_t>(m) * p) == 0);
  }
}


namespace {

Mesh with_flipped_faces(const Mesh& m) {
  Mesh out;
  for (auto v : m.vertices()) out.add_vertex(m.point(v));
  for (auto f : m.faces()) {
    std::vector<Mesh::VertexHandle> fv;
    for (auto v : m.fv_range(f)) fv.push_back(Mesh::VertexHandle(v.idx()));
    std::reverse(fv.begin(), fv.end());
    out.add_face(fv);
  }
  return out;
}

double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

}  // namespace

TEST_CASE("protrusion: r / 4ρ on a sphere, whichever way its faces are wound, and 0 on a plane") {
  const double rho = 2.0, r = 0.6;  // r ≤ ρ√2: the whole cap faces the same way
  const Mesh sphere = icosphere(5, rho);  // 10 242 vertices
  const std::vector<double> p = protrusion(sphere, r);
  for (double x : p) CHECK(x == Approx(r / (4 * rho)).epsilon(0.03));
  CHECK(orientation_sign(sphere) == 1.0);
  // faces wound inwards: the normals point in, and the sign turns them out again
  const Mesh inward = with_flipped_faces(sphere);
  CHECK(orientation_sign(inward) == -1.0);
  CHECK(max_abs_difference(protrusion(inward, r), p) < 1e-12);
  // a plane: every centroid lies in it
  const Mesh plane = plane_grid(30);
  CHECK(orientation_sign(plane) == 1.0);
  for (double x : protrusion(plane, 0.1)) CHECK(std::abs(x) < 1e-12);
  CHECK_THROWS_AS(protrusion(plane, 0.0), OptionError);
  CHECK_THROWS_AS(protrusion(plane, std::nan("")), OptionError);
}

TEST_CASE("protrusion: > 0 on a bump, < 0 in a dimple, and an open sheet keeps its winding") {
  for (double height : {0.1, -0.1}) {
    Mesh m = plane_grid(40);  // [0, 1]², the bump at its centre
    for (auto v : m.vertices()) {
      auto q = m.point(v);
      const double d2 = (q[0] - 0.5) * (q[0] - 0.5) + (q[1] - 0.5) * (q[1] - 0.5);
      q[2] = height * std::exp(-d2 / (0.1 * 0.1));
      m.set_point(v, q);
    }
    CHECK(orientation_sign(m) == 1.0);
    const std::vector<double> p = protrusion(m, 0.08);
    std::size_t centre = 0;  // the vertex nearest (0.5, 0.5)
    double best = 1e9;
    for (auto v : m.vertices()) {
      const auto q = m.point(v);
      const double d = std::hypot(q[0] - 0.5, q[1] - 0.5);
      if (d < best) best = d, centre = static_cast<std::size_t>(v.idx());
    }
    if (height > 0) CHECK(p[centre] > 0.05);
    else CHECK(p[centre] < -0.05);
    // the winding flipped turns the normals, and the sheet is taken as it is: the sign flips
    const std::vector<double> q = protrusion(with_flipped_faces(m), 0.08);
    CHECK(q[centre] == Approx(-p[centre]).epsilon(1e-9));
  }
}

TEST_CASE("protrusion: invariant to a rigid motion and scale, and to the mirror image of a closed mesh") {
  const Mesh m = dumbbell(3);
  const double r = 0.05 * mesh_scale(m);
  const std::vector<double> p = protrusion(m, r);
  const Mesh t = transformed(m, 7, 3.5, Vec3(10, -4, 2));
  CHECK(max_abs_difference(protrusion(t, 3.5 * r), p) < 1e-9);
  Mesh mirror = m;  // x -> −x: the winding now points in
  for (auto v : mirror.vertices()) {
    auto q = mirror.point(v);
    q[0] = -q[0];
    mirror.set_point(v, q);
  }
  CHECK(orientation_sign(mirror) == -1.0);
  CHECK(max_abs_difference(protrusion(mirror, r), p) < 1e-9);
}

TEST_CASE("protrusion: the vertices asked only, fewer points nearly the same, the same bits on one thread") {
  const Mesh m = icosphere(4, 1.0);  // 2 562 vertices
  const std::size_t n = m.n_vertices();
  const std::vector<double> all = protrusion(m, 0.4);
  std::vector<unsigned char> only(n, 0);
  for (std::size_t i = 0; i < n; i += 7) only[i] = 1;
  const std::vector<double> some = protrusion(m, 0.4, &only);
  for (std::size_t i = 0; i < n; ++i) CHECK(some[i] == (only[i] ? all[i] : 0.0));
  // every second vertex as a point (by index: not evenly spread on a subdivided sphere): the
  // centroids move little against the value, 0.4 / 4 = 0.1
  const std::vector<double> half = protrusion(m, 0.4, nullptr, n / 2);
  double mean_difference = 0;
  for (std::size_t i = 0; i < n; ++i) mean_difference += std::abs(half[i] - all[i]) / double(n);
  CHECK(mean_difference < 0.005);
  CHECK(max_abs_difference(half, all) < 0.02);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const std::vector<double> one = protrusion(m, 0.4);
  omp_set_num_threads(threads);
  CHECK(std::memcmp(one.data(), all.data(), n * sizeof(double)) == 0);
  // an isolated vertex gets 0 and is no point
  Mesh iso = m;
  iso.add_vertex(Vec3(0, 0, 0.99));
  const std::vector<double> pi = protrusion(iso, 0.4);
  CHECK(pi.back() == 0.0);
  REQUIRE(pi.size() == n + 1);
  CHECK(max_abs_difference(std::vector<double>(pi.begin(), pi.end() - 1), all) == 0.0);
}

TEST_CASE("protrusion: its definition summed over every pair of vertices, at three radii") {
  // the grid of cells and the four-at-a-time sums must find the same neighbours as a plain
  // double loop (runs of any length, vertices on cell borders); only the sums' order differs
  Mesh m;
  read_mesh(bundled_mesh(), m);
  const std::size_t n = m.n_vertices();
  const std::vector<char> active = in_face(m);
  const std::vector<Vec3> normal = vertex_normals(m);
  std::vector<double> area(n, 0.0);
  for (auto f : m.faces())
    for (auto v : m.fv_range(f)) area[static_cast<std::size_t>(v.idx())] += face_area_normal(m, f).norm() / 6.0;
  const double sign = orientation_sign(m);
  std::vector<Vec3> pt(n);
  for (std::size_t i = 0; i < n; ++i) pt[i] = m.point(Mesh::VertexHandle(static_cast<int>(i)));
  for (double fraction : {0.015, 0.06, 0.12}) {
    const double r = fraction * mesh_scale(m);
    const std::vector<double> p = protrusion(m, r, nullptr, 0);
    double worst = 0, largest = 0;
    std::size_t nonzero = 0, checked = 0;
    for (std::size_t i = 0; i < n; i += 7, ++checked) {  // every 7th vertex: quick under ASan too
      double expected = 0;
      if (active[i] && normal[i].sqrnorm() > 0) {
        const Vec3& pi = pt[i];
        double a = 0;
        Vec3 c(0, 0, 0);
        for (std::size_t j = 0; j < n; ++j) {
          const Vec3 d = pt[j] - pi;
          if (!active[j] || !(area[j] > 0) || d.sqrnorm() > r * r || OpenMesh::dot(normal[j], normal[i]) <= 0) continue;
          a += area[j], c += area[j] * d;
        }
        if (a > 0) expected = -sign * OpenMesh::dot(normal[i], c) / (a * r);
      }
      worst = std::max(worst, std::abs(p[i] - expected));
      largest = std::max(largest, std::abs(expected));
      nonzero += expected != 0;
    }
    CHECK(nonzero > checked * 3 / 4);
    CHECK(largest > 0.05);
    CHECK(worst < 1e-12);
  }
}

TEST_CASE("training: a cue's own ridge shrinks its weight only") {
  std::vector<std::vector<double>> X, y;
  random_cues(5, 3, 3000, [](const std::vector<double>& x, std::size_t i) {
    return x[i * kFusionCues] + x[i * kFusionCues + 13];
  }, X, y);
  const auto free = train_fusion(X, y, 1.0);
  CHECK(free[13] == Approx(free[0]).epsilon(0.05));
  CHECK(train_fusion(X, y, 1.0, {}, {{"protrusion", 0.0}}) == free);
  const auto shrunk = train_fusion(X, y, 1.0, {}, {{"protrusion", 30.0}});
  // independent cues: the weight is the free one scaled by (d + 1) / (d + 1 + 30), d ≈ 3 meshes
  CHECK(shrunk[13] == Approx(free[13] * 4.0 / 34.0).epsilon(0.05));
  CHECK(shrunk[0] == Approx(free[0]).epsilon(0.01));
  CHECK_THROWS_AS(train_fusion(X, y, 1.0, {}, {{"height", 1.0}}), OptionError);
  CHECK_THROWS_AS(train_fusion(X, y, 1.0, {}, {{"protrusion", -1.0}}), OptionError);
}
