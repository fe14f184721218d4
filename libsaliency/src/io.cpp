#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/ImporterT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

namespace meshsal {
namespace {

// OpenMesh's own log lines would only duplicate ours, with less context. Called before every
// read and write: some of OpenMesh's code paths enable its streams again.
void quiet_openmesh() {
  omlog().disable();
  omout().disable();
  omerr().disable();
}

bool has_extension_reader(const std::string& fmt) {
  return fmt == "obj" || fmt == "off" || fmt == "ply" || fmt == "stl" || fmt == "om";
}

// A throwaway polygon mesh for OpenMesh's readers: we record the file's vertices and faces as
// they arrive and build the triangle mesh ourselves, so that we decide what happens at degenerate
// and non-manifold faces and keep the file's vertex order.
using ScratchMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

class RecordingImporter : public OpenMesh::IO::ImporterT<ScratchMesh> {
public:
  explicit RecordingImporter(ScratchMesh& m) : ImporterT<ScratchMesh>(m), scratch_(m) {}

  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3f& p) override {
    return record_vertex(Vec3(p[0], p[1], p[2]));
  }
  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3d& p) override { return record_vertex(p); }
  OpenMesh::VertexHandle add_vertex() override { return record_vertex(Vec3(0, 0, 0)); }  // PLY
  void set_point(OpenMesh::VertexHandle vh, const OpenMesh::Vec3f& p) override {
    if (vh.is_valid() && static_cast<std::size_t>(vh.idx()) < file_index_.size() &&
        file_index_[vh.idx()] >= 0)
      points[file_index_[vh.idx()]] = Vec3(p[0], p[1], p[2]);
    ImporterT<ScratchMesh>::set_point(vh, p);
  }
  OpenMesh::FaceHandle add_face(const VHandles& corners) override {
    std::vector<int> f;
    f.reserve(corners.size());
    for (auto vh : corners) {
      int i = -1;
      if (vh.is_valid() && static_cast<std::size_t>(vh.idx()) < file_index_.size())
        i = file_index_[vh.idx()];
      if (i < 0) {
        ++invalid_faces;
        return scratch_.new_face();
      }
      f.push_back(i);
    }
    face_start.push_back(static_cast<int>(face_corners.size()));
    face_corners.insert(face_corners.end(), f.begin(), f.end());
    return scratch_.new_face();  // a valid handle for readers that attach colours to it
  }

  // Face, halfedge and edge attributes are not kept (our faces are built later): ignore them, the
  // scratch faces have no halfedges to attach them to.
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(OpenMesh::FaceHandle, int) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(OpenMesh::FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(OpenMesh::FaceHandle, const OpenMesh::Vec3d&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec4f&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4f&) override {}
  void set_status(OpenMesh::FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_status(OpenMesh::HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void request_face_texcoords2D() override {}

  std::vector<Vec3> points;
  std::vector<int> face_corners, face_start;
  std::size_t invalid_faces = 0;

private:
  OpenMesh::VertexHandle record_vertex(const Vec3& p) {
    auto vh = scratch_.new_vertex();
    if (static_cast<std::size_t>(vh.idx()) >= file_index_.size()) file_index_.resize(vh.idx() + 1, -1);
    file_index_[vh.idx()] = static_cast<int>(points.size());
    points.push_back(p);
    return vh;
  }
  ScratchMesh& scratch_;
  std::vector<int> file_index_;
};

std::string where(const std::string& path) { return path == "-" ? "stdin" : path; }

void check_points(const Mesh& mesh, const std::string& path) {
  for (auto v : mesh.vertices()) {
    const Vec3& p = mesh.point(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw InputError(where(path) + ": vertex " + std::to_string(v.idx()) +
                       " has a non-finite coordinate");
  }
}

// Builds the triangle mesh from recorded polygons.
void build_triangle_mesh(const RecordingImporter& rec, Mesh& mesh, ReadReport& rep) {
  const std::size_t nv = rec.points.size();
  rep.file_vertices = nv;
  rep.file_faces = rec.face_start.size();
  mesh.clear();
  mesh.reserve(nv, 3 * rec.face_corners.size() / 2 + 16, rec.face_corners.size());
  for (const Vec3& p : rec.points) mesh.add_vertex(p);
  std::vector<int> source(nv);
  for (std::size_t i = 0; i < nv; ++i) source[i] = static_cast<int>(i);

  std::vector<int> poly;
  std::vector<Mesh::VertexHandle> tri(3);
  for (std::size_t f = 0; f < rec.face_start.size(); ++f) {
    const int begin = rec.face_start[f];
    const int end = f + 1 < rec.face_start.size() ? rec.face_start[f + 1]
                                                   : static_cast<int>(rec.face_corners.size());
    poly.assign(rec.face_corners.begin() + begin, rec.face_corners.begin() + end);
    // drop consecutive repeats (including last == first), then refuse any other repeat
    poly.erase(std::unique(poly.begin(), poly.end()), poly.end());
    while (poly.size() > 1 && poly.front() == poly.back()) poly.pop_back();
    std::vector<int> sorted = poly;
    std::sort(sorted.begin(), sorted.end());
    if (poly.size() < 3 || std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      ++rep.degenerate_dropped;
      continue;
    }
    if (poly.size() > 3) ++rep.polygons_split;
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      tri[0] = Mesh::VertexHandle(poly[0]);
      tri[1] = Mesh::VertexHandle(poly[k]);
      tri[2] = Mesh::VertexHandle(poly[k + 1]);
      if (mesh.add_face(tri).is_valid()) continue;
      // Non-manifold edge or vertex, or an orientation clash: the face gets its own vertices.
      ++rep.nonmanifold_faces;
      for (auto& vh : tri) {
        const int s = source[vh.idx()];
        const Vec3 p = mesh.point(vh);  // a copy: adding a vertex may move the point array
        vh = mesh.add_vertex(p);
        source.push_back(s);
        ++rep.duplicated_vertices;
      }
      if (!mesh.add_face(tri).is_valid())
        throw InputError("internal: could not add a separated face");  // cannot happen
    }
  }
  for (auto v : mesh.vertices())
    if (static_cast<std::size_t>(v.idx()) < nv && mesh.is_isolated(v)) ++rep.isolated_vertices;

  auto hs = props::get_or_add(mesh, props::source_vertex);
  for (auto v : mesh.vertices()) mesh.property(hs, v) = source[v.idx()];
  auto hc = props::get_or_add(mesh, props::source_vertex_count);
  mesh.property(hc) = static_cast<int>(nv);
}

// OpenMesh's text readers stop at "nan" or "inf" and then report odd things (missing faces,
// faces out of range): name the real problem when the text has such a number.
void check_text_numbers(const std::string& path, std::istream* in) {
  std::string text;
  if (in) {
    in->clear();
    in->seekg(0);
    text.assign(std::istreambuf_iterator<char>(*in), std::istreambuf_iterator<char>());
  } else {
    std::ifstream f(path, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  std::size_t line = 1, start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i < text.size() && text[i] != '\n') continue;
    std::string l = text.substr(start, i - start);
    std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
    std::istringstream words(l);
    for (std::string w; words >> w;) {
      const std::size_t k = w[0] == '-' || w[0] == '+' ? 1 : 0;
      if (w.compare(k, std::string::npos, "nan") == 0 || w.compare(k, std::string::npos, "inf") == 0 ||
          w.compare(k, std::string::npos, "infinity") == 0)
        throw InputError(where(path) + ": line " + std::to_string(line) + " has a non-finite coordinate");
    }
    ++line;
    start = i + 1;
  }
}

void read_non_om(const std::string& path, std::istream* in, const std::string& fmt, Mesh& mesh,
                 ReadReport& rep) {
  ScratchMesh scratch;
  RecordingImporter rec(scratch);
  OpenMesh::IO::Options opt;
  bool ok = false;
  try {
    ok = in ? OpenMesh::IO::IOManager().read(*in, fmt, rec, opt)
            : OpenMesh::IO::IOManager().read(path, rec, opt);
  } catch (const std::exception& e) {
    throw InputError(where(path) + ": not a readable ." + fmt + " file (" + e.what() + ")");
  }
  if (!ok || rec.invalid_faces || rec.face_start.empty()) check_text_numbers(path, in);
  if (!ok) throw InputError(where(path) + ": not a readable ." + fmt + " file");
  if (rec.invalid_faces)
    throw InputError(where(path) + ": " + std::to_string(rec.invalid_faces) +
                     " face(s) refer to vertices that do not exist");
  if (rec.points.empty()) throw InputError(where(path) + ": no vertices (empty or not ." + fmt + ")");
  build_triangle_mesh(rec, mesh, rep);
  if (mesh.n_faces() == 0) check_text_numbers(path, in);
}

// The .om header: 'O','M', mesh kind, version, then n_vertices, n_faces, n_edges (uint32 LE).
void check_om_header(const std::string& bytes, const std::string& path) {
  if (bytes.size() < 16 || bytes[0] != 'O' || bytes[1] != 'M')
    throw InputError(where(path) + ": not an .om file (bad header)");
}

// Reads from a string's bytes in place (std::istringstream would copy a file of hundreds of MB).
class BytesBuffer : public std::streambuf {
public:
  explicit BytesBuffer(const std::string& bytes) {
    char* p = const_cast<char*>(bytes.data());  // only read through the get area
    setg(p, p, p + bytes.size());
  }

protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    char* base = eback();
    char* target = dir == std::ios_base::beg ? base + off : (dir == std::ios_base::cur ? gptr() + off : egptr() + off);
    if (target < base || target > egptr()) return pos_type(off_type(-1));
    setg(base, target, egptr());
    return pos_type(target - base);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode mode) override {
    return seekoff(off_type(pos), std::ios_base::beg, mode);
  }
};

void read_om_bytes(const std::string& bytes, const std::string& path, Mesh& mesh, ReadReport& rep) {
  check_om_header(bytes, path);
  BytesBuffer buffer(bytes);
  std::istream is(&buffer);
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::Custom;
  mesh.clear();
  bool ok = false;
  try {
    ok = OpenMesh::IO::read_mesh(mesh, is, ".om", opt);
  } catch (const std::exception& e) {
    throw InputError(where(path) + ": unreadable .om file (" + e.what() + ")");
  }
  // OpenMesh reports success on some truncated files: the stream must have been consumed in full
  // without a failed read.
  if (!ok || is.bad() || (is.fail() && !is.eof()))
    throw InputError(where(path) + ": unreadable or truncated .om file");
  if (is.eof() && is.fail())
    throw InputError(where(path) + ": truncated .om file");
  rep.file_vertices = mesh.n_vertices();
  rep.file_faces = mesh.n_faces();
  keep_all_properties(mesh);
  if (auto h = props::find(mesh, props::format_version)) {
    if (mesh.property(*h) > props::kFormatVersion)
      throw InputError(where(path) + ": written by a newer meshsal (format " +
                       std::to_string(mesh.property(*h)) + ", this one reads up to " +
                       std::to_string(props::kFormatVersion) + ")");
  }
  if (!props::find(mesh, props::source_vertex)) {
    // An .om that meshsal did not write: its vertices are the source vertices.
    auto hs = props::get_or_add(mesh, props::source_vertex);
    for (auto v : mesh.vertices()) mesh.property(hs, v) = v.idx();
  }
  for (auto v : mesh.vertices())
    if (mesh.is_isolated(v)) ++rep.isolated_vertices;
}

std::string slurp(std::istream& in) {
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void finish_read(const std::string& path, Mesh& mesh) {
  if (mesh.n_vertices() == 0) throw InputError(where(path) + ": no vertices");
  if (mesh.n_faces() == 0) throw InputError(where(path) + ": no faces (meshsal needs a triangle mesh)");
  check_points(mesh, path);
  if (mesh.n_vertices() > static_cast<std::size_t>(INT32_MAX / 2))
    throw InputError(where(path) + ": too many vertices");
}

}  // namespace

std::string format_of(const std::string& path) {
  if (path == "-") return "om";
  auto slash = path.find_last_of('/');
  auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

void read_mesh(std::istream& in, const std::string& format, Mesh& mesh, ReadReport* report) {
  quiet_openmesh();
  ReadReport rep;
  rep.format = format;
  if (format == "om") {
    read_om_bytes(slurp(in), "-", mesh, rep);
  } else if (has_extension_reader(format)) {
    const std::string bytes = slurp(in);
    BytesBuffer buffer(bytes);
    std::istream is(&buffer);
    read_non_om("-", &is, format, mesh, rep);
  } else {
    throw InputError("unsupported input format '" + format + "'");
  }
  finish_read("-", mesh);
  if (report) *report = rep;
}

void read_mesh(const std::string& path, Mesh& mesh, ReadReport* report) {
  quiet_openmesh();
  if (path == "-") {
    std::ios::sync_with_stdio(false);
    if (std::cin.peek() == std::istream::traits_type::eof())
      throw InputError("stdin: empty input (expected .om bytes)");
    read_mesh(std::cin, "om", mesh, report);
    return;
  }
  const std::string fmt = format_of(path);
  if (!has_extension_reader(fmt))
    throw InputError(path + ": unsupported input format '" + (fmt.empty() ? "(none)" : "." + fmt) +
                     "' (expected .obj, .off, .ply, .stl or .om)");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw IOError(path + ": cannot open (" + std::strerror(errno) + ")");
  if (f.peek() == std::ifstream::traits_type::eof()) throw InputError(path + ": empty file");
  ReadReport rep;
  rep.format = fmt;
  if (fmt == "om") {
    read_om_bytes(slurp(f), path, mesh, rep);
  } else {
    f.close();
    read_non_om(path, nullptr, fmt, mesh, rep);
  }
  finish_read(path, mesh);
  if (report) *report = rep;
}

void keep_all_properties(Mesh& mesh) {
  auto mark = [](auto begin, auto end) {
    for (auto it = begin; it != end; ++it)
      if (*it && (*it)->name().rfind("meshsal.", 0) == 0) (*it)->set_persistent(true);
  };
  mark(mesh.vprops_begin(), mesh.vprops_end());
  mark(mesh.fprops_begin(), mesh.fprops_end());
  mark(mesh.eprops_begin(), mesh.eprops_end());
  mark(mesh.hprops_begin(), mesh.hprops_end());
  mark(mesh.mprops_begin(), mesh.mprops_end());
}

void write_mesh(const Mesh& mesh, std::ostream& out) {
  quiet_openmesh();
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::Binary;
  if (!OpenMesh::IO::write_mesh(mesh, out, ".om", opt)) throw IOError("could not encode .om");
}

void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& writer) {
  if (path == "-") {
    std::ios::sync_with_stdio(false);
    writer(std::cout);
    std::cout.flush();
    if (!std::cout) throw IOError("stdout: write failed");
    return;
  }
  auto slash = path.find_last_of('/');
  std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  if (base.empty()) throw IOError(path + ": not a file name");
  std::string tmp = dir + "/." + base + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw IOError(path + ": cannot write (" + std::strerror(errno) + ")");
    try {
      writer(f);
    } catch (...) {
      f.close();
      std::remove(tmp.c_str());
      throw;
    }
    f.flush();
    if (!f) {
      std::remove(tmp.c_str());
      throw IOError(path + ": write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    int e = errno;
    std::remove(tmp.c_str());
    throw IOError(path + ": cannot write (" + std::strerror(e) + ")");
  }
}

void write_mesh(const Mesh& mesh, const std::string& path) {
  const std::string fmt = format_of(path);
  if (fmt != "om")
    throw IOError(path + ": this output keeps the stage's properties only as .om (got '" +
                  (fmt.empty() ? std::string("(no extension)") : "." + fmt) + "')");
  write_atomically(path, [&](std::ostream& out) { write_mesh(mesh, out); });
}

}  // namespace meshsal
