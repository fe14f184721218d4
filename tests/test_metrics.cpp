// Tests of the eval module (meshsal/metrics.h): hand-computed small cases, the ground truth against
// itself and reversed, ties, nan handling, errors, random maps, and weighted vs unweighted LCC.
#include "helpers.h"

#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/metrics.h>

#include <cmath>
#include <limits>
#include <random>

using namespace meshsal;
using V = std::vector<double>;

namespace {
const double nan_ = std::numeric_limits<double>::quiet_NaN();
}

TEST_CASE("LCC: hand-computed cases") {
  CHECK(lcc({1, 2, 3}, {1, 3, 2}) == Approx(0.5));  // cov 1, var 2 and 2
  CHECK(lcc({1, 2, 3, 4, 5}, {2, 4, 6, 8, 10}) == Approx(1.0));
  CHECK(lcc({5, 4, 3, 2, 1}, {2, 4, 6, 8, 10}) == Approx(-1.0));
  // weights: weight 0 removes a vertex
  const V w{1, 1, 1, 0};
  CHECK(lcc({1, 2, 3, 100}, {1, 3, 2, -50}, &w) == Approx(0.5));
}

TEST_CASE("AUC: hand-computed cases, ties counted half") {
  const V gt{0, 0, 0, 0, 1};  // one positive (ceil(0.2 * 5) = 1)
  CHECK(auc({0.1, 0.2, 0.3, 0.4, 0.5}, gt) == Approx(1.0));
  CHECK(auc({0.5, 0.4, 0.3, 0.2, 0.1}, gt) == Approx(0.0));
  CHECK(auc({0, 0, 0, 1, 1}, gt) == Approx(3.5 / 4.0));  // one negative tied with the positive
  CHECK(auc({0, 0.7, 0.2, 1, 0.5}, gt) == Approx(2.0 / 4.0));
  CHECK(auc({1, 1, 1, 1, 1}, gt) == Approx(0.5));  // constant map: every pair a tie
  // ties in the ground truth at the threshold are all positives: 3 of 5
  const MetricScores s = score({0.1, 0.2, 0.3, 0.4, 0.5}, {0, 0, 1, 1, 1});
  CHECK(s.positives == 3);
  CHECK(s.auc == Approx(1.0));
}

TEST_CASE("NSS and KLD: hand-computed cases") {
  CHECK(nss({0, 0, 0, 0, 1}, {0, 0, 0, 0, 1}) == Approx(2.0));  // mean 0.2, sd 0.4
  CHECK(nss({1, 0, 0, 0, 0}, {0, 0, 0, 0, 1}) == Approx(-0.5));
  // p = (.5, .5), q = (.25, .75)
  CHECK(kld({1, 3}, {1, 1}) == Approx(0.5 * std::log(2.0) + 0.5 * std::log(2.0 / 3.0)).epsilon(1e-9));
  // negative values are shifted: map (-1, 1) -> (0, 2) -> q = (0, 1); gt (0, 1) -> p = (0, 1)
  CHECK(kld({-1, 1}, {0, 1}) == Approx(0.0).margin(1e-9));
  // an all-zero map counts as uniform
  CHECK(kld({0, 0}, {1, 3}) == Approx(0.25 * std::log(0.5) + 0.75 * std::log(1.5)).epsilon(1e-9));
}

TEST_CASE("the ground truth against itself and reversed") {
  std::mt19937 rng(7);
  std::gamma_distribution<double> g(0.5, 1.0);
  V gt(5000);
  for (double& x : gt) x = g(rng);
  V rev(gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) rev[i] = -gt[i];
  const MetricScores self = score(gt, gt, &gt);
  CHECK(self.lcc == Approx(1.0));
  CHECK(self.lcc_weighted == Approx(1.0));
  CHECK(self.auc == Approx(1.0));
  CHECK(self.kld == Approx(0.0).margin(1e-6));  // ε = 1e-12 against p ~ 2e-4: -5e-9
  CHECK(self.nss > 1.0);
  const MetricScores r = score(rev, gt);
  CHECK(r.lcc == Approx(-1.0));
  CHECK(r.auc == Approx(0.0));
  CHECK(r.nss == Approx(-self.nss));
}

TEST_CASE("nan in the ground truth is no value") {
  const V map{0.3, 0.1, 9.0, 0.2, 0.5, -4.0}, gt{1, 0, nan_, 0, 2, nan_};
  const MetricScores a = score(map, gt);
  const MetricScores b = score({0.3, 0.1, 0.2, 0.5}, {1, 0, 0, 2});
  CHECK(a.scored == 4);
  CHECK(a.lcc == Approx(b.lcc));
  CHECK(a.auc == Approx(b.auc));
  CHECK(a.nss == Approx(b.nss));
  CHECK(a.kld == Approx(b.kld));
  // a nan map value where the ground truth has none is ignored too
  CHECK(lcc({0.3, 0.1, nan_, 0.2, 0.5, nan_}, gt) == Approx(b.lcc));
}

TEST_CASE("bad inputs: clear errors or documented values") {
  CHECK_THROWS_AS(score({1, 2, 3}, {1, 2}), InputError);                 // lengths
  CHECK_THROWS_AS(score({1, nan_, 3}, {1, 2, 3}), InputError);           // nan in the map
  CHECK_THROWS_AS(score({1, 2, 3}, {nan_, nan_, nan_}), InputError);     // empty ground truth
  CHECK_THROWS_AS(score({}, {}), InputError);
  const V w{1, 1};
  CHECK_THROWS_AS(score({1, 2, 3}, {1, 2, 3}, &w), InputError);
  MetricOptions o;
  o.positive_fraction = 1.5;
  CHECK_THROWS_AS(auc({1, 2}, {1, 2}, o), OptionError);
  // a constant map: LCC and NSS undefined (NaN), AUC 0.5
  const MetricScores c = score({0.5, 0.5, 0.5, 0.5, 0.5}, {0, 1, 2, 3, 4});
  CHECK(std::isnan(c.lcc));
  CHECK(std::isnan(c.nss));
  CHECK(c.auc == Approx(0.5));
  CHECK(std::isfinite(c.kld));
  // a constant ground truth: LCC and AUC undefined
  const MetricScores d = score({0, 1, 2}, {1, 1, 1});
  CHECK(std::isnan(d.lcc));
  CHECK(std::isnan(d.auc));
}

TEST_CASE("a random map scores AUC ~ 0.5 and LCC ~ 0") {
  // n = 20000: sd(LCC) = 1/sqrt(n) = 0.007, sd(AUC) = sqrt((P+N+1)/(12PN)) = 0.005; tolerance 4 sd.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::exponential_distribution<double> e(1.0);
  for (int trial = 0; trial < 3; ++trial) {
    V map(20000), gt(20000);
    for (double& x : map) x = u(rng);
    for (double& x : gt) x = e(rng);
    const MetricScores s = score(map, gt);
    CHECK(std::abs(s.lcc) < 0.03);
    CHECK(std::abs(s.auc - 0.5) < 0.02);
    CHECK(std::abs(s.nss) < 0.06);
  }
}

TEST_CASE("weighted and unweighted LCC agree on a uniform mesh") {
  const Mesh m = test::icosphere(4);
  const V area = vertex_areas(m);
  double total = 0;
  for (double a : area) total += a;
  CHECK(total == Approx(surface_area(m)));
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.5);
  V map, gt;
  for (auto v : m.vertices()) {
    const Vec3 p = m.point(v);
    map.push_back(p[2] * p[2]);
    gt.push_back(p[2] * p[2] + p[0] + noise(rng));
  }
  const double plain = lcc(map, gt), weighted = lcc(map, gt, &area);
  CHECK(plain > 0.1);
  CHECK(weighted == Approx(plain).margin(0.02));
  const V ones(map.size(), 2.5);  // equal weights: the same number
  CHECK(lcc(map, gt, &ones) == Approx(plain).epsilon(1e-12));
}

TEST_CASE("value files: nan lines, comments, bad lines") {
  const std::string p = test::temp_dir() + "/values.txt";
  test::write_text(p, "1.5\nnan\n# comment\n\n-2e-3\nNaN\n");
  const V v = read_values_txt(p);
  REQUIRE(v.size() == 4);
  CHECK(v[0] == 1.5);
  CHECK(std::isnan(v[1]));
  CHECK(v[2] == -2e-3);
  CHECK(std::isnan(v[3]));
  test::write_text(p, "1\nabc\n");
  CHECK_THROWS_AS(read_values_txt(p), InputError);
  CHECK_THROWS_AS(read_values_txt(test::temp_dir() + "/absent.txt"), IOError);
}
