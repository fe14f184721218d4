#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include "readers.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/ImporterT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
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
      soup.points[file_index_[vh.idx()]] = Vec3(p[0], p[1], p[2]);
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
    soup.face_start.push_back(static_cast<int>(soup.face_corners.size()));
    soup.face_corners.insert(soup.face_corners.end(), f.begin(), f.end());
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

  detail::PolygonSoup soup;
  std::size_t invalid_faces = 0;

private:
  OpenMesh::VertexHandle record_vertex(const Vec3& p) {
    auto vh = scratch_.new_vertex();
    if (static_cast<std::size_t>(vh.idx()) >= file_index_.size()) file_index_.resize(vh.idx() + 1, -1);
    file_index_[vh.idx()] = static_cast<int>(soup.points.size());
    soup.points.push_back(p);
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
void build_triangle_mesh(const detail::PolygonSoup& rec, Mesh& mesh, ReadReport& rep) {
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
  if (!ok || rec.invalid_faces || rec.soup.face_start.empty()) check_text_numbers(path, in);
  if (!ok) throw InputError(where(path) + ": not a readable ." + fmt + " file");
  if (rec.invalid_faces)
    throw InputError(where(path) + ": " + std::to_string(rec.invalid_faces) +
                     " face(s) refer to vertices that do not exist");
  if (rec.soup.points.empty()) throw InputError(where(path) + ": no vertices (empty or not ." + fmt + ")");
  build_triangle_mesh(rec.soup, mesh, rep);
  if (mesh.n_faces() == 0) check_text_numbers(path, in);
}

// OBJ, OFF and PLY through meshsal's own readers (readers.h), then the triangle mesh.
void read_soup_format(std::string_view bytes, const std::string& path, const std::string& fmt, Mesh& mesh,
                      ReadReport& rep) {
  detail::PolygonSoup soup;
  if (fmt == "obj") detail::read_obj(bytes, where(path), soup);
  else if (fmt == "off") detail::read_off(bytes, where(path), soup);
  else detail::read_ply(bytes, where(path), soup);
  if (soup.points.empty()) throw InputError(where(path) + ": no vertices (empty or not ." + fmt + ")");
  build_triangle_mesh(soup, mesh, rep);
}

bool has_own_reader(const std::string& fmt) { return fmt == "obj" || fmt == "off" || fmt == "ply"; }

// Reads from a string's bytes in place (std::istringstream would copy a file of hundreds of MB).
class BytesBuffer : public std::streambuf {
public:
  explicit BytesBuffer(std::string_view bytes) {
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

void read_om_bytes(std::string_view bytes, const std::string& path, Mesh& mesh, ReadReport& rep) {
  detail::read_om(bytes, where(path), mesh);
  rep.file_vertices = mesh.n_vertices();
  rep.file_faces = mesh.n_faces();
  if (auto h = props::find(mesh, props::format_version)) {
    if (mesh.property(*h) > props::kFormatVersion)
      throw InputError(where(path) + ": written by a newer meshsal (format " +
                       std::to_string(mesh.property(*h)) + ", this one reads up to " +
                       std::to_string(props::kFormatVersion) + ")");
  }
  // The map back to the input file's vertices indexes every per-vertex output: it must be what
  // build_triangle_mesh wrote (the file's vertices first, as themselves; copies after them).
  std::size_t n_source = mesh.n_vertices();
  if (auto h = props::find(mesh, props::source_vertex_count)) {
    const int c = mesh.property(*h);
    if (c < 1 || static_cast<std::size_t>(c) > mesh.n_vertices())
      throw InputError(where(path) + ": mesh property 'meshsal.source_vertex_count' is " + std::to_string(c) +
                       ", the file has " + std::to_string(mesh.n_vertices()) + " vertices");
    n_source = static_cast<std::size_t>(c);
  }
  if (auto h = props::find(mesh, props::source_vertex)) {
    for (auto v : mesh.vertices()) {
      const int s = mesh.property(*h, v);
      const std::size_t i = static_cast<std::size_t>(v.idx());
      if (i < n_source ? s != v.idx() : (s < 0 || static_cast<std::size_t>(s) >= n_source))
        throw InputError(where(path) + ": vertex property 'meshsal.source_vertex' is " + std::to_string(s) +
                         " at vertex " + std::to_string(i) + " (the file's " + std::to_string(n_source) +
                         " vertices map to themselves, copies to one of them)");
    }
  } else {
    if (n_source != mesh.n_vertices())
      throw InputError(where(path) + ": mesh property 'meshsal.source_vertex_count' is " + std::to_string(n_source) +
                       " but the vertex property 'meshsal.source_vertex' is missing");
    // An .om that meshsal did not write: its vertices are the source vertices.
    auto hs = props::get_or_add(mesh, props::source_vertex);
    for (auto v : mesh.vertices()) mesh.property(hs, v) = v.idx();
  }
  for (auto v : mesh.vertices())
    if (mesh.is_isolated(v)) ++rep.isolated_vertices;
}

// The whole stream: in one read when it can tell its size (a file, a string), else in blocks that
// double from 64 KB (a character iterator is several times slower on 100 MB; one large zeroed
// block per read is slow on small inputs).
std::string slurp(std::istream& in) {
  std::string bytes;
  const std::istream::pos_type start = in.tellg();
  if (start != std::istream::pos_type(-1) && in.seekg(0, std::ios::end)) {
    const std::istream::pos_type end = in.tellg();
    in.seekg(start);
    if (end != std::istream::pos_type(-1) && end >= start && in) {
      bytes.resize(static_cast<std::size_t>(end - start));
      in.read(&bytes[0], static_cast<std::streamsize>(bytes.size()));
      bytes.resize(static_cast<std::size_t>(in.gcount()));
      if (in.bad()) throw IOError("read failed");
      // a stream that grew meanwhile: read the rest in blocks below
    }
  }
  in.clear(in.rdstate() & std::ios::badbit);
  std::size_t block = std::size_t(1) << 16;
  while (in) {
    const std::size_t old = bytes.size();
    bytes.resize(old + block);
    in.read(&bytes[old], static_cast<std::streamsize>(block));
    bytes.resize(old + static_cast<std::size_t>(in.gcount()));
    block = std::min(block * 2, std::size_t(1) << 26);
  }
  if (in.bad()) throw IOError("read failed");
  return bytes;
}

// A regular file's bytes, mapped read-only (no copy, no zero-filled buffer: at 100 MB the page
// faults of a fresh buffer cost more than the parsing); other files (pipes, devices) are read.
class FileBytes {
public:
  explicit FileBytes(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw IOError(path + ": cannot open (" + std::strerror(errno) + ")");
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        map_ = p;
        size_ = static_cast<std::size_t>(st.st_size);
      }
    }
    ::close(fd);
    if (!map_) {
      std::ifstream f(path, std::ios::binary);
      if (!f) throw IOError(path + ": cannot open (" + std::strerror(errno) + ")");
      copy_ = slurp(f);
    }
  }
  ~FileBytes() {
    if (map_) ::munmap(map_, size_);
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  std::string_view view() const {
    return map_ ? std::string_view(static_cast<const char*>(map_), size_) : std::string_view(copy_);
  }

private:
  void* map_ = nullptr;
  std::size_t size_ = 0;
  std::string copy_;
};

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
  } else if (has_own_reader(format)) {
    read_soup_format(slurp(in), "-", format, mesh, rep);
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
    f.close();
    const FileBytes bytes(path);
    read_om_bytes(bytes.view(), path, mesh, rep);
  } else if (has_own_reader(fmt)) {
    f.close();
    const FileBytes bytes(path);
    read_soup_format(bytes.view(), path, fmt, mesh, rep);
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
