#include "helpers.h"

#include <meshsal/io.h>

#include <Eigen/Dense>

#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

namespace meshsal::test {

static bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

std::string shared_data() {
  const char* env = std::getenv("MESHSAL_SHARED_DATA");
  std::string d = env && *env ? env : MESHSAL_SHARED_DATA_DEFAULT;
  return exists(d) ? d : "";
}

std::string shared_mesh(const std::string& name) {
  const std::string d = shared_data();
  if (d.empty()) return "";
  const std::string p = d + "/meshes/" + name;
  return exists(p) ? p : "";
}

std::string bundled_mesh() { return std::string(MESHSAL_SOURCE_DIR) + "/data/bunny.obj"; }

std::string temp_dir() {
  static std::string dir;
  if (dir.empty()) {
    char tmpl[] = "/tmp/meshsal-test-XXXXXX";
    char* d = ::mkdtemp(tmpl);
    REQUIRE(d != nullptr);
    dir = d;
  }
  return dir;
}

std::string app(const std::string& name) { return std::string(MESHSAL_APPS_DIR) + "/" + name; }

int run_command(const std::string& cmd, std::string* out) {
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return -1;
  std::string s;
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) s.append(buf, n);
  const int status = ::pclose(p);
  if (out) *out = s;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

Mesh icosphere(int levels, double radius) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto middle = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (auto& tri : f) {
      int a = middle(tri[0], tri[1]), b = middle(tri[1], tri[2]), c = middle(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f.swap(g);
  }
  Mesh m;
  for (auto& p : v) m.add_vertex(p * radius);
  for (auto& tri : f)
    m.add_face(Mesh::VertexHandle(tri[0]), Mesh::VertexHandle(tri[1]), Mesh::VertexHandle(tri[2]));
  return m;
}

Mesh plane_grid(int n, double size) {
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.add_vertex(Vec3(size * i / n, size * j / n, 0));
  auto id = [&](int i, int j) { return Mesh::VertexHandle(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.add_face(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.add_face(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

Mesh dumbbell(int levels) {
  // two unit spheres at x = ±2, joined by a cylinder of radius 0.3 (spheres cut where it meets)
  Mesh s = icosphere(levels);
  Mesh m;
  const double rc = 0.3, cut = std::sqrt(1.0 - rc * rc);
  std::vector<int> map_l(s.n_vertices(), -1), map_r(s.n_vertices(), -1);
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? -1.0 : 1.0;
    auto& map = side == 0 ? map_l : map_r;
    for (auto v : s.vertices()) {
      Vec3 p = s.point(v);
      if (-sign * p[0] > cut - 1e-9) continue;  // inner cap removed
      map[v.idx()] = m.add_vertex(Vec3(p[0] + 2.0 * sign, p[1], p[2])).idx();
    }
    for (auto f : s.faces()) {
      std::vector<Mesh::VertexHandle> fv;
      for (auto v : s.fv_range(f))
        if (map[v.idx()] >= 0) fv.push_back(Mesh::VertexHandle(map[v.idx()]));
      if (fv.size() == 3) m.add_face(fv);
    }
  }
  // bridge: cylinder rings between the two holes, stitched to the nearest hole vertices
  const int ring = 24, rows = 12;
  std::vector<std::vector<int>> rings(rows + 1);
  const double x0 = -2.0 + cut, x1 = 2.0 - cut;
  for (int r = 0; r <= rows; ++r)
    for (int k = 0; k < ring; ++k) {
      double a = 2 * M_PI * k / ring;
      rings[r].push_back(m.add_vertex(Vec3(x0 + (x1 - x0) * r / rows, rc * std::cos(a), rc * std::sin(a))).idx());
    }
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < ring; ++k) {
      int a = rings[r][k], b = rings[r][(k + 1) % ring], c = rings[r + 1][(k + 1) % ring], d = rings[r + 1][k];
      m.add_face(Mesh::VertexHandle(a), Mesh::VertexHandle(d), Mesh::VertexHandle(c));
      m.add_face(Mesh::VertexHandle(a), Mesh::VertexHandle(c), Mesh::VertexHandle(b));
    }
  return m;  // the holes are left open: a shape with boundaries, as real scans have
}

Mesh transformed(const Mesh& m, unsigned seed, double scale, const Vec3& translation) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  const Eigen::Matrix3d R = q.toRotationMatrix();
  Mesh out = m;
  for (auto v : out.vertices()) {
    Eigen::Vector3d p(m.point(v).data());
    Eigen::Vector3d t = scale * (R * p) + Eigen::Vector3d(translation.data());
    out.set_point(v, Vec3(t[0], t[1], t[2]));
  }
  return out;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

}  // namespace meshsal::test
