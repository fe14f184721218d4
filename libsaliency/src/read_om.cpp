// read_om.cpp: meshsal's own reader of OpenMesh `.om` files (readers.h).
//
// Why not OpenMesh's reader: Debian builds it with assertions on, it trusts every count and length
// in the file (a vector property whose length reads 4294967295 allocates 16 GB; a chunk header
// with a wrong dimension aborts), and it copies the halfedge connectivity as it stands, so that a
// flipped byte in a `next` index later sends a circulator round for ever. This reader checks every
// count, length and index against the bytes before it uses it, never trusts the file's
// connectivity (each face's corners are taken from its halfedge loop, and the mesh is rebuilt with
// add_face, so it is consistent by construction), and restores only the custom properties of the
// types meshsal uses.
//
// The format (OpenMesh 9 writes version 2.2; 1.0-2.1 are read too), all little-endian:
//   header: 'O' 'M' kind('T'|'Q'|'P') version(major << 5 | minor) n_vertices n_faces n_edges (u32)
//   chunks: u16 header (bit 1 named, bits 2-4 entity, 5-8 type, 9 signed, 10 float, 11-13 dim-1,
//           14-15 size code), [u8 length + name], then the data:
//     standard (pos, normal, texcoord, status, color): count * dim * scalar size bytes
//     topology: vertex -> halfedge, face -> halfedge (one integer each), halfedge pairs (next,
//               to_vertex, face for both halfedges of an edge); before 2.0, faces as corner lists
//     custom: [u8 length + type name] (from 2.2), u32 block size, the block
//   a sentinel chunk (entity 7) ends the file.
#include "readers.h"

#include <meshsal/error.h>
#include <meshsal/properties.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstring>
#include <limits>

namespace meshsal {
namespace detail {
namespace {

enum Entity : unsigned { kVertex = 0, kMesh = 1, kFace = 2, kEdge = 4, kHalfedge = 6, kSentinel = 7 };
enum Type : unsigned { kPos = 0, kNormal = 1, kTexcoord = 2, kStatus = 3, kColor = 4, kCustom = 6,
                       kTopology = 7 };

constexpr unsigned version(unsigned major, unsigned minor) { return major << 5 | minor; }

struct ChunkHeader {
  bool named;
  unsigned entity, type, is_float, dim, size_code;
  // bytes of one scalar: integers 1, 2, 4, 8; floats 4, 8, 16
  std::size_t scalar_bytes() const { return is_float ? std::size_t(4) << size_code : std::size_t(1) << size_code; }
};

// A cursor over the file's bytes: every read checks what is left and names what it was reading.
class Cursor {
public:
  Cursor(std::string_view bytes, const std::string& where) : bytes_(bytes), where_(where) {}

  std::size_t left() const { return bytes_.size() - pos_; }
  std::size_t pos() const { return pos_; }
  const char* here() const { return bytes_.data() + pos_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(where_ + ": unreadable .om file: " + what);
  }
  void need(std::size_t n, const char* what) const {
    if (n > left()) fail(std::string("truncated ") + what + " (needs " + std::to_string(n) +
                         " bytes, " + std::to_string(left()) + " left)");
  }
  void skip(std::size_t n, const char* what) { need(n, what); pos_ += n; }

  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, here(), sizeof(T));  // the format is little-endian, as is every target here
    pos_ += sizeof(T);
    return v;
  }
  // an integer stored in 1, 2, 4 or 8 bytes, signed or not (topology chunks)
  std::int64_t get_int(std::size_t nbytes, bool is_signed, const char* what) {
    switch (nbytes) {
      case 1: return is_signed ? std::int64_t(get<std::int8_t>(what)) : std::int64_t(get<std::uint8_t>(what));
      case 2: return is_signed ? std::int64_t(get<std::int16_t>(what)) : std::int64_t(get<std::uint16_t>(what));
      case 4: return is_signed ? std::int64_t(get<std::int32_t>(what)) : std::int64_t(get<std::uint32_t>(what));
      default: {
        const std::uint64_t u = get<std::uint64_t>(what);
        return u > std::uint64_t(std::numeric_limits<std::int64_t>::max()) ? -1 : std::int64_t(u);
      }
    }
  }
  std::int32_t get_id(std::size_t nbytes, const char* what) {
    const std::int64_t v = get_int(nbytes, true, what);
    return v < INT32_MIN || v > INT32_MAX ? -2 : static_cast<std::int32_t>(v);
  }
  std::string get_name(const char* what) {  // u8 length + bytes
    const std::size_t n = get<std::uint8_t>(what);
    need(n, what);
    std::string s(here(), n);
    pos_ += n;
    return s;
  }

private:
  std::string_view bytes_;
  const std::string& where_;
  std::size_t pos_ = 0;
};

ChunkHeader parse_chunk_header(std::uint16_t v) {
  ChunkHeader h;
  h.named = (v >> 1) & 1u;
  h.entity = (v >> 2) & 7u;
  h.type = (v >> 5) & 15u;
  h.is_float = (v >> 10) & 1u;
  h.dim = ((v >> 11) & 7u) + 1;
  h.size_code = (v >> 14) & 3u;
  return h;
}

const char* entity_word(unsigned e) {
  switch (e) {
    case kVertex: return "vertex";
    case kMesh: return "mesh";
    case kFace: return "face";
    case kEdge: return "edge";
    case kHalfedge: return "halfedge";
    default: return "unknown-entity";
  }
}

// count * per-element bytes, refused when it does not fit in what is left (and never overflows)
std::size_t checked_size(const Cursor& c, std::size_t count, std::size_t per, const char* what) {
  if (per != 0 && count > c.left() / per)
    c.fail(std::string(what) + ": " + std::to_string(count) + " elements of " + std::to_string(per) +
           " bytes do not fit in the " + std::to_string(c.left()) + " bytes left");
  return count * per;
}

// What the custom chunks hold before they are attached to the mesh (the mesh is built last).
struct CustomBlock {
  unsigned entity;
  std::string name, type;
  std::string_view data;
};

struct OmContent {
  unsigned kind = 'T', ver = 0;
  std::size_t n_vertices = 0, n_faces = 0, n_edges = 0;
  std::vector<Vec3> points;
  bool have_points = false;
  // version >= 2.0: halfedge connectivity; before: corner lists
  // indices as stored (ids outside int32 become -2: out of range for every check)
  std::vector<std::int32_t> he_next, he_to, he_face, face_he, vertex_he;
  std::vector<int> face_start, face_corners;
  bool have_halfedges = false, have_face_topology = false;
  std::vector<CustomBlock> custom;
};

// The types meshsal's properties use (OpenMesh's type identifiers). Others are skipped.
bool restorable_type(const std::string& t) {
  return t == "int32_t" || t == "uint32_t" || t == "float" || t == "double" || t == "std::string" ||
         t == "std::vector<float>" || t == "std::vector<double>" || t == "std::vector<int32_t>";
}

// Before 2.2 custom chunks carry no type name: meshsal's own properties have the contract's type.
std::string contract_type(unsigned entity, const std::string& name) {
  for (const auto& p : props::contract()) {
    if (p.name != name) continue;
    const bool match = (entity == kVertex && p.entity == "vertex") ||
                       (entity == kFace && p.entity == "face") || (entity == kMesh && p.entity == "mesh");
    if (!match) return "";
    if (p.type_name == std::string("int32")) return "int32_t";
    if (p.type_name == std::string("float")) return "float";
    if (p.type_name == std::string("string")) return "std::string";
    if (p.type_name == std::string("float[25]")) return "std::vector<float>";
  }
  if (entity == kMesh && name.rfind("meshsal.run.", 0) == 0) return "std::string";
  return "";
}

void read_standard_chunk(Cursor& c, const ChunkHeader& h, OmContent& om) {
  std::size_t count = 0;
  switch (h.entity) {
    case kVertex: count = om.n_vertices; break;
    case kFace: count = om.n_faces; break;
    case kEdge: count = om.n_edges; break;
    case kHalfedge: count = 2 * om.n_edges; break;
    case kMesh: count = 1; break;
    default: c.fail("chunk of unknown entity " + std::to_string(h.entity));
  }
  if (h.entity == kVertex && h.type == kPos) {
    if (h.dim != 3 || !h.is_float || h.size_code > 1)
      c.fail("vertex positions are not 3 floats or 3 doubles");
    if (om.have_points) c.fail("two vertex position chunks");
    const std::size_t s = h.size_code == 0 ? 4 : 8;
    checked_size(c, om.n_vertices, 3 * s, "vertex positions");
    om.points.resize(om.n_vertices);
    for (auto& p : om.points) {
      if (s == 4) {
        for (int k = 0; k < 3; ++k) p[k] = c.get<float>("vertex positions");
      } else {
        for (int k = 0; k < 3; ++k) p[k] = c.get<double>("vertex positions");
      }
    }
    om.have_points = true;
    return;
  }
  if (h.type == kPos && h.entity != kVertex) c.fail(std::string(entity_word(h.entity)) + " chunk of positions");
  // normals, texture coordinates, status, colours: meshsal has no use for them; skipped by size
  c.skip(checked_size(c, count, h.dim * h.scalar_bytes(), "attribute chunk"), "attribute chunk");
}

void read_topology_chunk(Cursor& c, const ChunkHeader& h, OmContent& om) {
  const std::size_t ib = std::size_t(1) << h.size_code;  // integer bytes
  switch (h.entity) {
    case kVertex:  // vertex -> outgoing halfedge (-1: isolated)
      if (!om.vertex_he.empty()) c.fail("two vertex topology chunks");
      checked_size(c, om.n_vertices, ib, "vertex topology");
      om.vertex_he.resize(om.n_vertices);
      for (auto& vh : om.vertex_he) vh = c.get_id(ib, "vertex topology");
      return;
    case kFace:
      if (om.have_face_topology) c.fail("two face topology chunks");
      om.have_face_topology = true;
      if (om.ver >= version(2, 0)) {
        checked_size(c, om.n_faces, ib, "face topology");
        om.face_he.resize(om.n_faces);
        for (auto& f : om.face_he) f = c.get_id(ib, "face topology");
      } else {
        // corner lists: 3 ('T'), 4 ('Q') or a u16 count ('P') corners of ib bytes each
        const std::size_t fixed = om.kind == 'T' ? 3 : om.kind == 'Q' ? 4 : 0;
        checked_size(c, om.n_faces, fixed ? fixed * ib : 2 + 3 * ib, "face topology");
        om.face_start.reserve(om.n_faces);
        for (std::size_t f = 0; f < om.n_faces; ++f) {
          const std::size_t n = fixed ? fixed : c.get<std::uint16_t>("face corner count");
          checked_size(c, n, ib, "face corners");
          om.face_start.push_back(static_cast<int>(om.face_corners.size()));
          for (std::size_t k = 0; k < n; ++k) {
            const std::int64_t v = c.get_int(ib, false, "face corners");
            if (v < 0 || static_cast<std::uint64_t>(v) >= om.n_vertices)
              c.fail("face " + std::to_string(f) + " refers to vertex " + std::to_string(v) + ", the file has " +
                     std::to_string(om.n_vertices));
            om.face_corners.push_back(static_cast<int>(v));
          }
        }
      }
      return;
    case kHalfedge: {
      if (om.have_halfedges) c.fail("two halfedge topology chunks");
      om.have_halfedges = true;
      const std::size_t nh = 2 * om.n_edges;
      checked_size(c, nh, 3 * ib, "halfedge topology");
      om.he_next.resize(nh);
      om.he_to.resize(nh);
      om.he_face.resize(nh);
      for (std::size_t i = 0; i < nh; ++i) {
        om.he_next[i] = c.get_id(ib, "halfedge topology");
        om.he_to[i] = c.get_id(ib, "halfedge topology");
        om.he_face[i] = c.get_id(ib, "halfedge topology");
      }
      return;
    }
    default:
      c.fail(std::string(entity_word(h.entity)) + " topology chunk");
  }
}

void read_custom_chunk(Cursor& c, const ChunkHeader& h, const std::string& name, OmContent& om) {
  std::string type;
  if (om.ver > version(2, 1)) type = c.get_name("property type name");
  const std::size_t block = c.get<std::uint32_t>("property block size");
  c.need(block, "property data");
  CustomBlock b{h.entity, name, type, std::string_view(c.here(), block)};
  c.skip(block, "property data");
  // meshsal keeps its own properties; others (another tool's, or anonymous) are not read
  if (name.rfind("meshsal.", 0) != 0) return;
  if (h.entity != kVertex && h.entity != kFace && h.entity != kMesh) return;
  if (b.type.empty()) b.type = contract_type(h.entity, name);
  if (!restorable_type(b.type)) return;
  for (const auto& o : om.custom)
    if (o.entity == b.entity && o.name == b.name)
      c.fail(std::string(entity_word(h.entity)) + " property '" + name + "' stored twice");
  om.custom.push_back(b);
}

void parse(std::string_view bytes, const std::string& where, OmContent& om) {
  Cursor c(bytes, where);
  if (bytes.size() < 16 || bytes[0] != 'O' || bytes[1] != 'M')
    throw InputError(where + ": not an .om file (bad header)");
  c.skip(2, "header");
  om.kind = c.get<std::uint8_t>("header");
  om.ver = c.get<std::uint8_t>("header");
  if (om.kind != 'T' && om.kind != 'Q' && om.kind != 'P')
    c.fail("unknown mesh kind '" + std::string(1, static_cast<char>(om.kind)) + "'");
  if (om.ver > version(2, 2))
    c.fail("format version " + std::to_string(om.ver >> 5) + "." + std::to_string(om.ver & 31) +
           " is newer than this reader's 2.2");
  om.n_vertices = c.get<std::uint32_t>("header");
  om.n_faces = c.get<std::uint32_t>("header");
  om.n_edges = c.get<std::uint32_t>("header");
  // ids are int in OpenMesh: counts beyond that are not a mesh it could have written
  if (om.n_vertices > std::size_t(INT32_MAX / 2) || om.n_faces > std::size_t(INT32_MAX / 2) ||
      om.n_edges > std::size_t(INT32_MAX / 4))
    c.fail("header declares " + std::to_string(om.n_vertices) + " vertices, " + std::to_string(om.n_faces) +
           " faces, " + std::to_string(om.n_edges) + " edges");

  while (true) {
    if (c.left() == 0) c.fail("truncated (no end-of-file chunk)");
    const ChunkHeader h = parse_chunk_header(c.get<std::uint16_t>("chunk header"));
    if (h.entity == kSentinel) break;
    std::string name;
    if (h.named) name = c.get_name("property name");
    switch (h.type) {
      case kPos: case kNormal: case kTexcoord: case kStatus: case kColor:
        read_standard_chunk(c, h, om);
        break;
      case kTopology:
        read_topology_chunk(c, h, om);
        break;
      case kCustom:
        read_custom_chunk(c, h, name, om);
        break;
      default:
        c.fail("chunk of unknown type " + std::to_string(h.type) + " at byte " + std::to_string(c.pos() - 2));
    }
  }
  if (c.left() != 0) c.fail(std::to_string(c.left()) + " bytes after the end-of-file chunk");
  if (!om.have_points) c.fail("no vertex positions");
  if (om.ver >= version(2, 0) && om.n_faces > 0 && (!om.have_halfedges || !om.have_face_topology))
    c.fail("no face connectivity");
  if (om.ver < version(2, 0) && om.n_faces > 0 && !om.have_face_topology) c.fail("no faces");
}

// Each face's corners from its halfedge loop (version 2): the loop must close, stay on the face
// and visit distinct vertices; its first corner is the target of the face's halfedge, which is
// the order add_face was given (it stores the halfedge that ends at the first corner).
void corners_from_halfedges(const OmContent& om, const std::string& where, std::vector<int>& start,
                            std::vector<int>& corners) {
  const std::int64_t nh = static_cast<std::int64_t>(om.he_next.size());
  const std::int64_t nv = static_cast<std::int64_t>(om.n_vertices);
  auto bad = [&](std::size_t f, const std::string& what) {
    throw InputError(where + ": unreadable .om file: face " + std::to_string(f) + " " + what);
  };
  start.reserve(om.n_faces);
  corners.reserve(3 * om.n_faces);
  for (std::size_t f = 0; f < om.n_faces; ++f) {
    start.push_back(static_cast<int>(corners.size()));
    const std::int64_t h0 = om.face_he[f];
    std::int64_t h = h0;
    std::size_t steps = 0;
    do {
      if (h < 0 || h >= nh) bad(f, "has halfedge " + std::to_string(h) + " of " + std::to_string(nh));
      if (om.he_face[h] != static_cast<std::int64_t>(f)) bad(f, "has a halfedge loop that leaves it");
      const std::int64_t v = om.he_to[h];
      if (v < 0 || v >= nv) bad(f, "refers to vertex " + std::to_string(v) + " of " + std::to_string(nv));
      corners.push_back(static_cast<int>(v));
      if (++steps > static_cast<std::size_t>(nh)) bad(f, "has a halfedge loop that does not close");
      h = om.he_next[h];
    } while (h != h0);
    if (steps < 3) bad(f, "has fewer than 3 corners");
  }
}

template <class T>
bool fixed_block(const CustomBlock& b, std::size_t n, std::vector<T>& out) {
  if (b.data.size() != n * sizeof(T)) return false;
  out.resize(n);
  if (n) std::memcpy(out.data(), b.data.data(), n * sizeof(T));
  return true;
}

// n values that each store a count (Len) and that many Elem (OpenMesh's std::vector<Elem> and
// std::string), filling the block exactly; false when a count reaches past it.
template <class Len, class Elem, class Value>
bool counted_block(const CustomBlock& b, std::size_t n, std::vector<Value>& out) {
  out.resize(n);
  std::size_t pos = 0;
  for (Value& v : out) {
    if (b.data.size() - pos < sizeof(Len)) return false;
    Len len;
    std::memcpy(&len, b.data.data() + pos, sizeof(Len));
    pos += sizeof(Len);
    if (len > (b.data.size() - pos) / sizeof(Elem)) return false;
    v.resize(len);
    if (len) std::memcpy(&v[0], b.data.data() + pos, len * sizeof(Elem));
    pos += len * sizeof(Elem);
  }
  return pos == b.data.size();
}

// Adds a persistent property of type T on the block's entity and fills it from `values`.
template <class T>
void attach(Mesh& mesh, const CustomBlock& b, std::vector<T>& values) {
  auto fill = [&](auto handle, auto range) {
    mesh.add_property(handle, b.name);
    auto& prop = props::property_object(mesh, handle);
    prop.set_persistent(true);
    std::size_t i = 0;
    for (auto e : range) mesh.property(handle, e) = std::move(values[i++]);
  };
  if (b.entity == kVertex) {
    OpenMesh::VPropHandleT<T> h;
    fill(h, mesh.vertices());
  } else if (b.entity == kFace) {
    OpenMesh::FPropHandleT<T> h;
    fill(h, mesh.faces());
  } else {
    OpenMesh::MPropHandleT<T> h;
    mesh.add_property(h, b.name);
    mesh.mproperty(h).set_persistent(true);
    mesh.property(h) = std::move(values[0]);
  }
}

void restore_custom(const OmContent& om, const std::string& where, bool faces_kept, Mesh& mesh) {
  for (const CustomBlock& b : om.custom) {
    if (b.entity == kFace && !faces_kept) continue;  // polygons were split: face ids changed
    const std::size_t n = b.entity == kVertex ? om.n_vertices : b.entity == kFace ? om.n_faces : 1;
    bool ok = false;
    auto restore = [&](auto& values, bool good) {
      ok = good;
      if (ok) attach(mesh, b, values);
    };
    if (b.type == "int32_t") { std::vector<std::int32_t> v; restore(v, fixed_block(b, n, v)); }
    else if (b.type == "uint32_t") { std::vector<std::uint32_t> v; restore(v, fixed_block(b, n, v)); }
    else if (b.type == "float") { std::vector<float> v; restore(v, fixed_block(b, n, v)); }
    else if (b.type == "double") { std::vector<double> v; restore(v, fixed_block(b, n, v)); }
    else if (b.type == "std::string") { std::vector<std::string> v; restore(v, counted_block<std::uint16_t, char>(b, n, v)); }
    else if (b.type == "std::vector<float>") { std::vector<std::vector<float>> v; restore(v, counted_block<std::uint32_t, float>(b, n, v)); }
    else if (b.type == "std::vector<double>") { std::vector<std::vector<double>> v; restore(v, counted_block<std::uint32_t, double>(b, n, v)); }
    else if (b.type == "std::vector<int32_t>") { std::vector<std::vector<std::int32_t>> v; restore(v, counted_block<std::uint32_t, std::int32_t>(b, n, v)); }
    if (!ok)
      throw InputError(where + ": unreadable .om file: " + entity_word(b.entity) + " property '" + b.name +
                       "' (" + b.type + ") does not match its " + std::to_string(b.data.size()) +
                       " bytes for " + std::to_string(n) + " elements");
  }
}


// The file's halfedge connectivity of a triangle mesh, checked to be one OpenMesh could have made
// (every index in range; `next` a permutation that keeps to its face and chains the halfedges'
// vertices; each face a 3-loop; each vertex one fan whose stored outgoing halfedge is a boundary
// one where the vertex has any), then copied as it stands: the same mesh as OpenMesh reads, halfedge
// for halfedge, without add_face's cost. False when it is not a triangle mesh (polygons: the caller
// rebuilds through add_face); InputError when it is corrupt.
bool copy_triangle_connectivity(OmContent& om, const std::string& where, Mesh& mesh) {
  const std::int64_t nh = static_cast<std::int64_t>(om.he_next.size());
  const std::int64_t nv = static_cast<std::int64_t>(om.n_vertices);
  const std::int64_t nf = static_cast<std::int64_t>(om.n_faces);
  auto bad = [&](const std::string& what) {
    throw InputError(where + ": unreadable .om file: corrupt connectivity (" + what + ")");
  };
  const auto& next = om.he_next;
  const auto& to = om.he_to;
  const auto& face = om.he_face;
  auto from = [&](std::int64_t h) -> std::int64_t { return to[h ^ 1]; };
  for (std::int64_t h = 0; h < nh; ++h) {
    if (to[h] < 0 || to[h] >= nv) bad("halfedge " + std::to_string(h) + " ends at vertex " + std::to_string(to[h]));
    if (next[h] < 0 || next[h] >= nh) bad("halfedge " + std::to_string(h) + " is followed by " + std::to_string(next[h]));
    if (face[h] < -1 || face[h] >= nf) bad("halfedge " + std::to_string(h) + " is on face " + std::to_string(face[h]));
  }
  std::vector<std::uint8_t> has_prev(static_cast<std::size_t>(nh), 0);
  std::int64_t on_faces = 0;
  for (std::int64_t h = 0; h < nh; ++h) {
    if (to[h] == from(h)) bad("edge " + std::to_string(h / 2) + " joins a vertex to itself");
    const std::int64_t n = next[h];
    if (has_prev[n]++) bad("halfedge " + std::to_string(n) + " follows two halfedges");
    if (from(n) != to[h] || face[n] != face[h]) bad("halfedge " + std::to_string(h) + " is not followed along its face");
    on_faces += face[h] >= 0;
  }
  if (on_faces != 3 * nf) {
    // not 3 halfedges a face: polygons (rebuilt by the caller) or corrupt
    if (om.kind == 'T') bad(std::to_string(on_faces) + " halfedges on " + std::to_string(nf) + " triangles");
    return false;
  }
  for (std::int64_t f = 0; f < nf; ++f) {
    const std::int64_t h = om.face_he[f];
    if (h < 0 || h >= nh || face[h] != f) bad("face " + std::to_string(f) + " has halfedge " + std::to_string(h));
    if (next[next[next[h]]] != h) {
      if (om.kind == 'T') bad("face " + std::to_string(f) + " is not a triangle");
      return false;
    }
  }
  // vertices: the stored outgoing halfedge, and one fan each (an orbit of h -> next(opposite(h)))
  std::vector<std::int64_t> degree(static_cast<std::size_t>(nv), 0);
  std::vector<std::uint8_t> on_boundary(static_cast<std::size_t>(nv), 0);
  for (std::int64_t h = 0; h < nh; ++h) {
    ++degree[from(h)];
    if (face[h] < 0) on_boundary[from(h)] = 1;
  }
  if (om.vertex_he.size() != om.n_vertices) bad("no vertex connectivity");
  for (std::int64_t v = 0; v < nv; ++v) {
    const std::int64_t h0 = om.vertex_he[v];
    if (degree[v] == 0) {
      if (h0 != -1) bad("isolated vertex " + std::to_string(v) + " has halfedge " + std::to_string(h0));
      continue;
    }
    if (h0 < 0 || h0 >= nh || from(h0) != v) bad("vertex " + std::to_string(v) + " has halfedge " + std::to_string(h0));
    if (on_boundary[v] && face[h0] >= 0) bad("boundary vertex " + std::to_string(v) + " starts inside");
    std::int64_t h = h0, k = 0;
    do {
      h = next[h ^ 1];
      ++k;
    } while (h != h0 && k <= degree[v]);
    if (k != degree[v]) bad("vertex " + std::to_string(v) + " is not a single fan (non-manifold)");
  }

  mesh.clear();
  mesh.reserve(om.points.size(), om.he_next.size() / 2, om.face_he.size());  // sizes of what was read
  for (std::int64_t v = 0; v < nv; ++v) mesh.add_vertex(om.points[v]);
  for (std::int64_t e = 0; e < nh / 2; ++e)
    mesh.new_edge(Mesh::VertexHandle(static_cast<int>(to[2 * e + 1])), Mesh::VertexHandle(static_cast<int>(to[2 * e])));
  for (std::int64_t f = 0; f < nf; ++f) mesh.new_face();
  for (std::int64_t h = 0; h < nh; ++h) {
    const Mesh::HalfedgeHandle hh(static_cast<int>(h));
    mesh.set_next_halfedge_handle(hh, Mesh::HalfedgeHandle(static_cast<int>(next[h])));
    mesh.set_face_handle(hh, Mesh::FaceHandle(static_cast<int>(face[h])));
  }
  for (std::int64_t f = 0; f < nf; ++f)
    mesh.set_halfedge_handle(Mesh::FaceHandle(static_cast<int>(f)), Mesh::HalfedgeHandle(static_cast<int>(om.face_he[f])));
  for (std::int64_t v = 0; v < nv; ++v)
    mesh.set_halfedge_handle(Mesh::VertexHandle(static_cast<int>(v)), Mesh::HalfedgeHandle(static_cast<int>(om.vertex_he[v])));
  return true;
}

// Polygon files and files before 2.0: the faces' corner lists, through add_face (fans).
bool rebuild_through_add_face(const std::vector<int>& start, const std::vector<int>& corners,
                              const OmContent& om, const std::string& where, Mesh& mesh) {
  mesh.clear();
  // the header's edge and face counts are not checked on this path: reserve what was read
  mesh.reserve(om.points.size(), corners.size(), corners.size());
  for (const Vec3& p : om.points) mesh.add_vertex(p);
  bool faces_kept = true;
  std::vector<Mesh::VertexHandle> tri(3);
  for (std::size_t f = 0; f < start.size(); ++f) {
    const std::size_t b = start[f], e = f + 1 < start.size() ? start[f + 1] : corners.size();
    if (e - b != 3) faces_kept = false;
    if (e - b < 3) throw InputError(where + ": unreadable .om file: face " + std::to_string(f) + " has fewer than 3 corners");
    for (std::size_t k = b + 1; k + 1 < e; ++k) {
      tri[0] = Mesh::VertexHandle(corners[b]);
      tri[1] = Mesh::VertexHandle(corners[k]);
      tri[2] = Mesh::VertexHandle(corners[k + 1]);
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || !mesh.add_face(tri).is_valid())
        throw InputError(where + ": unreadable .om file: face " + std::to_string(f) +
                         " does not fit a manifold triangle mesh (its connectivity is corrupt)");
    }
  }
  return faces_kept;
}

}  // namespace

void read_om(std::string_view bytes, const std::string& where, Mesh& mesh) {
  OmContent om;
  parse(bytes, where, om);
  bool faces_kept = true;
  if (om.ver >= version(2, 0) && om.n_faces > 0 && copy_triangle_connectivity(om, where, mesh)) {
    // copied as it stands
  } else if (om.ver >= version(2, 0)) {
    std::vector<int> start, corners;
    corners_from_halfedges(om, where, start, corners);
    faces_kept = rebuild_through_add_face(start, corners, om, where, mesh);
  } else {
    faces_kept = rebuild_through_add_face(om.face_start, om.face_corners, om, where, mesh);
  }
  restore_custom(om, where, faces_kept, mesh);
}

}  // namespace detail
}  // namespace meshsal
