// read_stl.cpp: meshsal's own reader of STL, binary and ASCII (readers.h).
//
// STL stores each triangle's corners as coordinates; the vertices are the distinct corners in order
// of first appearance, merged as OpenMesh's reader merged them (an ordered map whose comparison
// treats coordinates within FLT_MIN as equal, so +0 and -0 are one vertex), so that a file gives
// the same mesh as before this reader. Triangles with two corners at one vertex are dropped here,
// as OpenMesh's reader dropped them before its importer saw them.
// Binary: 80-byte header, u32 triangle count, then 50 bytes a triangle (normal, 3 corners as
// floats, u16 attribute); a file is binary when its size is exactly 84 + 50 × count (OpenMesh's
// test), else ASCII: `vertex x y z` lines, three a facet.
#include "readers.h"
#include "text_numbers.h"

#include <meshsal/error.h>

#include <OpenMesh/Core/Geometry/VectorT.hh>

#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>

namespace meshsal {
namespace detail {
namespace {

struct CloseFirst {  // OpenMesh's STL vertex order: lexicographic, coordinates within FLT_MIN equal
  bool operator()(const OpenMesh::Vec3f& a, const OpenMesh::Vec3f& b) const {
    if (std::fabs(a[0] - b[0]) <= FLT_MIN) {
      if (std::fabs(a[1] - b[1]) <= FLT_MIN) return a[2] < b[2] - FLT_MIN;
      return a[1] < b[1] - FLT_MIN;
    }
    return a[0] < b[0] - FLT_MIN;
  }
};

class Corners {
public:
  explicit Corners(PolygonSoup& out) : out_(out) {}
  int index(const OpenMesh::Vec3f& p) {
    auto [it, added] = map_.emplace(p, static_cast<int>(out_.points.size()));
    if (added) out_.points.emplace_back(p[0], p[1], p[2]);
    return it->second;
  }
  void triangle(const OpenMesh::Vec3f (&p)[3]) {
    const int a = index(p[0]), b = index(p[1]), c = index(p[2]);
    if (a == b || b == c || a == c) return;
    out_.face_start.push_back(static_cast<int>(out_.face_corners.size()));
    out_.face_corners.insert(out_.face_corners.end(), {a, b, c});
  }

private:
  PolygonSoup& out_;
  std::map<OpenMesh::Vec3f, int, CloseFirst> map_;
};

void check_finite(const OpenMesh::Vec3f& p, std::size_t triangle, const std::string& where) {
  if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
    throw InputError(where + ": triangle " + std::to_string(triangle) + " has a non-finite coordinate");
}

void read_binary(std::string_view bytes, std::size_t count, const std::string& where, PolygonSoup& out) {
  Corners corners(out);
  const char* p = bytes.data() + 84;
  for (std::size_t t = 0; t < count; ++t, p += 50) {
    OpenMesh::Vec3f c[3];
    for (int k = 0; k < 3; ++k) {
      std::memcpy(c[k].data(), p + 12 + 12 * k, 12);  // little-endian floats, as on every target here
      check_finite(c[k], t, where);
    }
    corners.triangle(c);
  }
}

void read_ascii(std::string_view bytes, const std::string& where, PolygonSoup& out) {
  Corners corners(out);
  std::size_t pos = 0, line = 1, triangle = 0;
  auto token = [&]() {
    while (pos < bytes.size() && is_space(bytes[pos])) line += bytes[pos++] == '\n';
    const std::size_t b = pos;
    while (pos < bytes.size() && !is_space(bytes[pos])) ++pos;
    return bytes.substr(b, pos - b);
  };
  auto fail = [&](const std::string& what) {
    throw InputError(where + ": line " + std::to_string(line) + ": " + what);
  };
  std::string_view first = token();
  if (first != "solid") fail("not an STL file (neither 'solid' nor a binary STL's size)");
  OpenMesh::Vec3f c[3];
  int n = 0;  // corners of the current facet
  for (std::string_view t = token(); !t.empty(); t = token()) {
    if (t == "vertex") {
      if (n == 3) fail("a facet with more than 3 vertices");
      for (int k = 0; k < 3; ++k) {
        const std::string_view v = token();
        float x = 0;
        const Parsed r = parse_float(v, x);
        if (r == Parsed::not_a_number) fail(quoted(v) + " is not a coordinate");
        c[n][k] = r == Parsed::non_finite ? INFINITY : x;
      }
      check_finite(c[n], triangle, where);
      ++n;
    } else if (t == "endfacet") {
      if (n != 3) fail("a facet with " + std::to_string(n) + " vertices");
      corners.triangle(c);
      ++triangle;
      n = 0;
    }
    // solid, facet normal nx ny nz, outer loop, endloop, endsolid, names: not needed
  }
  if (n != 0) fail("truncated: a facet without its end");
}

}  // namespace

void read_stl(std::string_view bytes, const std::string& where, PolygonSoup& out) {
  out = PolygonSoup();
  if (bytes.size() >= 84) {
    std::uint32_t count;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (84 + 50 * static_cast<std::uint64_t>(count) == bytes.size()) {
      read_binary(bytes, count, where, out);
      return;
    }
  }
  read_ascii(bytes, where, out);
}

}  // namespace detail
}  // namespace meshsal
