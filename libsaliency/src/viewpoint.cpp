#include <meshsal/viewpoint.h>

#include <meshsal/error.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include "raster.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

namespace meshsal {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kFrameMargin = 1.05;   // as meshsal::render frames the bounding sphere
constexpr double kMinStepDeg = 0.25;    // the pattern search stops below this step
constexpr int kMaxRounds = 40;          // ... or after this many rounds

using Triangle = std::array<int, 3>;

/// What every view of one mesh shares.
struct Scene {
  const Vec3* points = nullptr;
  std::size_t n_vertices = 0;
  std::vector<Triangle> triangles;
  std::vector<double> face_value;  ///< m_f: mean of the face's vertex values (non-finite: 0)
  Vec3 center = Vec3(0, 0, 0);
  double radius = 0.0;             ///< bounding radius about center
  double total = 0.0;              ///< Σ m_f · area_f
};

Scene make_scene(const Mesh& mesh, const std::vector<double>* map) {
  Scene s;
  s.points = mesh.points();
  s.n_vertices = mesh.n_vertices();
  RenderFrame frame = render_frame(mesh, "viewpoint");  // the faces and sphere render frames
  s.triangles = std::move(frame.triangles);
  s.center = frame.center, s.radius = frame.radius;
  if (map) {
    if (map->size() != s.n_vertices)
      throw InputError("viewpoint: the map has " + std::to_string(map->size()) +
                       " values for a mesh of " + std::to_string(s.n_vertices) + " vertices");
    auto value = [&](int v) { return std::isfinite((*map)[v]) ? (*map)[v] : 0.0; };
    s.face_value.resize(s.triangles.size());
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
      const Triangle& t = s.triangles[f];
      s.face_value[f] = (value(t[0]) + value(t[1]) + value(t[2])) / 3.0;
      const double area =
          0.5 * ((s.points[t[1]] - s.points[t[0]]) % (s.points[t[2]] - s.points[t[0]])).norm();
      s.total += s.face_value[f] * area;
    }
  }
  return s;
}

// ---- the id buffer (raster.h: the triangle walk render.cpp uses, fixed point 1/256 sample) ----

using detail::kSub;

/// x rounded to the nearest integer, halves away from zero (std::lround's value, |x| < 2^30),
/// inline: llround is a library call, and the projection makes two per vertex and view.
std::int32_t round_to_int(double x) {
  const double r = std::trunc(x + (x < 0 ? -0.5 : 0.5));
  return static_cast<std::int32_t>(r);
}

struct ScreenVertex {
  std::int32_t x, y;  ///< fixed-point sample coordinates
  float q;            ///< height towards the eye (larger is nearer)
};

struct Buffers {
  std::vector<ScreenVertex> screen;
  std::vector<float> near;
  std::vector<std::int32_t> id;
};

/// Samples per mesh unit of the orthographic id buffer.
double buffer_scale(const Scene& s, int res) { return 0.5 * res / (kFrameMargin * s.radius); }

/// Draws the face ids seen from the view into b.id (-1: background).
void draw_ids(const Scene& s, const View& cam, int res, Buffers& b) {
  const double scale = buffer_scale(s, res), half = 0.5 * res;
  b.screen.resize(s.n_vertices);
  for (std::size_t i = 0; i < s.n_vertices; ++i) {
    const Vec3 d = s.points[i] - s.center;
    const double sx = half + scale * (d | cam.right), sy = half - scale * (d | cam.up);
    // Vertices without a face may lie anywhere (even be non-finite): never drawn, kept in range.
    const bool ok = std::abs(sx) < (1 << 22) && std::abs(sy) < (1 << 22);
    b.screen[i].x = ok ? round_to_int(sx * kSub) : 0;
    b.screen[i].y = ok ? round_to_int(sy * kSub) : 0;
    b.screen[i].q = ok ? static_cast<float>(d | cam.eye) : 0.0f;
  }
  const std::size_t n = static_cast<std::size_t>(res) * res;
  b.near.assign(n, -std::numeric_limits<float>::infinity());
  b.id.assign(n, -1);
  const std::int32_t W = res, H = res;
  for (std::size_t f = 0; f < s.triangles.size(); ++f) {
    const Triangle& t = s.triangles[f];
    const ScreenVertex* a = &b.screen[t[0]];
    const ScreenVertex* p = &b.screen[t[1]];
    const ScreenVertex* c = &b.screen[t[2]];
    detail::TriangleSamples ts;
    if (!detail::triangle_samples(a, p, c, W, H, ts)) continue;
    const double inv_area = 1.0 / static_cast<double>(ts.area);
    const double q0 = a->q, q1 = p->q, q2 = c->q;
    const std::int32_t fid = static_cast<std::int32_t>(f);
    ts.for_each([&](std::int32_t i, std::int32_t j, std::int64_t w0, std::int64_t w1, std::int64_t w2) {
      const float q = static_cast<float>((w0 * q0 + w1 * q1 + w2 * q2) * inv_area);
      const std::size_t k = static_cast<std::size_t>(j) * W + static_cast<std::size_t>(i);
      if (!(q > b.near[k])) return;  // a tie keeps the face drawn first
      b.near[k] = q;
      b.id[k] = fid;
    });
  }
}

double score(const Scene& s, const View& cam, int res, Buffers& b) {
  draw_ids(s, cam, res, b);
  double sum = 0.0;
  for (std::int32_t f : b.id)
    if (f >= 0) sum += s.face_value[f];
  const double scale = buffer_scale(s, res);
  return sum / (scale * scale);
}

/// Scores every view, in parallel; each by one thread, so the values do not depend on the count.
std::vector<double> score_all(const Scene& s, const std::vector<View>& cams, int res) {
  std::vector<double> out(cams.size(), 0.0);
  const int n = static_cast<int>(cams.size());
#pragma omp parallel if (n > 1)
  {
    Buffers b;
#pragma omp for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) out[i] = score(s, cams[i], res, b);
  }
  return out;
}

void check_options(const ViewpointOptions& o) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw OptionError("viewpoint: " + what);
  };
  require(o.candidates >= 1 && o.candidates <= 100000, "candidates must be in [1, 100000]");
  require(o.resolution >= 16 && o.resolution <= 4096, "resolution must be in [16, 4096]");
  require(o.top >= 1 && o.top <= 64, "top must be in [1, 64]");
  require(std::isfinite(o.min_angle) && o.min_angle >= 0 && o.min_angle < 180,
          "min_angle must be in [0, 180) degrees");
}

Vec3 unit(const Vec3& v) {
  const double len = v.norm();
  if (!(len > 0) || !std::isfinite(len)) throw OptionError("viewpoint: a view direction must be a non-zero finite vector");
  return v / len;
}

/// A tangent basis at d (unit): t1 = unit(d × a), a the axis least aligned with d (ties: lower
/// index), t2 = d × t1.
void tangent_basis(const Vec3& d, Vec3& t1, Vec3& t2) {
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(d[i]) < std::abs(d[k])) k = i;
  Vec3 a(0, 0, 0);
  a[k] = 1;
  t1 = (d % a).normalized();
  t2 = d % t1;
}

std::string format_degrees(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", x);
  return text;
}

bool far_enough(const Vec3& e, const std::vector<View>& chosen, double min_angle) {
  for (const View& v : chosen)
    if (angle_degrees(e, v.eye) < min_angle) return false;
  return true;
}

}  // namespace

std::vector<double> vertex_map(const Mesh& mesh, const std::string& property) {
  std::vector<double> values(mesh.n_vertices());
  OpenMesh::VPropHandleT<float> hf;
  if (mesh.get_property_handle(hf, property)) {
    for (auto v : mesh.vertices()) values[v.idx()] = mesh.property(hf, v);
    return values;
  }
  OpenMesh::VPropHandleT<double> hd;
  if (mesh.get_property_handle(hd, property)) {
    for (auto v : mesh.vertices()) values[v.idx()] = mesh.property(hd, v);
    return values;
  }
  if (auto t = props::stored_type(mesh, props::Entity::Vertex, property))
    throw InputError("vertex property '" + property + "' is not a float per vertex (type " + *t +
                     "), it cannot be a saliency map");
  std::string names;
  for (auto it = mesh.vprops_begin(); it != mesh.vprops_end(); ++it) {
    if (!*it || (*it)->name().rfind("v:", 0) == 0 || (*it)->name().rfind("<", 0) == 0) continue;
    names += (names.empty() ? "" : ", ") + (*it)->name();
  }
  throw InputError("the mesh has no vertex property '" + property +
                   "' (vertex properties present: " + (names.empty() ? "none" : names) + ")");
}

double angle_degrees(const Vec3& a, const Vec3& b) {
  const double la = a.norm(), lb = b.norm();
  if (!(la > 0) || !(lb > 0)) return 0.0;
  // atan2 of |a × b| and a · b: accurate at small and large angles alike
  return std::atan2((a % b).norm(), a | b) / kDeg;
}

std::vector<Vec3> fibonacci_sphere(int n) {
  if (n < 1) throw OptionError("viewpoint: a Fibonacci sphere needs at least 1 point");
  std::vector<Vec3> out(static_cast<std::size_t>(n));
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * i;
    out[static_cast<std::size_t>(i)] = Vec3(r * std::cos(phi), r * std::sin(phi), z);
  }
  return out;
}

View view_of(const Vec3& eye_in, UpAxis up_axis) {
  const Vec3 e = unit(eye_in);
  const Vec3 U = up_vector(up_axis);
  const Vec3 R = (up_axis == UpAxis::PosX || up_axis == UpAxis::NegX) ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
  const Vec3 F = R % U;
  const double el = std::asin(std::clamp(e | U, -1.0, 1.0));
  const double az = std::abs(std::cos(el)) < 1e-9 ? 0.0 : std::atan2(e | R, e | F);
  View v;
  v.azimuth = az / kDeg;
  v.elevation = std::clamp(el / kDeg, -90.0, 90.0);
  // meshsal::render's camera for these angles (render.cpp, make_camera), so that the picture is
  // the view that was scored
  const double a = v.azimuth * kDeg, b = v.elevation * kDeg;
  v.eye = std::cos(b) * (std::cos(a) * F + std::sin(a) * R) + std::sin(b) * U;
  v.right = std::cos(a) * R - std::sin(a) * F;
  v.up = v.eye % v.right;
  return v;
}

RenderOptions render_options_for(const View& view, RenderOptions base, UpAxis up) {
  base.views = 1;
  base.azimuth = view.azimuth;
  base.elevation = view.elevation;
  base.up = up;
  return base;
}

std::vector<double> visible_saliency(const Mesh& mesh, const std::vector<double>& map,
                                     const std::vector<Vec3>& eyes, const ViewpointOptions& o) {
  check_options(o);
  const Scene s = make_scene(mesh, &map);
  std::vector<View> cams;
  cams.reserve(eyes.size());
  for (const Vec3& e : eyes) cams.push_back(view_of(e, o.up));
  return score_all(s, cams, o.resolution);
}

std::vector<std::uint8_t> visible_vertices(const Mesh& mesh, const Vec3& eye,
                                           const ViewpointOptions& o) {
  check_options(o);
  const Scene s = make_scene(mesh, nullptr);
  Buffers b;
  draw_ids(s, view_of(eye, o.up), o.resolution, b);
  std::vector<std::uint8_t> seen(s.n_vertices, 0);
  for (std::int32_t f : b.id)
    if (f >= 0)
      for (int v : s.triangles[static_cast<std::size_t>(f)]) seen[static_cast<std::size_t>(v)] = 1;
  return seen;
}

ViewpointResult best_views(const Mesh& mesh, const std::vector<double>& map,
                           const ViewpointOptions& o) {
  check_options(o);
  const Scene s = make_scene(mesh, &map);
  ViewpointResult result;
  result.center = s.center;
  result.radius = s.radius;
  result.total_saliency = s.total;
  if (std::all_of(s.face_value.begin(), s.face_value.end(), [](double x) { return x == 0.0; }))
    log_warning("viewpoint: the map is 0 on every face, every view scores 0");

  const std::vector<Vec3> dirs = fibonacci_sphere(o.candidates);
  std::vector<View> cams;
  cams.reserve(dirs.size());
  for (const Vec3& d : dirs) cams.push_back(view_of(d, o.up));
  const std::vector<double> scores = score_all(s, cams, o.resolution);
  result.evaluations += cams.size();
  std::vector<int> order(cams.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] > scores[b]; });

  const double step0 = std::sqrt(4.0 * kPi / o.candidates);
  std::vector<View>& chosen = result.views;
  std::size_t next = 0;  // position in `order` of the next start to consider
  while (static_cast<int>(chosen.size()) < o.top) {
    while (next < order.size() && !far_enough(cams[order[next]].eye, chosen, o.min_angle)) ++next;
    if (next >= order.size()) break;
    const int start = order[next++];
    View best = cams[start];
    best.candidate = start;
    best.visible_saliency = scores[start];
    if (o.refine) {
      double step = step0;
      for (int round = 0; round < kMaxRounds && step >= kMinStepDeg * kDeg; ++round) {
        Vec3 t1, t2;
        tangent_basis(best.eye, t1, t2);
        std::vector<View> around;
        for (int k = 0; k < 8; ++k) {
          const double phi = k * (kPi / 4);
          const Vec3 d = std::cos(step) * best.eye + std::sin(step) * (std::cos(phi) * t1 + std::sin(phi) * t2);
          const View v = view_of(d, o.up);
          if (far_enough(v.eye, chosen, o.min_angle)) around.push_back(v);
        }
        const std::vector<double> sc = score_all(s, around, o.resolution);
        result.evaluations += around.size();
        int arg = -1;
        for (std::size_t k = 0; k < sc.size(); ++k)
          if (sc[k] > (arg < 0 ? best.visible_saliency : sc[static_cast<std::size_t>(arg)]))
            arg = static_cast<int>(k);
        if (arg >= 0) {
          const int cand = best.candidate;
          best = around[static_cast<std::size_t>(arg)];
          best.candidate = cand;
          best.visible_saliency = sc[static_cast<std::size_t>(arg)];
        } else {
          step *= 0.5;
        }
      }
    }
    best.visible_fraction = s.total > 0 ? best.visible_saliency / s.total : 0.0;
    chosen.push_back(best);
  }
  // best first (a later start's refinement may end above an earlier one's; ties keep the order)
  std::stable_sort(chosen.begin(), chosen.end(),
                   [](const View& a, const View& b) { return a.visible_saliency > b.visible_saliency; });
  if (static_cast<int>(chosen.size()) < o.top)
    log_warning("viewpoint: only " + std::to_string(chosen.size()) + " of the " +
                std::to_string(o.top) + " views asked for are " + format_degrees(o.min_angle) +
                " degrees apart among the candidates");
  log_info("viewpoint: " + std::to_string(result.evaluations) + " views scored at " +
           std::to_string(o.resolution) + "x" + std::to_string(o.resolution));
  return result;
}

}  // namespace meshsal
