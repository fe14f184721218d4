#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include "readers.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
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

std::string where(const std::string& path) { return path == "-" ? "stdin" : path; }

void check_points(const Mesh& mesh, const std::string& path) {
  for (auto v : mesh.vertices()) {
    const Vec3& p = mesh.point(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw InputError(where(path) + ": vertex " + std::to_string(v.idx()) +
                       " has a non-finite coordinate");
  }
}

// Builds the triangle mesh from the file's polygons (a reader's PolygonSoup).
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

// OBJ, OFF, PLY and STL through meshsal's own readers (readers.h), then the triangle mesh.
void read_soup_format(std::string_view bytes, const std::string& path, const std::string& fmt, Mesh& mesh,
                      ReadReport& rep) {
  detail::PolygonSoup soup;
  if (fmt == "obj") detail::read_obj(bytes, where(path), soup);
  else if (fmt == "off") detail::read_off(bytes, where(path), soup);
  else if (fmt == "stl") detail::read_stl(bytes, where(path), soup);
  else detail::read_ply(bytes, where(path), soup);
  if (soup.points.empty()) throw InputError(where(path) + ": no vertices (empty or not ." + fmt + ")");
  build_triangle_mesh(soup, mesh, rep);
}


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

namespace {
// A file's bytes in a format with a reader (has_extension_reader), then the checks every read ends with.
void read_bytes(std::string_view bytes, const std::string& path, const std::string& fmt, Mesh& mesh,
                ReadReport* report) {
  ReadReport rep;
  rep.format = fmt;
  if (fmt == "om") read_om_bytes(bytes, path, mesh, rep);
  else read_soup_format(bytes, path, fmt, mesh, rep);
  finish_read(path, mesh);
  if (report) *report = rep;
}
}  // namespace

void read_mesh(std::istream& in, const std::string& format, Mesh& mesh, ReadReport* report) {
  quiet_openmesh();
  if (!has_extension_reader(format)) throw InputError("unsupported input format '" + format + "'");
  read_bytes(slurp(in), "-", format, mesh, report);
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
  const FileBytes bytes(path);
  if (bytes.view().empty()) throw InputError(path + ": empty file");
  read_bytes(bytes.view(), path, fmt, mesh, report);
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
