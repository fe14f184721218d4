// meshsal-inspect FILE: mesh statistics and every property; --dump NAME writes one line per element.
#include "cli.h"

#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>

#include <OpenMesh/Core/Utils/Property.hh>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>

namespace {
using namespace meshsal;

struct Stats {
  std::size_t count = 0, components = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
  std::size_t non_finite = 0;
  std::set<long long> distinct;
  bool integral = false;
  void add(double v) {
    ++components;
    if (!std::isfinite(v)) {
      ++non_finite;
      return;
    }
    lo = std::min(lo, v), hi = std::max(hi, v), sum += v;
    if (integral && distinct.size() <= 100000) distinct.insert(static_cast<long long>(v));
  }
};

// Calls f(value_as_doubles) for each element of a property of a known type; false if unknown.
template <class F>
bool visit(const OpenMesh::BaseProperty* bp, std::size_t limit, F&& f, bool* integral = nullptr,
           std::string* text = nullptr) {
  auto scalar = [&](auto* p, bool is_int) {
    if (!p) return false;
    if (integral) *integral = is_int;
    for (std::size_t i = 0; i < std::min(limit, p->n_elements()); ++i) f(std::vector<double>{double((*p)[i])});
    return true;
  };
  if (scalar(dynamic_cast<const OpenMesh::PropertyT<int>*>(bp), true)) return true;
  if (scalar(dynamic_cast<const OpenMesh::PropertyT<unsigned int>*>(bp), true)) return true;
  if (scalar(dynamic_cast<const OpenMesh::PropertyT<float>*>(bp), false)) return true;
  if (scalar(dynamic_cast<const OpenMesh::PropertyT<double>*>(bp), false)) return true;
  if (scalar(dynamic_cast<const OpenMesh::PropertyT<char>*>(bp), true)) return true;
  if (scalar(dynamic_cast<const OpenMesh::PropertyT<unsigned char>*>(bp), true)) return true;
  auto vec = [&](auto* p) {
    if (!p) return false;
    if (integral) *integral = false;
    for (std::size_t i = 0; i < std::min(limit, p->n_elements()); ++i) {
      std::vector<double> v;
      for (auto x : (*p)[i]) v.push_back(double(x));
      f(v);
    }
    return true;
  };
  if (vec(dynamic_cast<const OpenMesh::PropertyT<std::vector<float>>*>(bp))) return true;
  if (vec(dynamic_cast<const OpenMesh::PropertyT<std::vector<double>>*>(bp))) return true;
  if (vec(dynamic_cast<const OpenMesh::PropertyT<std::vector<int>>*>(bp))) return true;
  if (vec(dynamic_cast<const OpenMesh::PropertyT<OpenMesh::Vec3f>*>(bp))) return true;
  if (vec(dynamic_cast<const OpenMesh::PropertyT<OpenMesh::Vec3d>*>(bp))) return true;
  if (vec(dynamic_cast<const OpenMesh::PropertyT<OpenMesh::Vec2f>*>(bp))) return true;
  if (auto* p = dynamic_cast<const OpenMesh::PropertyT<std::string>*>(bp)) {
    if (text && p->n_elements()) *text = (*p)[0];
    return true;
  }
  return false;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void describe_property(const OpenMesh::BaseProperty* bp, const char* entity, std::size_t limit) {
  if (!bp || bp->name().rfind("<", 0) == 0 || bp->name().rfind("v:", 0) == 0 ||
      bp->name().rfind("h:", 0) == 0 || bp->name().rfind("e:", 0) == 0 || bp->name().rfind("f:", 0) == 0)
    return;  // OpenMesh's internal properties
  Stats st;
  std::string text;
  bool integral = false;
  std::size_t width = 0;
  bool known = visit(bp, limit, [&](const std::vector<double>& v) {
    ++st.count;
    width = std::max(width, v.size());
    for (double x : v) st.add(x);
  }, &integral, &text);
  if (integral) {
    // second pass with distinct counting enabled
    st = Stats();
    st.integral = true;
    visit(bp, limit, [&](const std::vector<double>& v) {
      ++st.count;
      for (double x : v) st.add(x);
    });
  }
  std::cout << "  " << entity << " " << bp->name() << "  type=" << bp->internal_type_name();
  if (!known) {
    std::cout << "  (type not decoded)\n";
    return;
  }
  if (std::string(entity) == "mesh" && !text.empty()) {
    std::cout << "  value=" << text << "\n";
    return;
  }
  std::cout << "  count=" << st.count;
  if (width > 1) std::cout << "  length=" << width;
  if (st.components > st.non_finite)
    std::cout << "  min=" << fmt(st.lo) << "  max=" << fmt(st.hi)
              << "  mean=" << fmt(st.sum / double(st.components - st.non_finite));
  if (st.non_finite) std::cout << "  non-finite=" << st.non_finite;
  if (st.integral) std::cout << "  distinct=" << st.distinct.size();
  std::cout << "\n";
}

const OpenMesh::BaseProperty* find_named(const Mesh& m, const std::string& name, std::string& entity) {
  auto search = [&](auto b, auto e) -> const OpenMesh::BaseProperty* {
    for (auto it = b; it != e; ++it)
      if (*it && (*it)->name() == name) return *it;
    return nullptr;
  };
  if (auto* p = search(m.vprops_begin(), m.vprops_end())) return entity = "vertex", p;
  if (auto* p = search(m.fprops_begin(), m.fprops_end())) return entity = "face", p;
  if (auto* p = search(m.mprops_begin(), m.mprops_end())) return entity = "mesh", p;
  return nullptr;
}

std::string names_present(const Mesh& m) {
  std::string s;
  auto add = [&](auto b, auto e) {
    for (auto it = b; it != e; ++it)
      if (*it && (*it)->name().rfind("meshsal.", 0) == 0) s += (s.empty() ? "" : ", ") + (*it)->name();
  };
  add(m.vprops_begin(), m.vprops_end());
  add(m.fprops_begin(), m.fprops_end());
  add(m.mprops_begin(), m.mprops_end());
  return s.empty() ? "none" : s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Prints a mesh's statistics and every property it carries (entity, type, count,\n"
               "min/max/mean, distinct ids), or with --dump one line per element of one property.",
               "meshsal-inspect"};
  std::string input, dump;
  bool all_vertices = false;
  cli::CommonOptions common;
  app.add_option("FILE", input, "Mesh to inspect (.om .obj .off .ply .stl), - for .om on stdin")->required();
  app.add_option("--dump", dump, "Write one line per element of this property to stdout "
                                 "(vector values separated by spaces)");
  app.add_flag("--all-vertices", all_vertices,
               "With --dump of a vertex property: every mesh vertex, including copies made at "
               "non-manifold spots (default: the input file's vertices, in its order)");
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    Mesh mesh;
    ReadReport rep;
    read_mesh(input, mesh, &rep);
    const std::size_t n_source = source_vertex_count(mesh);
    if (!dump.empty()) {
      std::string entity;
      const OpenMesh::BaseProperty* bp = find_named(mesh, dump, entity);
      if (!bp) throw InputError("no property '" + dump + "' (present: " + names_present(mesh) + ")");
      const std::size_t limit = entity == "vertex" && !all_vertices ? n_source : SIZE_MAX;
      std::ostringstream out;
      out.precision(9);
      std::string text;
      bool ok = visit(bp, limit, [&](const std::vector<double>& v) {
        for (std::size_t i = 0; i < v.size(); ++i) out << (i ? " " : "") << v[i];
        out << "\n";
      }, nullptr, &text);
      if (!ok) throw InputError("property '" + dump + "' has a type meshsal-inspect cannot print (" +
                                bp->internal_type_name() + ")");
      if (!text.empty()) out << text << "\n";
      std::cout << out.str();
      std::cout.flush();
      return;
    }
    std::size_t boundary = 0, isolated = 0;
    for (auto e : mesh.edges()) boundary += mesh.is_boundary(e);
    for (auto v : mesh.vertices()) isolated += mesh.is_isolated(v);
    std::cout << input << ": " << rep.format << "\n"
              << "  vertices " << mesh.n_vertices() << " (input file: " << n_source << ")\n"
              << "  faces " << mesh.n_faces() << "  edges " << mesh.n_edges()
              << "  boundary edges " << boundary << "  isolated vertices " << isolated << "\n"
              << "  scale (principal-axes bounding-box diagonal) " << fmt(mesh_scale(mesh))
              << "  area " << fmt(surface_area(mesh)) << "\n";
    if (rep.format != "om")
      std::cout << "  read: " << rep.file_faces << " faces in file, " << rep.polygons_split
                << " polygons split, " << rep.degenerate_dropped << " degenerate dropped, "
                << rep.nonmanifold_faces << " non-manifold faces given own vertices\n";
    std::cout << "properties:\n";
    const std::size_t all = SIZE_MAX;
    for (auto it = mesh.vprops_begin(); it != mesh.vprops_end(); ++it) describe_property(*it, "vertex", all);
    for (auto it = mesh.fprops_begin(); it != mesh.fprops_end(); ++it) describe_property(*it, "face", all);
    for (auto it = mesh.eprops_begin(); it != mesh.eprops_end(); ++it) describe_property(*it, "edge", all);
    for (auto it = mesh.mprops_begin(); it != mesh.mprops_end(); ++it) describe_property(*it, "mesh", all);
  });
}
