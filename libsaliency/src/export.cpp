#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>
#include <meshsal/version.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <ostream>

namespace meshsal {

std::vector<double> source_values(const Mesh& mesh, const std::string& name) {
  const std::size_t n = source_vertex_count(mesh);
  std::vector<double> out(n);
  OpenMesh::VPropHandleT<float> hf;
  OpenMesh::VPropHandleT<double> hd;
  OpenMesh::VPropHandleT<int> hi;
  if (mesh.get_property_handle(hf, name)) {
    for (std::size_t i = 0; i < n; ++i) out[i] = mesh.property(hf, Mesh::VertexHandle(int(i)));
  } else if (mesh.get_property_handle(hd, name)) {
    for (std::size_t i = 0; i < n; ++i) out[i] = mesh.property(hd, Mesh::VertexHandle(int(i)));
  } else if (mesh.get_property_handle(hi, name)) {
    for (std::size_t i = 0; i < n; ++i) out[i] = mesh.property(hi, Mesh::VertexHandle(int(i)));
  } else if (auto t = props::stored_type(mesh, props::Entity::Vertex, name)) {
    throw InputError("vertex property '" + name + "' is not a number per vertex (type " + *t + ")");
  } else {
    throw InputError("the mesh has no vertex property '" + name + "'");
  }
  return out;
}

void write_values_txt(const std::vector<double>& values, const std::string& path) {
  write_atomically(path, [&](std::ostream& out) {
    std::string buf;
    buf.reserve(values.size() * 12);
    char line[40];
    for (double v : values) {
      const int len = std::isnan(v) ? std::snprintf(line, sizeof line, "nan\n")
                                    : std::snprintf(line, sizeof line, "%.9g\n", v);
      buf.append(line, static_cast<std::size_t>(len));
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  });
}

namespace {
template <class T>
void put(std::string& b, T v) {
  char raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  b.append(raw, sizeof(T));
}
}  // namespace

void write_ply(const Mesh& mesh, const std::string& path, const PlyExport& opt) {
  const std::size_t n = source_vertex_count(mesh);
  std::vector<RGB> colors;
  if (!opt.color_property.empty()) {
    OpenMesh::VPropHandleT<int> hid;
    colors.resize(n);
    if (mesh.get_property_handle(hid, opt.color_property)) {
      std::vector<int> ids(mesh.n_vertices());
      for (auto v : mesh.vertices()) ids[v.idx()] = mesh.property(hid, v);
      std::vector<std::pair<int, int>> edges;
      edges.reserve(mesh.n_edges());
      for (auto e : mesh.edges())
        edges.emplace_back(e.v0().idx(), e.v1().idx());
      const std::vector<RGB> palette = distinct_id_colors(ids, edges);
      for (std::size_t i = 0; i < n; ++i)
        colors[i] = ids[i] >= 0 ? palette[ids[i]] : categorical_color(-1);
    } else {
      const std::vector<double> v = source_values(mesh, opt.color_property);
      double lo = opt.lo, hi = opt.hi;
      if (!(lo < hi)) {
        lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (double x : v)
          if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
        if (!(lo < hi)) hi = lo + 1;
      }
      for (std::size_t i = 0; i < n; ++i) colors[i] = colormap(opt.map, (v[i] - lo) / (hi - lo));
    }
  }
  std::vector<double> quality;
  if (!opt.quality_property.empty()) quality = source_values(mesh, opt.quality_property);

  OpenMesh::VPropHandleT<int> hs;
  const bool mapped = mesh.get_property_handle(hs, props::source_vertex.name);
  auto file_index = [&](Mesh::VertexHandle v) {
    int s = mapped ? mesh.property(hs, v) : v.idx();
    return (s >= 0 && static_cast<std::size_t>(s) < n) ? s : v.idx();
  };

  write_atomically(path, [&](std::ostream& out) {
    std::string h = "ply\nformat ";
    h += opt.binary ? "binary_little_endian" : "ascii";
    h += " 1.0\ncomment written by meshsal ";
    h += version();
    h += "\nelement vertex " + std::to_string(n) + "\nproperty float x\nproperty float y\nproperty float z\n";
    if (!colors.empty()) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    if (!quality.empty()) h += "property float quality\n";
    h += "element face " + std::to_string(mesh.n_faces()) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
    std::string b;
    b.reserve(n * 20 + mesh.n_faces() * 13);
    char line[160];
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& p = mesh.point(Mesh::VertexHandle(static_cast<int>(i)));
      if (opt.binary) {
        put(b, float(p[0])), put(b, float(p[1])), put(b, float(p[2]));
        if (!colors.empty()) b.append(reinterpret_cast<const char*>(colors[i].data()), 3);
        if (!quality.empty()) put(b, float(quality[i]));
      } else {
        int len = std::snprintf(line, sizeof line, "%.9g %.9g %.9g", p[0], p[1], p[2]);
        b.append(line, len);
        if (!colors.empty()) {
          len = std::snprintf(line, sizeof line, " %d %d %d", colors[i][0], colors[i][1], colors[i][2]);
          b.append(line, len);
        }
        if (!quality.empty()) {
          len = std::snprintf(line, sizeof line, " %.9g", quality[i]);
          b.append(line, len);
        }
        b += '\n';
      }
    }
    for (auto f : mesh.faces()) {
      int idx[3], k = 0;
      for (auto v : mesh.fv_range(f)) idx[k++] = file_index(v);
      if (opt.binary) {
        put(b, std::uint8_t(3));
        for (int x : idx) put(b, std::int32_t(x));
      } else {
        int len = std::snprintf(line, sizeof line, "3 %d %d %d\n", idx[0], idx[1], idx[2]);
        b.append(line, len);
      }
    }
    out.write(h.data(), static_cast<std::streamsize>(h.size()));
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
  });
}

}  // namespace meshsal
