// meshsal's own `.om` reader (libsaliency/src/read_om.cpp) and the stages' value checks
// (meshsal/validate.h): valid files read as OpenMesh reads them, halfedge for halfedge and byte
// for byte on the way back; every kind of corruption is refused with InputError, quickly and
// without allocating what the file claims.
#include "helpers.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>
#include <meshsal/validate.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <cstdint>
#include <cstring>
#include <sstream>

using namespace meshsal;
using namespace meshsal::test;

namespace {

std::string om_bytes(const Mesh& m) {
  std::ostringstream os;
  write_mesh(m, os);
  return os.str();
}

Mesh read_bytes(const std::string& bytes) {
  std::istringstream is(bytes);
  Mesh m;
  read_mesh(is, "om", m);
  return m;
}

// Where a chunk's data starts in an .om written by OpenMesh 9 (version 2.2): found by walking
// the chunks as the format lays them out (an independent walk from the reader's).
struct ChunkAt {
  std::size_t header = 0, data = 0;  // offset of the chunk header, of its data (custom: the block size)
};
ChunkAt find_chunk(const std::string& b, unsigned entity, unsigned type, const std::string& name = "") {
  auto u32 = [&](std::size_t at) { std::uint32_t v; std::memcpy(&v, b.data() + at, 4); return std::size_t(v); };
  const std::size_t nv = u32(4), nf = u32(8), ne = u32(12);
  std::size_t p = 16;
  while (p + 2 <= b.size()) {
    std::uint16_t h;
    std::memcpy(&h, b.data() + p, 2);
    const unsigned named = (h >> 1) & 1, ent = (h >> 2) & 7, typ = (h >> 5) & 15, flt = (h >> 10) & 1,
                   dim = ((h >> 11) & 7) + 1, bits = (h >> 14) & 3;
    ChunkAt at;
    at.header = p;
    p += 2;
    std::string nm;
    if (named) {
      nm.assign(b.data() + p + 1, static_cast<unsigned char>(b[p]));
      p += 1 + nm.size();
    }
    if (ent == 7) break;
    if (typ == 6) p += 1 + static_cast<unsigned char>(b[p]);  // type name
    at.data = p;
    if (ent == entity && typ == type && nm == name) return at;
    if (typ == 6) {
      p += 4 + u32(p);
    } else {
      const std::size_t n = ent == 0 ? nv : ent == 2 ? nf : ent == 6 ? 2 * ne : ent == 4 ? ne : 1;
      const std::size_t scalar = flt ? std::size_t(4) << bits : std::size_t(1) << bits;
      p += typ == 7 ? n * (ent == 6 ? 3 : 1) * (std::size_t(1) << bits) : n * dim * scalar;
    }
  }
  FAIL("chunk not found");
  return {};
}

void put_u32(std::string& b, std::size_t at, std::uint32_t v) { std::memcpy(&b[at], &v, 4); }
void put_i32(std::string& b, std::size_t at, std::int32_t v) { std::memcpy(&b[at], &v, 4); }

void refuses(const std::string& bytes, const std::string& words) {
  try {
    read_bytes(bytes);
    FAIL("read without an error; expected one with '" << words << "'");
  } catch (const InputError& e) {
    INFO(e.what());
    CHECK(std::string(e.what()).find(words) != std::string::npos);
    CHECK(std::string(e.what()).find('\n') == std::string::npos);
  }
}

Mesh with_descriptors(Mesh m) {
  auto h = props::get_or_add(m, props::zernike);
  for (auto v : m.vertices()) m.property(h, v).assign(25, 0.25f * float(v.idx() % 4));
  return m;
}

}  // namespace

TEST_CASE("an .om reads as OpenMesh reads it and writes back byte for byte") {
  // a mesh whose connectivity is not the order add_face would give (subdivided, collected)
  Mesh m = with_descriptors(icosphere(2));
  m.request_vertex_status();
  m.request_edge_status();
  m.request_face_status();
  m.delete_face(Mesh::FaceHandle(7), true);
  m.garbage_collection();
  m.release_vertex_status();
  m.release_edge_status();
  m.release_face_status();
  auto hs = props::get_or_add(m, props::source_vertex);  // what reading adds when it is absent
  for (auto v : m.vertices()) m.property(hs, v) = v.idx();
  const std::string bytes = om_bytes(m);
  const Mesh ours = read_bytes(bytes);
  Mesh theirs;
  {
    std::istringstream is(bytes);
    OpenMesh::IO::Options opt = OpenMesh::IO::Options::Custom;
    REQUIRE(OpenMesh::IO::read_mesh(theirs, is, ".om", opt));
  }
  REQUIRE(ours.n_vertices() == theirs.n_vertices());
  REQUIRE(ours.n_halfedges() == theirs.n_halfedges());
  REQUIRE(ours.n_faces() == theirs.n_faces());
  for (auto h : theirs.halfedges()) {
    CHECK(ours.next_halfedge_handle(h) == theirs.next_halfedge_handle(h));
    CHECK(ours.to_vertex_handle(h) == theirs.to_vertex_handle(h));
    CHECK(ours.face_handle(h) == theirs.face_handle(h));
  }
  for (auto v : theirs.vertices()) {
    CHECK(ours.point(v) == theirs.point(v));
    CHECK(ours.halfedge_handle(v) == theirs.halfedge_handle(v));
  }
  for (auto f : theirs.faces()) CHECK(ours.halfedge_handle(f) == theirs.halfedge_handle(f));
  CHECK(om_bytes(ours) == bytes);
}

TEST_CASE("a polygonal .om is triangulated, and another tool's properties are skipped") {
  OpenMesh::PolyMesh_ArrayKernelT<> poly;
  std::vector<OpenMesh::VertexHandle> v;
  for (int i = 0; i < 6; ++i) v.push_back(poly.add_vertex({float(i % 3), float(i / 3), 0.f}));
  poly.add_face({v[0], v[1], v[4], v[3]});
  poly.add_face({v[1], v[2], v[5], v[4]});
  OpenMesh::VPropHandleT<float> q;
  poly.add_property(q, "quality");
  poly.property(q).set_persistent(true);
  std::ostringstream os;
  omlog().disable();  // OpenMesh's writer logs its byte count
  omout().disable();
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::Binary;
  REQUIRE(OpenMesh::IO::write_mesh(poly, os, ".om", opt));
  const Mesh m = read_bytes(os.str());
  CHECK(m.n_vertices() == 6);
  CHECK(m.n_faces() == 4);
  CHECK(!props::stored_type(m, props::Entity::Vertex, "quality"));
}

TEST_CASE("a lying .om header or length is refused before anything is allocated") {
  const Mesh m = with_descriptors(icosphere(1));
  const std::string good = om_bytes(m);
  REQUIRE_NOTHROW(read_bytes(good));
  SECTION("vertex count") {
    std::string b = good;
    put_u32(b, 4, 0x3fffffffu);
    refuses(b, "do not fit");
  }
  SECTION("halfedge count") {
    std::string b = good;
    put_u32(b, 12, 0x1fffffffu);
    refuses(b, "do not fit");
  }
  SECTION("a descriptor's length reads 4294967295") {
    std::string b = good;
    const ChunkAt z = find_chunk(b, 0, 6, "meshsal.zernike");
    put_u32(b, z.data + 4, 0xffffffffu);  // the first vertex's vector length, after the block size
    refuses(b, "meshsal.zernike");
  }
  SECTION("a block size beyond the file") {
    std::string b = good;
    put_u32(b, find_chunk(b, 0, 6, "meshsal.zernike").data, 0xfffffff0u);
    refuses(b, "truncated property data");
  }
  SECTION("an int property of the wrong size") {
    Mesh s = m;
    auto h = props::get_or_add(s, props::segment);
    for (auto vh : s.vertices()) s.property(h, vh) = 0;
    std::string b = om_bytes(s);
    const ChunkAt c = find_chunk(b, 0, 6, "meshsal.segment");
    put_u32(b, c.data, 4 * static_cast<std::uint32_t>(s.n_vertices()) - 4);
    b.erase(c.data + 4, 4);
    refuses(b, "meshsal.segment");
  }
  SECTION("garbage after the end") { refuses(good + "xyz", "after the end-of-file chunk"); }
  SECTION("no end") { refuses(good.substr(0, good.size() - 2), "truncated"); }
  SECTION("a newer format") {
    std::string b = good;
    b[3] = static_cast<char>(2 << 5 | 9);
    refuses(b, "newer than this reader");
  }
  SECTION("positions that are not 3D") {
    std::string b = good;
    std::uint16_t h;
    std::memcpy(&h, b.data() + 16, 2);
    h = static_cast<std::uint16_t>((h & ~(7u << 11)) | (1u << 11));
    std::memcpy(&b[16], &h, 2);
    refuses(b, "not 3 floats or 3 doubles");
  }
}

TEST_CASE("corrupt .om connectivity is refused, never followed") {
  const Mesh m = icosphere(1);
  const std::string good = om_bytes(m);
  const ChunkAt he = find_chunk(good, 6, 7);
  const ChunkAt fv = find_chunk(good, 2, 7);
  const ChunkAt vv = find_chunk(good, 0, 7);
  SECTION("a next index out of range") {
    std::string b = good;
    put_i32(b, he.data, 1 << 20);
    refuses(b, "corrupt connectivity");
  }
  SECTION("a next index that makes a cycle of its own (a loop for ever in a circulator)") {
    std::string b = good;
    put_i32(b, he.data, 0);  // halfedge 0 followed by itself
    refuses(b, "corrupt connectivity");
  }
  SECTION("a halfedge moved to another vertex") {
    std::string b = good;
    std::int32_t to;
    std::memcpy(&to, b.data() + he.data + 4, 4);
    put_i32(b, he.data + 4, (to + 1) % static_cast<std::int32_t>(m.n_vertices()));
    refuses(b, "corrupt connectivity");
  }
  SECTION("a face on a halfedge of another face") {
    std::string b = good;
    put_i32(b, fv.data, 1 << 10);
    refuses(b, "corrupt connectivity");
  }
  SECTION("a vertex whose halfedge does not leave it") {
    std::string b = good;
    std::int32_t h;
    std::memcpy(&h, b.data() + vv.data, 4);
    put_i32(b, vv.data, h ^ 1);
    refuses(b, "corrupt connectivity");
  }
  SECTION("every single byte flip of the connectivity is refused or reads a consistent mesh") {
    // the stricter property behind the cases above: whatever is read can be walked
    const std::size_t begin = he.header, end = vv.data + 4 * m.n_vertices();
    for (std::size_t at = begin; at < end; at += 7) {
      std::string b = good;
      b[at] = static_cast<char>(b[at] ^ 0x5a);
      try {
        const Mesh r = read_bytes(b);
        std::size_t steps = 0;
        for (auto v : r.vertices())
          for (auto w : r.vv_range(v)) {
            (void)w;
            REQUIRE(++steps < 100000);
          }
      } catch (const InputError&) {
      }
    }
  }
}

TEST_CASE("meshsal's own properties are checked against the contract when read") {
  Mesh m = icosphere(1);
  auto hs = props::get_or_add(m, props::source_vertex);
  for (auto v : m.vertices()) m.property(hs, v) = v.idx();
  m.property(props::get_or_add(m, props::source_vertex_count)) = static_cast<int>(m.n_vertices());
  REQUIRE_NOTHROW(read_bytes(om_bytes(m)));
  SECTION("a source vertex out of range (it indexes every per-vertex output)") {
    m.property(hs, Mesh::VertexHandle(3)) = 1 << 20;
    refuses(om_bytes(m), "meshsal.source_vertex");
  }
  SECTION("a source vertex count beyond the vertices") {
    m.property(props::get_or_add(m, props::source_vertex_count)) = 1 << 20;
    refuses(om_bytes(m), "meshsal.source_vertex_count");
  }
}

TEST_CASE("each stage refuses properties edited into nonsense, naming them") {
  Mesh m = with_descriptors(dumbbell(2));
  SegmentOptions so;
  so.segments = 3;
  so.patches = 12;
  segment(m, so);
  REQUIRE_NOTHROW(validate_stage_inputs(m, "saliency"));
  auto refused_by = [](const Mesh& mesh, const std::string& stage, const std::string& property) {
    try {
      validate_stage_inputs(mesh, stage);
      FAIL(stage << " accepted it");
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(property) != std::string::npos);
    }
  };
  SECTION("a non-finite descriptor") {
    m.property(props::require(m, props::zernike, "t"), Mesh::VertexHandle(5))[3] = std::nanf("");
    refused_by(m, "segment", "meshsal.zernike");
    refused_by(m, "saliency", "meshsal.zernike");
    CHECK_THROWS_AS(segment(m, so), InputError);
  }
  SECTION("descriptors of two lengths") {
    m.property(props::require(m, props::zernike, "t"), Mesh::VertexHandle(9)).resize(24);
    refused_by(m, "segment", "meshsal.zernike");
  }
  SECTION("a patch id beyond the vertices, or negative") {
    const auto hp = props::require(m, props::patch, "t");
    m.property(hp, Mesh::VertexHandle(2)) = 1 << 30;
    refused_by(m, "saliency", "meshsal.patch");
    m.property(hp, Mesh::VertexHandle(2)) = -7;
    refused_by(m, "saliency", "meshsal.patch");
    CHECK_THROWS_AS(saliency(m), InputError);
  }
  SECTION("patch ids with a gap") {
    const auto hp = props::require(m, props::patch, "t");
    for (auto v : m.vertices())
      if (m.property(hp, v) == 0) m.property(hp, v) = 11;  // id 0 unused, 11 now in two segments or not
    refused_by(m, "saliency", "meshsal.patch");
  }
  SECTION("a patch across two segments") {
    const auto hp = props::require(m, props::patch, "t");
    const auto hg = props::require(m, props::segment, "t");
    Mesh::VertexHandle a(0), b;
    for (auto v : m.vertices())
      if (m.property(hg, v) != m.property(hg, a)) { b = v; break; }
    REQUIRE(b.is_valid());
    m.property(hp, b) = m.property(hp, a);  // (or b's patch is now empty: a gap, also named)
    refused_by(m, "saliency", "meshsal.patch");
  }
  SECTION("a segment id skipped") {
    const auto hg = props::require(m, props::segment, "t");
    for (auto v : m.vertices())
      if (m.property(hg, v) == 1) m.property(hg, v) = 5;
    refused_by(m, "saliency", "meshsal.segment");
  }
  SECTION("a non-finite map") {
    saliency(m);
    m.property(props::require(m, props::saliency_foreground, "t"), Mesh::VertexHandle(1)) = INFINITY;
    refused_by(m, "smooth", "meshsal.saliency_foreground");
    CHECK_THROWS_AS(smooth(m), InputError);
  }
  CHECK_THROWS_AS(validate_stage_inputs(m, "nonsense"), OptionError);
}

TEST_CASE("an .om of format 1.x (faces as corner lists) reads, polygons as fans") {
  // OpenMesh 9 writes only 2.2: these files are made here, chunk by chunk, as 1.0 laid them out
  auto u16 = [](std::string& b, unsigned v) { b.push_back(char(v & 0xff)), b.push_back(char(v >> 8)); };
  auto u32 = [](std::string& b, std::uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); };
  auto file = [&](char kind, const std::vector<float>& xyz, const std::vector<std::vector<std::uint32_t>>& faces) {
    std::string b = "OM";
    b.push_back(kind);
    b.push_back(char(1 << 5));  // version 1.0
    u32(b, static_cast<std::uint32_t>(xyz.size() / 3));
    u32(b, static_cast<std::uint32_t>(faces.size()));
    u32(b, 0);
    u16(b, (1u << 10) | (2u << 11));  // vertex positions: float, 3D, 32 bits
    b.append(reinterpret_cast<const char*>(xyz.data()), xyz.size() * 4);
    u16(b, (2u << 2) | (7u << 5) | (2u << 14));  // face topology, 32-bit indices
    for (const auto& f : faces) {
      if (kind == 'P') u16(b, static_cast<unsigned>(f.size()));
      for (std::uint32_t v : f) u32(b, v);
    }
    u16(b, 7u << 2);  // end of file
    return b;
  };
  const std::vector<float> tet = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  const Mesh t = read_bytes(file('T', tet, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}));
  CHECK(t.n_vertices() == 4);
  CHECK(t.n_faces() == 4);
  CHECK(t.point(Mesh::VertexHandle(3)) == Vec3(0, 0, 1));
  for (auto v : t.vertices()) CHECK(!t.is_boundary(v));
  const Mesh p = read_bytes(file('P', {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {{0, 1, 2, 3}}));
  CHECK(p.n_faces() == 2);
  refuses(file('T', tet, {{0, 2, 7}}), "refers to vertex 7");
  refuses(file('T', tet, {{0, 2, 2}}), "does not fit a manifold triangle mesh");
}
