#include <meshsal/error.h>
#include <meshsal/geometry.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace meshsal {

UpAxis parse_up_axis(const std::string& name) {
  const std::string bare = name.size() == 2 && name[0] == '+' ? name.substr(1) : name;
  for (UpAxis a : kUpAxes)
    if (bare == up_axis_name(a)) return a;
  throw OptionError("unknown up axis '" + name + "' (x, y, z, -x, -y, -z)");
}

const char* up_axis_name(UpAxis axis) {
  switch (axis) {
    case UpAxis::PosX: return "x";
    case UpAxis::PosY: return "y";
    case UpAxis::PosZ: return "z";
    case UpAxis::NegX: return "-x";
    case UpAxis::NegY: return "-y";
    case UpAxis::NegZ: return "-z";
  }
  return "?";
}

Vec3 up_vector(UpAxis axis) {
  switch (axis) {
    case UpAxis::PosX: return {1, 0, 0};
    case UpAxis::PosY: return {0, 1, 0};
    case UpAxis::PosZ: return {0, 0, 1};
    case UpAxis::NegX: return {-1, 0, 0};
    case UpAxis::NegY: return {0, -1, 0};
    case UpAxis::NegZ: return {0, 0, -1};
  }
  return {0, 1, 0};
}

std::vector<char> in_face(const Mesh& mesh) {
  std::vector<char> a(mesh.n_vertices(), 0);
  for (auto v : mesh.vertices()) a[static_cast<std::size_t>(v.idx())] = !mesh.is_isolated(v);
  return a;
}

void minmax_normalise(std::vector<double>& v, const std::vector<char>& active, double* lo_out,
                      double* hi_out) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (active[i]) lo = std::min(lo, v[i]), hi = std::max(hi, v[i]);
  if (!(hi >= lo)) lo = hi = 0.0;
  if (lo_out) *lo_out = lo;
  if (hi_out) *hi_out = hi;
  const double range = hi - lo;
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = (active[i] && range > 0.0) ? (v[i] - lo) / range : 0.0;
}

std::vector<double> height_map(const Mesh& mesh, UpAxis up, double* lo, double* hi) {
  const Vec3 u = up_vector(up);
  std::vector<double> h(mesh.n_vertices(), 0.0);
  for (auto v : mesh.vertices()) h[static_cast<std::size_t>(v.idx())] = OpenMesh::dot(mesh.point(v), u);
  minmax_normalise(h, in_face(mesh), lo, hi);
  return h;
}

double mesh_scale(const Mesh& mesh) {
  std::vector<char> use(mesh.n_vertices(), 0);
  std::size_t n_used = 0;
  for (auto v : mesh.vertices())
    if (!mesh.is_isolated(v)) use[v.idx()] = 1, ++n_used;
  if (n_used == 0) std::fill(use.begin(), use.end(), 1), n_used = use.size();
  if (n_used == 0) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (auto v : mesh.vertices())
    if (use[v.idx()]) mean += Eigen::Vector3d(mesh.point(v).data());
  mean /= static_cast<double>(n_used);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (auto v : mesh.vertices())
    if (use[v.idx()]) {
      Eigen::Vector3d d = Eigen::Vector3d(mesh.point(v).data()) - mean;
      cov += d * d.transpose();
    }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Matrix3d axes = eig.eigenvectors();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (auto v : mesh.vertices())
    if (use[v.idx()]) {
      Eigen::Vector3d c = axes.transpose() * (Eigen::Vector3d(mesh.point(v).data()) - mean);
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
  return (hi - lo).norm();
}

Vec3 face_area_normal(const Mesh& mesh, Mesh::FaceHandle f) {
  auto h = mesh.halfedge_handle(f);
  const Vec3& a = mesh.point(mesh.from_vertex_handle(h));
  const Vec3& b = mesh.point(mesh.to_vertex_handle(h));
  const Vec3& c = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h)));
  return OpenMesh::cross(b - a, c - a);
}

std::vector<Vec3> vertex_normals(const Mesh& mesh) {
  std::vector<Vec3> n(mesh.n_vertices(), Vec3(0, 0, 0));
  for (auto f : mesh.faces()) {
    const Vec3 fn = face_area_normal(mesh, f);
    for (auto v : mesh.fv_range(f)) n[v.idx()] += fn;
  }
  for (auto& x : n) {
    const double len = x.norm();
    x = (len > 0 && std::isfinite(len)) ? Vec3(x / len) : Vec3(0, 0, 0);
  }
  return n;
}

double surface_area(const Mesh& mesh) {
  double a = 0;
  for (auto f : mesh.faces()) a += 0.5 * face_area_normal(mesh, f).norm();
  return a;
}

std::vector<int> triangle_indices(const Mesh& mesh) {
  std::vector<int> t(3 * mesh.n_faces());
  for (auto f : mesh.faces()) {
    int k = 0;
    for (auto v : mesh.fv_range(f)) t[3 * f.idx() + k++] = v.idx();
  }
  return t;
}

void vertex_rings(const Mesh& mesh, std::vector<int>& start, std::vector<int>& ring) {
  const int n = static_cast<int>(mesh.n_vertices());
  start.assign(static_cast<std::size_t>(n) + 1, 0);
#pragma omp parallel for schedule(static, 4096)
  for (int i = 0; i < n; ++i) start[static_cast<std::size_t>(i) + 1] = static_cast<int>(mesh.valence(Mesh::VertexHandle(i)));
  for (int i = 0; i < n; ++i) start[static_cast<std::size_t>(i) + 1] += start[static_cast<std::size_t>(i)];
  ring.resize(static_cast<std::size_t>(start.back()));
#pragma omp parallel for schedule(static, 4096)
  for (int i = 0; i < n; ++i) {
    int k = start[static_cast<std::size_t>(i)];
    for (auto u : mesh.vv_range(Mesh::VertexHandle(i))) ring[static_cast<std::size_t>(k++)] = u.idx();
  }
}

}  // namespace meshsal
