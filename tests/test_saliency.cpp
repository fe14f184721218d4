// Tests of the saliency stage: the absorbing-chain solver against closed forms and a dense solve,
// the unreachable-component rule, seeds, and the stage's contract on procedural meshes.
#include "helpers.h"

#include <meshsal/error.h>
#include <meshsal/markov.h>
#include <meshsal/properties.h>
#include <meshsal/saliency.h>

#include <Eigen/Dense>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

using namespace meshsal;

namespace {

// Path 0 – 1 – 2 with self-loops 1, W_01 = a, W_12 = b, node 0 absorbing (A = W[:, {0}]).
// Row sums W·1 = (1+a, 1+a+b, 1+b), A·1 = (1, a, 0), so D = diag(2+a, 1+2a+b, 1+b) and
// (D − W)·y = D·1 reads
//   (1+a)·y0 − a·y1           = 2 + a
//   −a·y0 + (2a+b)·y1 − b·y2  = 1 + 2a + b
//            −b·y1 + b·y2     = 1 + b
// The last row gives y2 = y1 + (1+b)/b; in the middle row −a·y0 + 2a·y1 = 2 + 2a + 2b, so
// y1 = y0/2 + (1+a+b)/a; the first row then gives (1 + a/2)·y0 = 3 + 2a + b.
// For a = b = 1: y = (4, 5, 7). Check by first-step analysis on P = D⁻¹[W A]:
//   y0 = 1 + (y0 + y1)/3 = 1 + 9/3 = 4, y1 = 1 + (y0 + y1 + y2)/4 = 1 + 16/4 = 5, y2 = 1 + (y1 + y2)/2 = 7.
std::array<double, 3> path_closed_form(double a, double b) {
  const double y0 = (3 + 2 * a + b) / (1 + a / 2);
  const double y1 = y0 / 2 + (1 + a + b) / a;
  const double y2 = y1 + (1 + b) / b;
  return {y0, y1, y2};
}

AffinityGraph path_graph(double a, double b) {
  AffinityGraph g;
  g.self_loop = {1, 1, 1};
  g.edges = {{0, 1, a}, {1, 2, b}};
  return g;
}

// n descriptors along a curve in 25-dimensional space (plus noise): a connected descriptor graph
// after weights below 1e-16 are dropped, as on real meshes.
std::vector<double> curve_descriptors(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<double> z(static_cast<std::size_t>(n) * 25);
  for (int i = 0; i < n; ++i) {
    const double t = u(rng);
    for (int k = 0; k < 25; ++k) z[i * 25 + k] = std::sin(t * (k + 1) * 0.7) + noise(rng);
  }
  return z;
}

// The paper's formulas with dense matrices: D = diag(W·1 + A·1), system D − W, right side D·1.
Eigen::MatrixXd dense_W(const AffinityGraph& g) {
  const int n = g.size();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) W(i, i) = g.self_loop[i];
  for (const auto& e : g.edges) W(e.i, e.j) = W(e.j, e.i) = e.weight;
  return W;
}
Eigen::VectorXd dense_rhs(const AffinityGraph& g, const std::vector<int>& seeds) {
  const Eigen::MatrixXd W = dense_W(g);
  Eigen::MatrixXd A(W.rows(), static_cast<Eigen::Index>(seeds.size()));
  for (std::size_t k = 0; k < seeds.size(); ++k) A.col(static_cast<Eigen::Index>(k)) = W.col(seeds[k]);
  return W.rowwise().sum() + A.rowwise().sum();
}
Eigen::MatrixXd dense_system(const AffinityGraph& g, const std::vector<int>& seeds) {
  return Eigen::MatrixXd(dense_rhs(g, seeds).asDiagonal()) - dense_W(g);
}
Eigen::VectorXd dense_absorbed_time(const AffinityGraph& g, const std::vector<int>& seeds) {
  return dense_system(g, seeds).llt().solve(dense_rhs(g, seeds));
}
// The same in extended precision (64-bit mantissa), the reference both double solves are judged by.
Eigen::VectorXd extended_absorbed_time(const AffinityGraph& g, const std::vector<int>& seeds) {
  using MatrixL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  using VectorL = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
  const int n = g.size();
  MatrixL W = MatrixL::Zero(n, n);
  for (int i = 0; i < n; ++i) W(i, i) = g.self_loop[i];
  for (const auto& e : g.edges) W(e.i, e.j) = W(e.j, e.i) = e.weight;
  VectorL d = W.rowwise().sum();
  for (int s : seeds) d += W.col(s);
  const MatrixL M = MatrixL(d.asDiagonal()) - W;
  return M.llt().solve(d).cast<double>();
}


// A plane grid whose vertices carry a procedural partition: segments are blocks of seg×seg
// cells, patches blocks of patch×patch cells (patch divides seg), and every vertex the descriptor
// `z(patch)` (length 25).
Mesh partitioned_grid(int n, int seg, int patch, const std::function<std::vector<float>(int)>& z) {
  Mesh m = test::plane_grid(n);
  auto hz = props::get_or_add(m, props::zernike);
  auto hs = props::get_or_add(m, props::segment);
  auto hp = props::get_or_add(m, props::patch);
  const int patches_per_row = (n + patch) / patch;
  const int segments_per_row = (n + seg) / seg;
  for (auto v : m.vertices()) {
    const int i = v.idx() % (n + 1), j = v.idx() / (n + 1);
    const int p = (j / patch) * patches_per_row + i / patch;
    m.property(hp, v) = p;
    m.property(hs, v) = (j / seg) * segments_per_row + i / seg;
    m.property(hz, v) = z(p);
  }
  return m;
}

}  // namespace

TEST_CASE("absorbed time of a three-node path matches the closed form") {
  for (auto [a, b] : {std::pair{1.0, 1.0}, std::pair{0.5, 0.25}, std::pair{1e-3, 0.9}}) {
    const auto expected = path_closed_form(a, b);
    for (auto solver : {MarkovSolver::Auto, MarkovSolver::Cholesky, MarkovSolver::Dense,
                        MarkovSolver::ConjugateGradient}) {
      const std::vector<double> y = absorbed_time(path_graph(a, b), {0}, solver);
      for (int i = 0; i < 3; ++i) CHECK(y[i] == Approx(expected[i]).epsilon(1e-12));
    }
  }
  const std::vector<double> y = absorbed_time(path_graph(1, 1), {0});
  CHECK(y[0] == Approx(4.0).epsilon(1e-14));
  CHECK(y[1] == Approx(5.0).epsilon(1e-14));
  CHECK(y[2] == Approx(7.0).epsilon(1e-14));
}

TEST_CASE("an isolated absorbing node has absorbed time 2, repeated seeds count once") {
  // W = [1], A = [1]: D = 2, (D − W)·y = 2 → y = 2 (it stays with probability 1/2 per step).
  AffinityGraph g;
  g.self_loop = {1};
  CHECK(absorbed_time(g, {0})[0] == Approx(2.0));
  CHECK(absorbed_time(g, {0, 0})[0] == Approx(2.0));
}

TEST_CASE("absorbed times are at least 1 and smallest at the seeds") {
  // Seeds as the paper picks them: a group of mutually similar patches (here the 20 nearest to
  // patch 0 in descriptor space). Every absorbed time is >= 1 (y = Σ_k Q^k·1 ≥ 1), and the seeds,
  // one step from their duplicates, are absorbed first.
  const int n = 300;
  const std::vector<double> z = curve_descriptors(n, 1);
  std::vector<std::pair<double, int>> by_distance;
  for (int i = 0; i < n; ++i) {
    double d = 0;
    for (int k = 0; k < 25; ++k) d += (z[i * 25 + k] - z[k]) * (z[i * 25 + k] - z[k]);
    by_distance.emplace_back(d, i);
  }
  std::sort(by_distance.begin(), by_distance.end());
  std::vector<int> seeds;
  for (int k = 0; k < 20; ++k) seeds.push_back(by_distance[k].second);
  const AffinityGraph g = patch_graph(z, 25, SaliencyOptions{});
  AbsorbedTimeReport rep;
  const std::vector<double> y = absorbed_time(g, seeds, MarkovSolver::Cholesky, &rep);
  REQUIRE(rep.unreachable == 0);
  double seed_max = 0, other_min = 1e300;
  for (int i = 0; i < n; ++i) {
    CHECK(y[i] >= 1.0);
    if (std::find(seeds.begin(), seeds.end(), i) != seeds.end()) seed_max = std::max(seed_max, y[i]);
    else other_min = std::min(other_min, y[i]);
  }
  CHECK(seed_max < other_min);
}

TEST_CASE("dropping weights below 1e-16 gives the dense solution to double precision") {
  // A blob of descriptors (a 2-D Gaussian mapped into 25-D), seeds a group at its edge. Patches
  // in the blob's tail are joined to the rest by tiny weights only, so their absorbed times are
  // huge (here up to ~1e8) and the system's condition number as large: no double-precision solve,
  // dense or sparse, is more accurate than ~condition · 1e-16 there. So both are judged against an
  // extended-precision dense solve of the full system (every weight within 2/3 kept), and the
  // sparse one must be as accurate as the dense double one (up to a factor 4), i.e. dropping the
  // weights costs nothing beyond rounding.
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  const int n = 400;
  std::vector<double> basis(50), z(static_cast<std::size_t>(n) * 25);
  for (double& b : basis) b = g(rng);
  for (int i = 0; i < n; ++i) {
    const double u = g(rng), v = g(rng);
    for (int k = 0; k < 25; ++k) z[i * 25 + k] = u * basis[k] + v * basis[25 + k] + 0.05 * g(rng);
  }
  SaliencyOptions sparse_options, dense_options;
  sparse_options.sigma2 = dense_options.sigma2 = 2.0 / 300.0;  // the paper's σ²: fast decay
  dense_options.weight_tolerance = 0.0;  // every pair within 2/3 of the largest distance
  SaliencyResult rs, rd;
  const AffinityGraph sparse = patch_graph(z, 25, sparse_options, &rs);
  const AffinityGraph dense = patch_graph(z, 25, dense_options, &rd);
  CHECK(rs.edges_kept * 4 < rd.edges_kept * 3);  // the tolerance does make the system sparser
  std::vector<int> seeds;
  for (int i = 0; i < n; ++i)
    if (z[i * 25] > 2.0 * std::abs(basis[0])) seeds.push_back(i);
  REQUIRE(seeds.size() >= 3);
  const Eigen::VectorXd exact = extended_absorbed_time(dense, seeds);
  const Eigen::VectorXd dense_double = dense_absorbed_time(dense, seeds);
  // error relative to each node's own time
  auto error = [&](const Eigen::VectorXd& y) { return ((y - exact).cwiseQuotient(exact)).cwiseAbs().maxCoeff(); };
  const double dense_error = error(dense_double);
  for (auto solver : {MarkovSolver::Cholesky, MarkovSolver::Dense, MarkovSolver::ConjugateGradient}) {
    const std::vector<double> y = absorbed_time(sparse, seeds, solver);
    const double sparse_error = error(Eigen::Map<const Eigen::VectorXd>(y.data(), n));
    INFO("solver " << static_cast<int>(solver) << ": sparse error " << sparse_error
         << ", dense LLT error " << dense_error << ", y up to " << exact.maxCoeff() << ", "
         << rs.edges_kept << " of " << rd.edges_kept << " edges kept");
    CHECK(sparse_error <= std::max(4 * dense_error, 1e-14));
  }
}

TEST_CASE("the conjugate gradients of Auto agree with the dense Cholesky, seeds included") {
  // σ² = 0.1: a near-complete, well-conditioned graph, which Auto solves by conjugate gradients.
  // Their stopping test bounds the componentwise backward error by 1e-13; the absorbed times must
  // match the exact dense solve to 1e-10 relative, and so must the foreground seeds chosen from them.
  const int n = 500;
  const std::vector<double> z = curve_descriptors(n, 3);
  SaliencyOptions o;
  o.sigma2 = 0.1;
  const AffinityGraph g = patch_graph(z, 25, o);
  std::vector<int> seeds;
  for (int i = 0; i < n; i += 17) seeds.push_back(i);
  auto foreground = [&](const std::vector<double>& y) {
    const std::vector<double> s = min_max_normalised(y);
    double mean = 0;
    for (double v : s) mean += v;
    mean /= n;
    std::vector<int> f;
    for (int i = 0; i < n; ++i)
      if (s[i] > mean) f.push_back(i);
    return f;
  };
  const std::vector<double> dense = absorbed_time(g, seeds, MarkovSolver::Dense);
  const std::vector<double> fast = absorbed_time(g, seeds, MarkovSolver::Auto);
  const std::vector<double> cg = absorbed_time(g, seeds, MarkovSolver::ConjugateGradient);
  double worst = 0, worst_cg = 0;
  for (int i = 0; i < n; ++i) {
    worst = std::max(worst, std::abs(fast[i] - dense[i]) / dense[i]);
    worst_cg = std::max(worst_cg, std::abs(cg[i] - dense[i]) / dense[i]);
  }
  CHECK(worst <= 1e-10);
  CHECK(worst_cg <= 1e-10);
  const std::vector<int> fseeds = foreground(dense);
  REQUIRE(fseeds == foreground(fast));
  const std::vector<double> fdense = absorbed_time(g, fseeds, MarkovSolver::Dense);
  const std::vector<double> ffast = absorbed_time(g, fseeds, MarkovSolver::Auto);
  worst = 0;
  for (int i = 0; i < n; ++i) worst = std::max(worst, std::abs(ffast[i] - fdense[i]) / fdense[i]);
  CHECK(worst <= 1e-10);
}

// The packed single-precision form of an edge-list graph (weights rounded to float).
DenseAffinity packed(const AffinityGraph& g) {
  DenseAffinity w(g.size());
  for (int i = 0; i < g.size(); ++i) w.row(i)[0] = static_cast<float>(g.self_loop[i]);
  for (const auto& e : g.edges) {
    const int lo = std::min(e.i, e.j), hi = std::max(e.i, e.j);
    w.row(lo)[hi - lo] += static_cast<float>(e.weight);
  }
  return w;
}

TEST_CASE("the packed float form: a closed form exactly, and any weight layout") {
  // Weights exact in float: the packed solve must give the closed form to double precision.
  for (auto [a, b] : {std::pair{1.0, 1.0}, std::pair{0.5, 0.25}, std::pair{0.125, 3.0}}) {
    const auto expected = path_closed_form(a, b);
    AbsorbedTimeReport rep;
    const std::vector<double> y = absorbed_time(packed(path_graph(a, b)), {0}, &rep);
    for (int i = 0; i < 3; ++i) CHECK(y[i] == Approx(expected[i]).epsilon(1e-12));
    CHECK(rep.nodes == 3);
    CHECK(rep.absorbing == 1);
    CHECK(rep.components == 1);
    CHECK(rep.nonzeros == 5);
  }
  // operator() reads either triangle
  const DenseAffinity w = packed(path_graph(0.5, 0.25));
  CHECK(w(0, 1) == 0.5f);
  CHECK(w(1, 0) == 0.5f);
  CHECK(w(2, 1) == 0.25f);
  CHECK(w(0, 2) == 0.0f);
  CHECK(w(2, 2) == 1.0f);
}

TEST_CASE("the packed graph holds patch_graph's weights rounded to float") {
  const int n = 300;
  const std::vector<double> z = curve_descriptors(n, 5);
  for (double sigma2 : {0.1, 2.0 / 300.0}) {
    SaliencyOptions o;
    o.sigma2 = sigma2;
    SaliencyResult re, rp;
    const AffinityGraph g = patch_graph(z, 25, o, &re);
    const DenseAffinity w = dense_patch_graph(z, 25, o, &rp);
    CHECK(rp.max_distance == re.max_distance);
    CHECK(rp.neighbour_pairs == re.neighbour_pairs);
    CHECK(rp.edges_kept == re.edges_kept);
    DenseAffinity expected = packed(g);
    int differ = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) {
        const float a = w(i, j), b = expected(i, j);
        // the packed builder's exp is within 2 ulp of std::exp: at most a rare last-bit difference
        // of the float, never a weight present in one and absent in the other
        CHECK((a > 0) == (b > 0));
        if (a != b) {
          ++differ;
          CHECK(std::abs(a - b) <= 1.2e-7f * b);
        }
      }
    INFO("sigma2 " << sigma2 << ": " << differ << " weights differ in their last bit");
    CHECK(differ * 1000 <= n * n);
  }
}

TEST_CASE("the packed solve agrees with the double dense Cholesky to float precision") {
  // σ² = 0.1, the default: what Auto solves in the packed form. The weights are rounded to float
  // (6e-8), so the absorbed times agree to ~1e-7 relative, and the foreground seeds are the same.
  const int n = 500;
  const std::vector<double> z = curve_descriptors(n, 3);
  SaliencyOptions o;
  o.sigma2 = 0.1;
  const AffinityGraph g = patch_graph(z, 25, o);
  const DenseAffinity w = dense_patch_graph(z, 25, o);
  std::vector<int> seeds;
  for (int i = 0; i < n; i += 17) seeds.push_back(i);
  const std::vector<double> dense = absorbed_time(g, seeds, MarkovSolver::Dense);
  const std::vector<double> fast = absorbed_time(w, seeds);
  double worst = 0;
  for (int i = 0; i < n; ++i) worst = std::max(worst, std::abs(fast[i] - dense[i]) / dense[i]);
  INFO("worst relative difference " << worst);
  CHECK(worst <= 1e-6);
  // the whole of steps 3-5, packed (Auto) and with the edge list solved by dense Cholesky
  SaliencyOptions od = o;
  od.solver = MarkovSolver::Dense;
  SaliencyResult ra, rd;
  const std::vector<int> fa = absorbing_passes(z, 25, seeds, o, ra);
  const std::vector<int> fd = absorbing_passes(z, 25, seeds, od, rd);
  CHECK(fa == fd);
  double worst_b = 0, worst_f = 0;
  for (int i = 0; i < n; ++i) {
    worst_b = std::max(worst_b, std::abs(ra.background[i] - rd.background[i]));
    worst_f = std::max(worst_f, std::abs(ra.foreground[i] - rd.foreground[i]));
  }
  CHECK(worst_b <= 1e-6);
  CHECK(worst_f <= 1e-6);
}

TEST_CASE("the packed solve gives the same bits for any thread count") {
  const int n = 700;
  const std::vector<double> z = curve_descriptors(n, 11);
  SaliencyOptions o;
  std::vector<int> seeds;
  for (int i = 0; i < n; i += 23) seeds.push_back(i);
  const int threads = omp_get_max_threads();
  std::vector<std::vector<double>> runs;
  for (int t : {1, 2, 3}) {
    omp_set_num_threads(t);
    SaliencyResult r;
    absorbing_passes(z, 25, seeds, o, r);
    runs.push_back(r.background);
    runs.back().insert(runs.back().end(), r.foreground.begin(), r.foreground.end());
  }
  omp_set_num_threads(threads);
  CHECK(runs[0] == runs[1]);
  CHECK(runs[0] == runs[2]);
}

TEST_CASE("an ill-conditioned packed system falls back to a direct solve of the same weights") {
  // The paper's σ² on a blob: weights down to ~1e-30 of the self-loop, absorbed times far beyond
  // 1e6 steps, which the packed conjugate gradients do not attempt.
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  const int n = 200;
  std::vector<double> z(static_cast<std::size_t>(n) * 25);
  for (int i = 0; i < n; ++i) {
    const double u = 3 * g(rng);
    for (int k = 0; k < 25; ++k) z[i * 25 + k] = u * std::cos(k) + 0.05 * g(rng);
  }
  SaliencyOptions o;
  o.sigma2 = 2.0 / 300.0;
  o.weight_tolerance = 0.0;
  const DenseAffinity w = dense_patch_graph(z, 25, o);
  AffinityGraph same;  // the packed weights as an edge list (the same float values, in double)
  same.self_loop.assign(static_cast<std::size_t>(n), 1.0);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (w(i, j) > 0) same.edges.push_back({i, j, w(i, j)});
  const std::vector<int> seeds{0, 1, 2};
  const std::vector<double> y = absorbed_time(w, seeds);
  const std::vector<double> ref = absorbed_time(same, seeds, MarkovSolver::Cholesky);
  double top = 0;
  for (int i = 0; i < n; ++i) {
    REQUIRE(std::isfinite(y[i]));
    CHECK(y[i] == Approx(ref[i]).epsilon(1e-12));
    top = std::max(top, y[i]);
  }
  CHECK(top > 1e6);
}

TEST_CASE("the packed solve: unreachable components, invalid weights and seeds") {
  AffinityGraph g;
  g.self_loop = {1, 1, 1, 1, 1};
  g.edges = {{0, 1, 1}, {1, 2, 1}, {3, 4, 0.5}};
  AbsorbedTimeReport rep;
  const std::vector<double> y = absorbed_time(packed(g), {0}, &rep);
  CHECK(rep.components == 2);
  CHECK(rep.unreachable == 2);
  CHECK(y[0] == Approx(4.0).epsilon(1e-12));
  CHECK(y[1] == Approx(5.0).epsilon(1e-12));
  CHECK(y[2] == Approx(7.0).epsilon(1e-12));
  CHECK(std::isinf(y[3]));
  CHECK(std::isinf(y[4]));
  for (double t : absorbed_time(packed(g), {}, &rep)) CHECK(std::isinf(t));
  CHECK(rep.unreachable == 5);
  CHECK_THROWS_AS(absorbed_time(packed(g), {5}), OptionError);
  DenseAffinity bad = packed(g);
  bad.row(1)[1] = -0.5f;
  CHECK_THROWS_AS(absorbed_time(bad, {0}), OptionError);
  bad.row(1)[1] = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(absorbed_time(bad, {0}), OptionError);
  bad.row(1)[1] = std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(absorbed_time(bad, {0}), OptionError);
  CHECK(absorbed_time(DenseAffinity(0), {}).empty());
}

TEST_CASE("a component without an absorbing node gets infinite time, never NaN") {
  // two components: {0,1,2} holds the seed, {3,4} does not
  AffinityGraph g;
  g.self_loop = {1, 1, 1, 1, 1};
  g.edges = {{0, 1, 1}, {1, 2, 1}, {3, 4, 0.5}};
  AbsorbedTimeReport rep;
  const std::vector<double> y = absorbed_time(g, {0}, MarkovSolver::Cholesky, &rep);
  CHECK(rep.components == 2);
  CHECK(rep.unreachable == 2);
  CHECK(y[0] == Approx(4.0));
  CHECK(y[1] == Approx(5.0));
  CHECK(y[2] == Approx(7.0));
  CHECK(std::isinf(y[3]));
  CHECK(std::isinf(y[4]));
  // no absorbing node at all: every time infinite
  const std::vector<double> none = absorbed_time(g, {}, MarkovSolver::Cholesky, &rep);
  CHECK(rep.unreachable == 5);
  for (double t : none) CHECK(std::isinf(t));
}

TEST_CASE("absorbed_time refuses invalid graphs") {
  AffinityGraph g = path_graph(1, 1);
  CHECK_THROWS_AS(absorbed_time(g, {3}), OptionError);
  g.edges.push_back({1, 1, 0.5});
  CHECK_THROWS_AS(absorbed_time(g, {0}), OptionError);
  g = path_graph(1, -1);
  CHECK_THROWS_AS(absorbed_time(g, {0}), OptionError);
}

TEST_CASE("min_max_normalised maps onto [0,1], a constant onto 0") {
  CHECK(min_max_normalised({2, 4, 3}) == std::vector<double>{0, 1, 0.5});
  CHECK(min_max_normalised({5, 5}) == std::vector<double>{0, 0});
}

// 24 x 24 grid: segments of 8 x 8 cells, patches of 4 x 4 cells (4 per segment; the last row and
// column of vertices make extra thin segments and patches). Descriptors vary a lot in every
// segment but 5 (an inner block), whose patches all get one descriptor amid the others.
static Mesh least_varied_grid() {
  auto z = [](int p) {
    std::vector<float> d(25, 0.0f);
    d[0] = static_cast<float>(p % 7) * 0.3f;
    d[1] = static_cast<float>((p * 5) % 11) * 0.1f;
    return d;
  };
  Mesh m = partitioned_grid(24, 8, 4, z);
  auto hz = props::find(m, props::zernike).value();
  auto hs = props::find(m, props::segment).value();
  std::vector<float> uniform(25, 0.0f);
  uniform[0] = 0.9f, uniform[1] = 0.5f;
  for (auto v : m.vertices())
    if (m.property(hs, v) == 5) m.property(hz, v) = uniform;
  return m;
}

TEST_CASE("the background seeds are the patches of the least-varied segment") {
  Mesh m = least_varied_grid();
  auto hs = props::find(m, props::segment).value();
  const SaliencyResult r = saliency(m);
  CHECK(r.background_segment == 5);
  CHECK(r.unreachable_background == 0);
  auto hseed = props::find(m, props::seed).value();
  auto hb = props::find(m, props::saliency_background).value();
  auto hf = props::find(m, props::saliency_foreground).value();
  auto hp = props::find(m, props::patch).value();
  double mean = 0;
  for (double sb : r.background) mean += sb;
  mean /= double(r.background.size());
  float lo_b = 1, hi_b = 0, lo_f = 1, hi_f = 0, seed_max = 0, other_min = 1;
  for (auto v : m.vertices()) {
    CHECK(((m.property(hseed, v) & 1) != 0) == (m.property(hs, v) == 5));
    const float b = m.property(hb, v), f = m.property(hf, v);
    REQUIRE(std::isfinite(b));
    REQUIRE(std::isfinite(f));
    lo_b = std::min(lo_b, b), hi_b = std::max(hi_b, b), lo_f = std::min(lo_f, f), hi_f = std::max(hi_f, f);
    if (m.property(hs, v) == 5) seed_max = std::max(seed_max, b);
    else other_min = std::min(other_min, b);
    const double sb = r.background[m.property(hp, v)];  // patch ids are 0.. here: dense = id
    CHECK(((m.property(hseed, v) & 2) != 0) == (sb > mean));
  }
  CHECK(seed_max < other_min);  // the seeds: the smallest absorbed times
  CHECK(lo_b == 0.0f);
  CHECK(hi_b == 1.0f);
  CHECK(lo_f == 0.0f);
  CHECK(hi_f == 1.0f);
  CHECK(r.foreground_seeds > 0);
  CHECK(!run_record(m, "saliency").empty());
}

TEST_CASE("the flattest background prior picks the segment of least curvature, and the curvature weight extends the descriptor") {
  // The same grid, every vertex wavy (z = 0.02·sin·sin, curvature everywhere) except those of
  // segment 6, an inner block left flat; the descriptors make segment 5 the least varied.
  Mesh m = least_varied_grid();
  auto hs = props::find(m, props::segment).value();
  for (auto v : m.vertices()) {
    if (m.property(hs, v) != 6) {
      Vec3& p = m.point(v);
      p[2] = 0.02 * std::sin(p[0] * 40.0) * std::sin(p[1] * 40.0);
    }
  }
  Mesh variance = m, flattest = m, weighted = m, zero = m;
  CHECK(saliency(variance).background_segment == 5);  // the paper's rule ignores the geometry
  SaliencyOptions o;
  o.background = BackgroundPrior::Flattest;
  const SaliencyResult rf = saliency(flattest, o);
  CHECK(rf.background_segment == 6);
  CHECK(run_record(flattest, "saliency").find("\"background\":\"flattest\"") != std::string::npos);
  // a curvature component changes the graph (its largest distance) and is recorded; weight 0 is
  // the paper's descriptor, with the default record
  SaliencyOptions ow;
  ow.curvature_weight = 5.0;
  const SaliencyResult rw = saliency(weighted, ow);
  const SaliencyResult r0 = saliency(zero);
  CHECK(rw.max_distance > r0.max_distance);
  CHECK(run_record(weighted, "saliency").find("\"curvature_weight\":5") != std::string::npos);
  CHECK(run_record(zero, "saliency") == run_record(variance, "saliency"));
  CHECK(run_record(zero, "saliency").find("curvature") == std::string::npos);
  ow.curvature_weight = -1;
  CHECK_THROWS_AS(saliency(weighted, ow), OptionError);
}

TEST_CASE("the lowest background prior picks the segment lowest along the up axis") {
  // The least-varied grid (the paper's rule picks segment 5) with segment 6 lowered along z.
  Mesh m = least_varied_grid();
  auto hs = props::find(m, props::segment).value();
  for (auto v : m.vertices())
    if (m.property(hs, v) == 6) m.point(v)[2] = -0.1;
  SaliencyOptions o;
  o.background = BackgroundPrior::Lowest;
  o.up = UpAxis::PosZ;
  Mesh a = m, b = m, c = m, d = m;
  CHECK(saliency(a).background_segment == 5);
  CHECK(saliency(b, o).background_segment == 6);
  CHECK(run_record(b, "saliency").find("\"background\":\"lowest\"") != std::string::npos);
  CHECK(run_record(b, "saliency").find("\"up\":\"z\"") != std::string::npos);
  // along y the grid's bottom row of segments ties; the lowest id wins (segment 0); upside down
  // the top row holds only one-vertex strips (fewer than 3 patches), so the next row's first (8)
  o.up = UpAxis::PosY;
  CHECK(saliency(c, o).background_segment == 0);
  o.up = UpAxis::NegY;
  CHECK(saliency(d, o).background_segment == 8);
  CHECK(run_record(a, "saliency").find("\"up\"") == std::string::npos);  // no axis used, none recorded
}

TEST_CASE("the height weight makes S_b grow with the height above the lowest segment") {
  // Every patch has the same descriptor: the height component is the only distance. With the
  // seeds at the bottom, a patch's absorbed time then grows with its height.
  Mesh m = partitioned_grid(24, 8, 4, [](int) { return std::vector<float>(25, 0.5f); });
  SaliencyOptions o;
  o.background = BackgroundPrior::Lowest;
  o.height_weight = 1.0;
  const SaliencyResult r = saliency(m, o);
  CHECK(r.background_segment == 0);
  CHECK(r.max_distance == Approx(1.0 - 1.5 / 24.0));  // the patch rows' mean heights: 1.5/24 to 1
  CHECK(run_record(m, "saliency").find("\"height_weight\":1") != std::string::npos);
  auto hp = props::find(m, props::patch).value();
  auto hs = props::find(m, props::segment).value();
  std::vector<double> height(r.background.size(), 0.0), count(r.background.size(), 0.0);
  std::vector<char> seed(r.background.size(), 0);
  for (auto v : m.vertices()) {
    const int p = m.property(hp, v);  // patch ids are 0.. here: dense = id
    height[p] += m.point(v)[1], count[p] += 1, seed[p] = m.property(hs, v) == 0;
  }
  for (std::size_t p = 0; p < height.size(); ++p) height[p] /= count[p];
  for (std::size_t p = 0; p < height.size(); ++p)  // the transient patches, in the order of height
    for (std::size_t q = 0; q < height.size(); ++q)
      if (!seed[p] && !seed[q] && height[p] < height[q] - 1e-9) CHECK(r.background[p] < r.background[q]);
  CHECK(*std::max_element(r.background.begin(), r.background.end()) == 1.0);
  o.height_weight = -1;
  CHECK_THROWS_AS(saliency(m, o), OptionError);
}

TEST_CASE("an unreachable patch gets S_b = 1 by the documented rule") {
  // all patches alike except patch 0, whose descriptor is far from every other: its distance to
  // all of them is the largest distance (d̂ = 1 > 2/3), so it has no graph edge at all.
  auto z = [](int p) {
    std::vector<float> d(25, 0.0f);
    d[0] = p == 0 ? 100.0f : 0.01f * static_cast<float>(p % 5);
    d[1] = 0.01f * static_cast<float>(p % 3);
    return d;
  };
  Mesh m = partitioned_grid(16, 8, 4, z);
  const SaliencyResult r = saliency(m);
  CHECK(r.unreachable_background == 1);
  CHECK(r.background[0] == 1.0);
  for (double s : r.background) CHECK(std::isfinite(s));
  for (double s : r.foreground) CHECK(std::isfinite(s));
}

TEST_CASE("saliency names the stage to run first") {
  Mesh m = test::plane_grid(4);
  try {
    saliency(m);
    FAIL("no exception");
  } catch (const MissingPropertyError& e) {
    CHECK(std::string(e.what()).find("meshsal-describe") != std::string::npos);
  }
  props::get_or_add(m, props::zernike);
  try {
    saliency(m);
    FAIL("no exception");
  } catch (const MissingPropertyError& e) {
    CHECK(std::string(e.what()).find("meshsal-segment") != std::string::npos);
  }
}

TEST_CASE("saliency refuses a patch that spans two segments and invalid options") {
  Mesh m = partitioned_grid(8, 4, 4, [](int p) { return std::vector<float>(25, float(p)); });
  SaliencyOptions bad;
  bad.sigma2 = 0;
  CHECK_THROWS_AS(saliency(m, bad), OptionError);
  auto hs = props::find(m, props::segment).value();
  m.property(hs, Mesh::VertexHandle(0)) = 3;
  CHECK_THROWS_AS(saliency(m), InputError);
}
