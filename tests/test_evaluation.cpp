// Tests of the evaluation protocol (meshsal/evaluation.h): the folds, the choice rule (tie-break,
// feature-point eligibility), the cross-validation on a synthetic gaze dataset whose best option
// set is known (the ground truth is a map one candidate reproduces, so it must be chosen on every
// fold), the feature-point scores' closed forms, the cache key, meshsal-eval's --candidates
// parsing and CV output, and the protocol on ../shared/data (baselines only: cheap).
#include "helpers.h"

#include <meshsal/baselines.h>
#include <meshsal/error.h>
#include <meshsal/evaluation.h>
#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <set>

using namespace meshsal;
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void write_obj(const Mesh& m, const std::string& path) {
  std::ofstream out(path);
  char b[128];
  for (auto v : m.vertices()) {
    const Vec3 p = m.point(v);
    std::snprintf(b, sizeof b, "v %.17g %.17g %.17g\n", p[0], p[1], p[2]);
    out << b;
  }
  for (auto f : m.faces()) {
    out << "f";
    for (auto v : m.fv_range(f)) out << " " << v.idx() + 1;
    out << "\n";
  }
}

void write_values(const std::vector<double>& v, const std::string& path) {
  std::ofstream out(path);
  char b[64];
  for (double x : v) {
    std::snprintf(b, sizeof b, "%.17g\n", x);
    out << b;
  }
}

/// A bumpy grid: z = 0.15 sin(3x) cos(2y) on [0,1]² (curvature varies, x spans the mesh).
Mesh bumpy_grid(int n) {
  Mesh m = test::plane_grid(n);
  for (auto v : m.vertices()) {
    Vec3 p = m.point(v);
    p[2] = 0.15 * std::sin(3.0 * p[0] * 3.14159) * std::cos(2.0 * p[1] * 3.14159);
    m.set_point(v, p);
  }
  return m;
}

/// A sphere with a deterministic radial ripple.
Mesh rippled_sphere(int levels) {
  Mesh m = test::icosphere(levels);
  for (auto v : m.vertices()) {
    const Vec3 p = m.point(v);
    m.set_point(v, p * (1.0 + 0.1 * std::sin(5.0 * p[0]) * std::cos(3.0 * p[1])));
  }
  return m;
}

/// Five small meshes of varied shape, named m0..m4 (sorted = this order).
std::vector<Mesh> synthetic_meshes() {
  return {test::transformed(test::dumbbell(2), 1, 1.0, Vec3(0, 0, 0)), bumpy_grid(14),
          test::transformed(test::dumbbell(2), 2, 2.0, Vec3(1, 0, 0)), rippled_sphere(2),
          test::transformed(bumpy_grid(12), 3, 0.5, Vec3(0, 1, 0))};
}

/// DIR/meshes/m<i>.obj and DIR/per_vertex/m<i>_fixation_time.txt with `gt(mesh)` as ground truth.
std::string synthetic_dataset(const std::string& name, const std::function<std::vector<double>(const Mesh&)>& gt) {
  const fs::path dir = fs::path(test::temp_dir()) / name;
  fs::create_directories(dir / "meshes");
  fs::create_directories(dir / "per_vertex");
  const std::vector<Mesh> meshes = synthetic_meshes();
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const std::string n = "m" + std::to_string(i);
    write_obj(meshes[i], (dir / "meshes" / (n + ".obj")).string());
    Mesh back;  // the ground truth of the mesh as read from the file (the same vertex order)
    read_mesh((dir / "meshes" / (n + ".obj")).string(), back);
    write_values(gt(back), (dir / "per_vertex" / (n + "_fixation_time.txt")).string());
  }
  return dir.string();
}

std::vector<double> x_coordinate(const Mesh& m) {
  std::vector<double> x;
  for (auto v : m.vertices()) x.push_back(m.point(v)[0]);
  return x;
}

std::vector<double> abs_curvature(const Mesh& m) {
  Mesh c = m;
  curvature_saliency(c);
  return source_values(c, props::saliency.name);
}

MethodSettings method(SaliencyMethod m, double prior = 0.0, UpAxis up = UpAxis::PosY) {
  MethodSettings s;
  s.method = m;
  s.prior = {prior, up};
  return s;
}

}  // namespace

TEST_CASE("round_robin_folds: disjoint, cover every mesh, mesh i in fold i mod K") {
  for (std::size_t n : {2u, 5u, 14u})
    for (std::size_t k = 1; k <= n; ++k) {
      const auto folds = round_robin_folds(n, k);
      REQUIRE(folds.size() == k);
      std::set<std::size_t> seen;
      std::size_t total = 0;
      for (std::size_t f = 0; f < k; ++f) {
        REQUIRE_FALSE(folds[f].empty());
        for (std::size_t i : folds[f]) {
          CHECK(i % k == f);
          seen.insert(i);
          ++total;
        }
      }
      CHECK(total == n);  // disjoint ...
      CHECK(seen.size() == n);  // ... and covering
      // sizes differ by at most one
      CHECK(folds.front().size() - folds.back().size() <= 1);
    }
  CHECK_THROWS_AS(round_robin_folds(3, 0), OptionError);
  CHECK_THROWS_AS(round_robin_folds(3, 4), OptionError);
}

TEST_CASE("cross_validate: choice on the training folds by mean LCC, mean AUC breaking a tie") {
  // 4 meshes, 2 folds: fold 0 = {0, 2}, fold 1 = {1, 3}.
  CandidateScores a{{0.1, 0.1, 0.1, 0.1}, {0.5, 0.5, 0.5, 0.5}, {}, {}};
  CandidateScores b{{0.1, 0.1, 0.1, 0.1}, {0.6, 0.6, 0.6, 0.6}, {}, {}};  // same LCC, better AUC
  CandidateScores c{{0.9, 0.0, 0.9, 0.0}, {0.5, 0.5, 0.5, 0.5}, {}, {}};  // best on fold 0 only
  CrossValidationOptions o;
  o.folds = 2;
  const auto r = cross_validate({a, b, c}, o);
  REQUIRE(r.per_fold.size() == 2);
  // Fold 0 trains on {1, 3}: c scores 0.0 there, a and b tie on LCC, b has the better AUC.
  CHECK(r.per_fold[0].chosen == 1);
  // Fold 1 trains on {0, 2}: c's 0.9.
  CHECK(r.per_fold[1].chosen == 2);
  CHECK(r.per_fold[1].held_out[2].lcc == Approx(0.0));
  CHECK(r.pooled.lcc == Approx((0.1 + 0.1 + 0.0 + 0.0) / 4));
  CHECK(r.fold_mean.lcc == Approx((0.1 + 0.0) / 2));
  CHECK(r.pooled.auc == Approx(0.55));
  // An exact tie on both: the first candidate.
  CHECK(cross_validate({a, a}, o).per_fold[0].chosen == 0);
  // A failed mesh (NaN) is left out of the means; a candidate without a defined mean ranks last.
  CandidateScores nan_all{{kNaN, kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN, kNaN}, {}, {}};
  CHECK(cross_validate({nan_all, a}, o).per_fold[0].chosen == 1);
  CandidateScores one_failed{{0.3, kNaN, 0.3, 0.3}, {0.5, kNaN, 0.5, 0.5}, {}, {}};
  CHECK(cross_validate({one_failed}, o).per_fold[1].held_out[0].lcc == Approx(0.3));
  // Refusals.
  o.folds = 1;
  CHECK_THROWS_AS(cross_validate({a}, o), OptionError);
  o.folds = 5;
  CHECK_THROWS_AS(cross_validate({a}, o), OptionError);
  o.folds = 2;
  CHECK_THROWS_AS(cross_validate({}, o), OptionError);
  CHECK_THROWS_AS(cross_validate({a, CandidateScores{{0.1}, {0.5}, {}, {}}}, o), OptionError);
}

TEST_CASE("cross_validate: the feature points make a set eligible within the margin of the best") {
  // 4 gaze meshes and 3 feature-point meshes, 2 folds (feature points: {0, 2} and {1}).
  CandidateScores gaze_best{{0.5, 0.5, 0.5, 0.5}, {0.7, 0.7, 0.7, 0.7}, {0.40, 0.40, 0.40}, {0.1, 0.1, 0.1}};
  CandidateScores fp_best{{0.2, 0.2, 0.2, 0.2}, {0.6, 0.6, 0.6, 0.6}, {0.80, 0.80, 0.80}, {0.5, 0.5, 0.5}};
  CandidateScores close{{0.3, 0.3, 0.3, 0.3}, {0.6, 0.6, 0.6, 0.6}, {0.77, 0.77, 0.77}, {0.4, 0.4, 0.4}};
  CrossValidationOptions o;
  o.folds = 2;
  o.fp_margin = 0.05;
  const auto r = cross_validate({gaze_best, fp_best, close}, o);
  CHECK(r.fp_folds == 2);
  for (const auto& f : r.per_fold) {
    CHECK(f.eligible == std::vector<char>{0, 1, 1});
    CHECK(f.chosen == 2);  // within 0.05 of 0.80, and the better LCC of the two eligible
  }
  CHECK(r.per_fold[0].fp_test == std::vector<std::size_t>{0, 2});
  CHECK(r.per_fold[0].fp_train == std::vector<std::size_t>{1});
  CHECK(r.pooled.fp_percentile == Approx(0.77));
  CHECK(r.pooled.fp_top == Approx(0.4));
  // A margin wide enough lets the gaze criterion alone decide.
  o.fp_margin = 1.0;
  CHECK(cross_validate({gaze_best, fp_best, close}, o).per_fold[0].chosen == 0);
  // More folds than feature-point meshes: min(K, count) feature-point folds; the later gaze folds
  // train on all of them and hold none out.
  o.folds = 4;
  const auto r4 = cross_validate({gaze_best, fp_best, close}, o);
  CHECK(r4.fp_folds == 3);
  CHECK(r4.per_fold[3].fp_test.empty());
  CHECK(r4.per_fold[3].fp_train.size() == 3);
  o.fp_margin = -0.1;
  CHECK_THROWS_AS(cross_validate({gaze_best}, o), OptionError);
}

TEST_CASE("cross-validation on a synthetic dataset: the candidate that reproduces the ground truth is chosen on every fold") {
  // Ground truth = the vertex's x coordinate; the height prior alone along +x reproduces it
  // (LCC 1, AUC 1), the baselines do not.
  const std::string dir = synthetic_dataset("cv_x", x_coordinate);
  const auto items = gaze_dataset(dir);
  REQUIRE(items.size() == 5);
  CHECK(items[0].name == "m0");
  const std::vector<MethodSettings> cands{method(SaliencyMethod::Curvature), method(SaliencyMethod::Lee2005),
                                          method(SaliencyMethod::Curvature, 1.0, UpAxis::PosX),
                                          method(SaliencyMethod::Curvature, 1.0, UpAxis::PosY)};
  std::vector<CandidateScores> scores;
  for (const auto& c : cands) scores.push_back(candidate_scores(evaluate_gaze(items, c)));
  for (double l : scores[2].lcc) CHECK(l == Approx(1.0).margin(1e-9));
  for (double a : scores[2].auc) CHECK(a == Approx(1.0));
  for (std::size_t k : {2u, 3u, 5u}) {  // 5 = leave one out
    CrossValidationOptions o;
    o.folds = k;
    const auto r = cross_validate(scores, o);
    REQUIRE(r.per_fold.size() == k);
    for (const auto& f : r.per_fold) CHECK(f.chosen == 2);
    CHECK(r.pooled.lcc == Approx(1.0).margin(1e-9));
    CHECK(r.fold_mean.auc == Approx(1.0));
  }
}

namespace {

// A gaze sample of n vertices: the ground truth random, cue 13 (protrusion) the truth plus a
// little noise, cue 0 (curvature) the truth plus much more; the other cues 0.
FusionSample gaze_sample(std::mt19937& rng, std::size_t n) {
  std::normal_distribution<double> g;
  FusionSample s;
  s.cues.assign(n * kFusionCues, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = g(rng);
    s.ground_truth.push_back(t);
    s.cues[i * kFusionCues + 13] = t + 0.1 * g(rng);
    s.cues[i * kFusionCues + 0] = t + 2.0 * g(rng);
  }
  s.areas.assign(n, 1.0);
  return s;
}

// A feature-point sample whose points sit where cue 13 is lowest and cue 0 highest.
FeaturePointSample fp_sample(std::mt19937& rng, std::size_t n, std::size_t points) {
  std::normal_distribution<double> g;
  FeaturePointSample s;
  s.cues.assign(n * kFusionCues, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const bool point = i % (n / points) == 0 && s.vertices.size() < points;
    if (point) s.vertices.push_back(i);
    s.cues[i * kFusionCues + 13] = point ? -3.0 : g(rng);
    s.cues[i * kFusionCues + 0] = point ? 3.0 : g(rng);
  }
  return s;
}

}  // namespace

TEST_CASE("choose_fusion_fit: every figure held out, the feature points' eligibility, the least-losing fallback") {
  std::mt19937 rng(5);
  std::vector<FusionSample> gaze;
  for (int m = 0; m < 4; ++m) gaze.push_back(gaze_sample(rng, 300));
  std::vector<FeaturePointSample> fp;
  for (int m = 0; m < 3; ++m) fp.push_back(fp_sample(rng, 300, 10));
  std::vector<const FusionSample*> gp;
  for (const auto& s : gaze) gp.push_back(&s);
  std::vector<const FeaturePointSample*> fpp;
  for (const auto& s : fp) fpp.push_back(&s);
  // candidate 0 leans on cue 13 (the better gaze cue), candidate 1 shrinks it to nothing
  FusionFit free_fit, shrunk;
  free_fit.cue_ridge = {{"protrusion", 0.0}};
  shrunk.cue_ridge = {{"protrusion", 1e9}};
  const std::vector<FusionFit> cands{free_fit, shrunk};
  FusionChoiceOptions o;
  o.inner_folds = 2;

  // Without feature points the gaze figures decide.
  const FusionChoice c = choose_fusion_fit(gp, {}, {}, cands, o);
  CHECK(c.chosen == 0);
  CHECK(c.eligible == std::vector<char>{1, 1});
  CHECK(c.inner[0].lcc > c.inner[1].lcc + 0.2);
  CHECK(std::isnan(c.fp_best));
  // The means are those of the held-out folds (mesh i in fold i mod 2, fitted on the other fold).
  for (std::size_t k = 0; k < cands.size(); ++k) {
    double lcc = 0;
    for (std::size_t f = 0; f < 2; ++f) {
      const auto w = fit_fusion({gp[1 - f], gp[3 - f]}, cands[k]);
      for (std::size_t i : {f, f + 2}) lcc += score(fused_map(gaze[i], w), gaze[i].ground_truth).lcc / 4.0;
    }
    CHECK(c.inner[k].lcc == Approx(lcc).epsilon(1e-12));
  }

  // With them, candidate 0 ranks the points low: it is not eligible, candidate 1 is chosen.
  const FusionChoice f = choose_fusion_fit(gp, fpp, {}, cands, o);
  CHECK(f.inner[0].fp_percentile < 0.2);
  CHECK(f.inner[1].fp_percentile > 0.9);
  CHECK(f.fp_best == Approx(f.inner[1].fp_percentile));
  CHECK(f.eligible == std::vector<char>{0, 1});
  CHECK(f.chosen == 1);
  // A margin that covers the gap lets the gaze figures decide again.
  FusionChoiceOptions wide = o;
  wide.fp_margin = 1.0;
  CHECK(choose_fusion_fit(gp, fpp, {}, cands, wide).chosen == 0);
  // A reference above both by more than the margin: neither is eligible, and the one that loses
  // least (candidate 1) is chosen, not the better gaze fit.
  FusionChoiceOptions none = o;
  none.fp_margin = 0.0;
  const FusionChoice r = choose_fusion_fit(gp, fpp, {1.0, 1.0, 1.0}, cands, none);
  CHECK(r.fp_best == 1.0);
  CHECK(r.eligible == std::vector<char>{0, 1});
  CHECK(r.chosen == 1);

  // Refusals.
  CHECK_THROWS_AS(choose_fusion_fit(gp, fpp, {}, {}, o), OptionError);
  CHECK_THROWS_AS(choose_fusion_fit({gp[0]}, fpp, {}, cands, o), OptionError);
  CHECK_THROWS_AS(choose_fusion_fit(gp, fpp, {0.5}, cands, o), OptionError);
  FusionChoiceOptions one = o;
  one.inner_folds = 1;
  CHECK_THROWS_AS(choose_fusion_fit(gp, fpp, {}, cands, one), OptionError);
}

TEST_CASE("feature_point_scores: percentile with ties half, top share with the AUC's tie rule") {
  const std::size_t n = 100;
  const std::vector<std::size_t> pts{3, 17, 42, 99};
  std::vector<double> at(n, 0.0), neg(n, 0.0), ramp(n), constant(n, 0.25);
  for (std::size_t v : pts) at[v] = 1.0, neg[v] = -1.0;
  for (std::size_t i = 0; i < n; ++i) ramp[i] = double(i);
  // 1 at the points: every point is above the 96 others and ties with 4 → 1 − 4/(2·100).
  FeaturePointScores s = feature_point_scores(at, pts);
  CHECK(s.points == 4);
  CHECK(s.percentile == Approx(1.0 - 4.0 / 200.0));
  CHECK(s.top_share == Approx(1.0));
  // The negation: below nothing, ties with 4; never in the top (its threshold is 0).
  s = feature_point_scores(neg, pts);
  CHECK(s.percentile == Approx(4.0 / 200.0));
  CHECK(s.top_share == Approx(0.0));
  // A constant map: 0.5 exactly, and every vertex ties into the top.
  s = feature_point_scores(constant, pts);
  CHECK(s.percentile == Approx(0.5));
  CHECK(s.top_share == Approx(1.0));
  // A ramp: vertex i has i below it and itself as the tie; the top 20 % are 80..99.
  s = feature_point_scores(ramp, pts);
  CHECK(s.percentile == Approx(((3 + 0.5) + (17 + 0.5) + (42 + 0.5) + (99 + 0.5)) / 100.0 / 4.0));
  CHECK(s.top_share == Approx(0.25));
  CHECK(feature_point_scores(ramp, {79}).top_share == Approx(0.0));
  CHECK(feature_point_scores(ramp, {80}).top_share == Approx(1.0));
  CHECK(std::isnan(feature_point_scores(ramp, {}).percentile));
  CHECK_THROWS_AS(feature_point_scores(ramp, {100}), InputError);
  std::vector<double> bad = ramp;
  bad[5] = kNaN;
  CHECK_THROWS_AS(feature_point_scores(bad, {1}), InputError);
  FeaturePointOptions o;
  o.top_fraction = 1.0;
  CHECK_THROWS_AS(feature_point_scores(ramp, {1}, o), OptionError);
}

TEST_CASE("feature points: a dataset read in place, misplaced points counted, bad lines refused") {
  const fs::path dir = fs::path(test::temp_dir()) / "fp";
  fs::create_directories(dir / "fp" / "vts");
  fs::create_directories(dir / "meshes");
  const Mesh m = bumpy_grid(10);
  write_obj(m, (dir / "meshes" / "grid.obj").string());
  {
    // OFF, as the PSB meshes
    std::ofstream off(dir / "meshes" / "psb_7_grid.off");
    off << "OFF\n" << m.n_vertices() << " " << m.n_faces() << " 0\n";
    char b[128];
    for (auto v : m.vertices()) {
      std::snprintf(b, sizeof b, "%.17g %.17g %.17g\n", m.point(v)[0], m.point(v)[1], m.point(v)[2]);
      off << b;
    }
    for (auto f : m.faces()) {
      off << "3";
      for (auto v : m.fv_range(f)) off << " " << v.idx();
      off << "\n";
    }
  }
  const Vec3 p5 = m.point(Mesh::VertexHandle(5));
  test::write_text((dir / "fp" / "vts" / "7.vts").string(),
                   "5 " + std::to_string(p5[0]) + " " + std::to_string(p5[1]) + " " + std::to_string(p5[2]) +
                       "\n60 9 9 9\n");
  const auto items = featurepoint_dataset((dir / "fp").string(), (dir / "meshes").string());
  REQUIRE(items.size() == 1);
  CHECK(items[0].id == "7");
  CHECK(items[0].name == "psb_7_grid");
  const FeaturePointEvaluation e = evaluate_feature_point_mesh(items[0], method(SaliencyMethod::Curvature));
  CHECK(e.scores.points == 2);
  CHECK(e.misplaced == 1);  // the second point's position is not its vertex's
  CHECK(e.max_offset > 1.0);
  CHECK(e.vertices == m.n_vertices());
  test::write_text((dir / "fp" / "vts" / "7.vts").string(), "5 0 0\n");
  CHECK_THROWS_AS(read_feature_points((dir / "fp" / "vts" / "7.vts").string()), InputError);
  test::write_text((dir / "fp" / "vts" / "7.vts").string(), "500000 0 0 0\n");
  CHECK_THROWS_AS(evaluate_feature_point_mesh(items[0], method(SaliencyMethod::Curvature)), InputError);
  test::write_text((dir / "fp" / "vts" / "8.vts").string(), "1 0 0 0\n");
  CHECK_THROWS_AS(featurepoint_dataset((dir / "fp").string(), (dir / "meshes").string()), InputError);
}

TEST_CASE("cache_key: every describe and segment value, the salt and the input change it, the later stages do not") {
  const std::string obj = (fs::path(test::temp_dir()) / "key.obj").string();
  write_obj(bumpy_grid(4), obj);
  const MethodSettings base;
  const std::string k = cache_key(base, obj);
  CHECK(k.size() == 16);
  CHECK(cache_key(base, obj) == k);
  MethodSettings s = base;
  s.describe.radius = 0.005;
  CHECK(cache_key(s, obj) != k);
  s = base;
  s.describe.include_large_faces = false;
  CHECK(cache_key(s, obj) != k);
  s = base;
  s.segment.descriptor_weight = 2.0;
  CHECK(cache_key(s, obj) != k);
  s = base;
  s.segment.method = SegmentMethod::Direct;
  CHECK(cache_key(s, obj) != k);
  s = base;
  s.cache_salt = "--radius=0.015,;";
  CHECK(cache_key(s, obj) != k);
  s = base;  // the later stages do not enter the key
  s.saliency.sigma2 = 0.3;
  s.smooth.spread = 2.0;
  s.method = SaliencyMethod::Lee2005;
  CHECK(cache_key(s, obj) == k);
  DescribeOptions smaller;
  smaller.radius = 0.01;
  CHECK(options_text(DescribeOptions{}) != options_text(smaller));
}

TEST_CASE("describe_and_segment: the cached result is the computed one") {
  const std::string dir = synthetic_dataset("cache_ds", x_coordinate);
  const auto items = gaze_dataset(dir, {"m1"});
  EvaluationOptions eo;
  eo.cache = (fs::path(test::temp_dir()) / "cache").string();
  const MethodSettings s;
  const MeshEvaluation first = evaluate_gaze_mesh(items[0], s, eo);
  REQUIRE(fs::exists(fs::path(eo.cache) / ("m1." + cache_key(s, items[0].mesh) + ".segment.om")));
  const MeshEvaluation again = evaluate_gaze_mesh(items[0], s, eo);
  const MeshEvaluation none = evaluate_gaze_mesh(items[0], s, EvaluationOptions{});
  CHECK(first.scores.lcc == again.scores.lcc);
  CHECK(first.scores.auc == again.scores.auc);
  CHECK(none.scores.lcc == first.scores.lcc);
  CHECK(none.scores.kld == first.scores.kld);
}

TEST_CASE("meshsal-eval --folds --candidates: lines parsed with the stage flags, the known best chosen on every fold") {
  const std::string exe = test::app("meshsal-eval");
  if (!fs::exists(exe)) {
    WARN("SKIPPED: meshsal-eval is not built");
    return;
  }
  const std::string dir = synthetic_dataset("cv_curv", abs_curvature);
  const std::string cands = (fs::path(test::temp_dir()) / "cands.txt").string();
  test::write_text(cands,
                   "# the ground truth is |H|: curvature must win\n\n--method lee2005\n"
                   "--method curvature --height-prior 1 --up x\n  --method curvature  \n--method lee2005 --lee-epsilon 0.01\n");
  const std::string csv = (fs::path(test::temp_dir()) / "cv.csv").string();
  std::string out;
  REQUIRE(test::run_command(exe + " -q --dataset " + dir + " --folds 5 --candidates " + cands + " --csv " + csv, &out) == 0);
  CHECK(out.find("| 1 | m0 | 3: `--method curvature` |") != std::string::npos);
  CHECK(out.find("| 5 | m4 | 3: `--method curvature` |") != std::string::npos);
  CHECK(out.find("mean over the held-out meshes | **1.000** | **1.000** |") != std::string::npos);
  std::ifstream in(csv);
  std::string line;
  std::size_t chosen_rows = 0;
  while (std::getline(in, line))
    if (line.find(",3,\"--method curvature\",1,") != std::string::npos) ++chosen_rows;
  CHECK(chosen_rows == 5);
  // A bad line: one line naming it, exit 64.
  test::write_text(cands, "--method curvature\n\n--radius nope\n");
  std::string err;
  CHECK(test::run_command(exe + " --dataset " + dir + " --folds 2 --candidates " + cands + " 2>&1", &err) == 64);
  CHECK(err.find("line 3") != std::string::npos);
  CHECK(test::run_command(exe + " --dataset " + dir + " --folds 6 --candidates " + cands + " 2>/dev/null") == 64);
  CHECK(test::run_command(exe + " --dataset " + dir + " --folds 1 --candidates " + cands + " 2>/dev/null") == 64);
}

TEST_CASE("meshsal-eval --train-fusion --choose-cue-ridge: the choice printed, made again in every fold, and refusals") {
  const std::string exe = test::app("meshsal-eval");
  if (!fs::exists(exe)) {
    WARN("SKIPPED: meshsal-eval is not built");
    return;
  }
  const std::string dir = synthetic_dataset("cv_choose", abs_curvature);
  const std::string w = (fs::path(test::temp_dir()) / "w_choose.txt").string();
  const std::string base = exe + " -q --dataset " + dir + " --train-fusion " + w;
  std::string out;
  REQUIRE(test::run_command(base + " --cue-ridge protrusion=1,coarse_protrusion=1 --choose-cue-ridge 0,1e9 --folds 5",
                            &out) == 0);
  CHECK(out.find("the cue ridge chosen on all 5 meshes by a 5-fold inner cross-validation") != std::string::npos);
  const bool zero = out.find("| 0 |") != std::string::npos, big = out.find("| 1e+09 |") != std::string::npos;
  CHECK((zero && big));
  CHECK(out.find(" | cue ridge | fusion LCC |") != std::string::npos);
  CHECK(out.find("| 5 | m4 | ") != std::string::npos);
  CHECK(read_fusion_weights(w).size() == kFusionCues);
  // The values of the cues it names: without --cue-ridge there is nothing to choose.
  std::string err;
  CHECK(test::run_command(base + " --choose-cue-ridge 0,1 2>&1", &err) == 64);
  CHECK(err.find("name them with --cue-ridge") != std::string::npos);
}

TEST_CASE("the protocol on ../shared/data: the baselines' feature-point scores and a 2-fold CV") {
  const std::string data = test::shared_data();
  MESHSAL_REQUIRE_DATA(data);
  if (!fs::is_directory(data + "/gaze/meshes") || !fs::is_directory(data + "/featurepoints/vts")) {
    WARN("SKIPPED: ../shared/data/gaze or featurepoints is absent, test not run");
    return;
  }
  const auto fp = featurepoint_dataset(data + "/featurepoints", data + "/meshes");
  CHECK(fp.size() == 11);
  const auto gaze = gaze_dataset(data + "/gaze");
  CHECK(gaze.size() == 14);
  std::vector<CandidateScores> scores;
  for (auto m : {SaliencyMethod::Curvature, SaliencyMethod::Lee2005}) {
    const auto fpe = evaluate_feature_points(fp, method(m));
    for (auto& e : fpe) CHECK(e.misplaced == 0);  // the .vts positions are their vertices'
    scores.push_back(candidate_scores(evaluate_gaze(gaze, method(m)), fpe));
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / double(v.size());
  };
  // An independent scorer: |H| 0.687 / 0.498, Lee 2005 0.739 / 0.558 (docs/evaluation.md).
  CHECK(mean(scores[0].fp_percentile) == Approx(0.687).margin(0.002));
  CHECK(mean(scores[0].fp_top) == Approx(0.498).margin(0.002));
  CHECK(mean(scores[1].fp_percentile) == Approx(0.739).margin(0.002));
  CHECK(mean(scores[1].fp_top) == Approx(0.558).margin(0.002));
  // The gaze means of docs/evaluation.md.
  CHECK(mean(scores[0].lcc) == Approx(0.089).margin(0.001));
  CHECK(mean(scores[1].lcc) == Approx(0.053).margin(0.001));
  CrossValidationOptions o;
  o.folds = 2;
  const auto r = cross_validate(scores, o);
  REQUIRE(r.per_fold.size() == 2);
  for (const auto& f : r.per_fold) CHECK(f.test.size() == 7);
  CHECK(r.pooled.lcc == Approx((r.per_fold[0].held_out[r.per_fold[0].chosen].lcc +
                                r.per_fold[1].held_out[r.per_fold[1].chosen].lcc) / 2));
}
