// Tests of the viewing prior (meshsal/prior.h and geometry.h's height_map): closed forms on a
// grid, invariance to translation and scale and the axis turning with the mesh, refusals, the
// record that goes with the map, and the prior on the gaze data of ../shared/data.
#include "helpers.h"

#include <meshsal/baselines.h>
#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/io.h>
#include <meshsal/metrics.h>
#include <meshsal/prior.h>
#include <meshsal/properties.h>
#include <meshsal/smooth.h>

#include <cmath>
#include <filesystem>
#include <limits>

using namespace meshsal;

namespace {

/// A 6×6 grid on [0,1]² (z = 0) whose `meshsal.saliency` is 3 + 2x (min-max normalised: x).
Mesh grid_with_map() {
  Mesh m = test::plane_grid(6);
  auto hs = props::get_or_add(m, props::saliency);
  for (auto v : m.vertices()) m.property(hs, v) = static_cast<float>(3.0 + 2.0 * m.point(v)[0]);
  return m;
}

}  // namespace

TEST_CASE("height_map: the coordinate along the axis mapped onto [0,1], 0 off the surface") {
  Mesh m = test::plane_grid(4, 2.0);  // x, y in [0, 2], z = 0
  const auto iso = m.add_vertex(Vec3(0, 100, 5));  // isolated: neither in the range nor mapped
  const auto hy = height_map(m, UpAxis::PosY), hny = height_map(m, UpAxis::NegY),
             hx = height_map(m, UpAxis::PosX), hz = height_map(m, UpAxis::PosZ);
  REQUIRE(hy.size() == m.n_vertices());
  for (auto v : m.vertices()) {
    const std::size_t i = std::size_t(v.idx());
    if (v == iso) {
      CHECK(hy[i] == 0.0);
      CHECK(hny[i] == 0.0);
      continue;
    }
    CHECK(hy[i] == Approx(m.point(v)[1] / 2.0).margin(1e-15));
    CHECK(hny[i] == Approx(1.0 - m.point(v)[1] / 2.0).margin(1e-15));
    CHECK(hx[i] == Approx(m.point(v)[0] / 2.0).margin(1e-15));
    CHECK(hz[i] == 0.0);  // flat along z: no height anywhere
  }
  CHECK(height_map(Mesh(), UpAxis::PosY).empty());
}

TEST_CASE("height_map ignores translation and scale and turns with the mesh") {
  const Mesh m = test::icosphere(3);
  Mesh t = m;
  // p' = 0.37 R p + (5, -2, 9), R a quarter turn about z that takes +y to -x
  for (auto v : t.vertices()) {
    const Vec3 p = m.point(v);
    t.set_point(v, Vec3(-p[1], p[0], p[2]) * 0.37 + Vec3(5, -2, 9));
  }
  const auto h0 = height_map(m, UpAxis::PosY), h1 = height_map(t, UpAxis::NegX);
  REQUIRE(h0.size() == h1.size());
  for (std::size_t i = 0; i < h0.size(); ++i) CHECK(h1[i] == Approx(h0[i]).margin(1e-12));
  CHECK(parse_up_axis("-x") == UpAxis::NegX);
  CHECK(std::string(up_axis_name(UpAxis::NegZ)) == "-z");
  CHECK(up_vector(UpAxis::NegY) == Vec3(0, -1, 0));
}

TEST_CASE("height_prior mixes the min-max normalised map with the height") {
  for (double w : {0.0, 0.25, 1.0}) {
    Mesh m = grid_with_map();
    const HeightPriorResult r = height_prior(m, {w, UpAxis::PosY});
    CHECK(r.min_value == Approx(3.0));
    CHECK(r.max_value == Approx(5.0));
    CHECK(r.min_height == Approx(0.0).margin(1e-15));
    CHECK(r.max_height == Approx(1.0));
    const auto hs = props::find(m, props::saliency).value();
    for (auto v : m.vertices()) {
      const Vec3 p = m.point(v);
      CHECK(m.property(hs, v) == Approx((1 - w) * p[0] + w * p[1]).margin(1e-6));
    }
    const std::string rec = run_record(m, "prior");
    CHECK(rec.find("\"up\":\"y\"") != std::string::npos);
    CHECK(rec.find("\"prior\":\"height\"") != std::string::npos);
  }
  // another axis, and a constant map: only the prior's share is left
  Mesh m = test::plane_grid(6);
  auto hs = props::get_or_add(m, props::saliency);
  for (auto v : m.vertices()) m.property(hs, v) = 0.7f;
  height_prior(m, {0.5, UpAxis::NegX});
  for (auto v : m.vertices()) CHECK(m.property(hs, v) == Approx(0.5 * (1.0 - m.point(v)[0])).margin(1e-6));
}

TEST_CASE("height_prior refuses a missing or non-finite map and weights outside [0,1]") {
  Mesh bare = test::plane_grid(3);
  try {
    height_prior(bare);
    FAIL("no error");
  } catch (const MissingPropertyError& e) {
    CHECK(e.property() == "meshsal.saliency");
    CHECK(std::string(e.what()).find("meshsal-smooth") != std::string::npos);
  }
  Mesh m = grid_with_map();
  for (double w : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()})
    CHECK_THROWS_AS(height_prior(m, {w, UpAxis::PosY}), OptionError);
  auto hs = props::find(m, props::saliency).value();
  m.property(hs, Mesh::VertexHandle(3)) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(height_prior(m), InputError);
  CHECK(run_record(m, "prior").empty());  // nothing written on a refusal
}

TEST_CASE("the prior's record is dropped when a stage writes a new map") {
  Mesh m = test::icosphere(3);
  curvature_saliency(m);
  height_prior(m);
  CHECK(!run_record(m, "prior").empty());
  CHECK_THROWS_AS(height_prior(m), InputError);  // once: the record describes the map
  curvature_saliency(m);
  CHECK(run_record(m, "prior").empty());
  height_prior(m);
  lee2005(m);
  CHECK(run_record(m, "prior").empty());
  // the smooth stage: one patch, S_f = the height
  height_prior(m);
  auto hp = props::get_or_add(m, props::patch);
  auto hf = props::get_or_add(m, props::saliency_foreground);
  for (auto v : m.vertices()) m.property(hp, v) = 0, m.property(hf, v) = float(m.point(v)[1]);
  smooth(m);
  CHECK(run_record(m, "prior").empty());
  CHECK(!run_record(m, "smooth").empty());
}

TEST_CASE("on the gaze data, height along +y agrees with where people looked") {
  // docs/evaluation.md: over the 14 meshes of ../shared/data/gaze, the height alone scores a mean
  // LCC of 0.107 and AUC of 0.598 (LCC > 0 on 13 meshes); upside down it must be the opposite.
  const std::string d = test::shared_data();
  MESHSAL_REQUIRE_DATA(std::string(
      !d.empty() && std::filesystem::exists(d + "/gaze/per_vertex/vase_fixation_time.txt") ? d : ""));
  const char* names[] = {"bunny", "car",      "dragon",  "fandisk",   "hand", "horse", "igea",
                         "james", "meca",     "michael3", "octopus", "rockerarm", "sofa", "vase"};
  double lcc_up = 0, auc_up = 0, auc_down = 0;
  int positive = 0;
  for (const char* name : names) {
    INFO(name);
    Mesh m;
    read_mesh(d + "/gaze/meshes/" + name + ".obj", m);
    const std::vector<double> gt = read_values_txt(d + "/gaze/per_vertex/" + name + "_fixation_time.txt");
    std::vector<double> up = height_map(m, UpAxis::PosY), down = height_map(m, UpAxis::NegY);
    up.resize(source_vertex_count(m)), down.resize(source_vertex_count(m));  // the file's vertices
    const MetricScores s = score(up, gt);
    lcc_up += s.lcc / 14, auc_up += s.auc / 14, auc_down += auc(down, gt) / 14;
    positive += s.lcc > 0;
  }
  CHECK(lcc_up == Approx(0.107).margin(0.002));
  CHECK(auc_up == Approx(0.598).margin(0.002));
  CHECK(auc_down == Approx(1.0 - auc_up).margin(0.002));
  CHECK(positive >= 13);
}
