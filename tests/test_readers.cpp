// meshsal's own OFF and PLY readers (libsaliency/src/read_off.cpp, read_ply.cpp): what they read
// from valid files, and that malformed bytes of every kind are refused with a one-line InputError.
#include "../libsaliency/src/readers.h"

#include <meshsal/error.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

using meshsal::InputError;
using meshsal::Vec3;
using meshsal::detail::PolygonSoup;
using meshsal::detail::read_obj;
using meshsal::detail::read_off;
using meshsal::detail::read_ply;

namespace {

// The soup as plain lists, for comparisons that print well.
std::vector<std::vector<int>> faces_of(const PolygonSoup& s) {
  std::vector<std::vector<int>> f;
  for (std::size_t i = 0; i < s.face_start.size(); ++i) {
    const std::size_t end = i + 1 < s.face_start.size() ? s.face_start[i + 1] : s.face_corners.size();
    f.emplace_back(s.face_corners.begin() + s.face_start[i], s.face_corners.begin() + end);
  }
  return f;
}

// Points equal bit for bit (so that -0 and 0 differ).
bool same_points(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (std::memcmp(&a[i][k], &b[i][k], sizeof(double)) != 0) return false;
  return true;
}

Vec3 fvec(float x, float y, float z) { return Vec3(x, y, z); }

PolygonSoup off(const std::string& bytes) {
  PolygonSoup s;
  read_off(bytes, "t.off", s);
  return s;
}
PolygonSoup ply(const std::string& bytes) {
  PolygonSoup s;
  read_ply(bytes, "t.ply", s);
  return s;
}

// The message of the InputError that reading throws ("" if it reads).
template <class Read>
std::string error_of(Read read, const std::string& bytes) {
  try {
    read(bytes);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
std::string off_error(const std::string& bytes) { return error_of(off, bytes); }
std::string ply_error(const std::string& bytes) { return error_of(ply, bytes); }

// A refusal: one line, naming the file first, saying what is wrong.
void check_refused(const std::string& message, const std::string& file, const std::string& says) {
  INFO("message: " << message);
  REQUIRE(!message.empty());
  CHECK(message.rfind(file + ": ", 0) == 0);
  CHECK(message.find('\n') == std::string::npos);
  CHECK(message.find(says) != std::string::npos);
}

// Binary writers for the test files.
struct Bytes {
  bool big_endian;
  std::string s;
  template <class T>
  Bytes& put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian) std::reverse(b, b + sizeof(T));
    s.append(b, sizeof(T));
    return *this;
  }
};

const std::vector<Vec3> kSquare = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};

const char* kAsciiPly =
    "ply\nformat ascii 1.0\ncomment a square\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";

}  // namespace

// ---------------------------------------------------------------------------------------------
// PLY

TEST_CASE("PLY: an ASCII square reads to its points and faces") {
  const PolygonSoup s = ply(kAsciiPly);
  CHECK(same_points(s.points, kSquare));
  CHECK(faces_of(s) == std::vector<std::vector<int>>{{0, 1, 2}, {0, 2, 3}});
  CHECK(s.face_start.size() == 2);  // one entry a face, no end marker (as io.cpp reads them)
}

TEST_CASE("PLY: binary big-endian with double coordinates and extra elements") {
  // A 'material' element with a list before the vertices, a per-vertex normal and colour, a
  // face quality, an 'edge' element after the faces; doubles are rounded to float.
  Bytes b{true, "ply\nformat binary_big_endian 1.0\nobj_info made by hand\n"
                "element material 2\nproperty list uchar float rgb\nproperty int id\n"
                "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
                "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
                "element face 2\nproperty list uchar int vertex_indices\nproperty float quality\n"
                "element edge 1\nproperty int a\nproperty int b\nend_header\n"};
  b.put<std::uint8_t>(2).put<float>(0.5f).put<float>(0.25f).put<std::int32_t>(7);
  b.put<std::uint8_t>(0).put<std::int32_t>(8);
  const double coords[3][3] = {{0.1, 0.2, 0.3}, {1e-3, -2.5, 1e10}, {-0.0, 3.0, 1.0 / 3}};
  for (const auto& c : coords) {
    for (double x : c) b.put<double>(x);
    b.put<float>(0).put<float>(0).put<float>(1).put<std::uint8_t>(200);
  }
  b.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2).put<float>(0.5f);
  b.put<std::uint8_t>(4).put<std::int32_t>(2).put<std::int32_t>(1).put<std::int32_t>(0).put<std::int32_t>(1);
  b.put<float>(1.5f);
  b.put<std::int32_t>(0).put<std::int32_t>(1);

  const PolygonSoup s = ply(b.s);
  std::vector<Vec3> expected;
  for (const auto& c : coords)
    expected.push_back(fvec(static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])));
  CHECK(same_points(s.points, expected));
  CHECK(faces_of(s) == std::vector<std::vector<int>>{{0, 1, 2}, {2, 1, 0, 1}});  // repeats kept
}

TEST_CASE("PLY: ASCII and binary files of the same mesh read the same") {
  const float pts[4][3] = {{0.1f, -7.25f, 3e-5f}, {1e20f, 2.0f, -0.0f}, {1.17549435e-38f, 5.0f, 6.0f}, {-1, -2, -3}};
  const std::vector<std::vector<int>> faces = {{0, 1, 2}, {0, 2, 3, 1}, {3}, {}};
  const std::string head =
      "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
      "element face 4\nproperty list uchar uint vertex_indices\nend_header\n";
  std::string ascii = "ply\nformat ascii 1.0\n" + head;
  char line[128];
  for (const auto& p : pts) {
    std::snprintf(line, sizeof line, "%.9g %.9g %.9g 255\n", p[0], p[1], p[2]);
    ascii += line;
  }
  ascii += "3 0 1 2\n4 0 2 3 1\n1 3\n0\n";
  // The little-endian file has CRLF lines: its data starts after "end_header\r\n".
  Bytes le{false, "ply\r\nformat binary_little_endian 1.0\r\n"}, be{true, "ply\nformat binary_big_endian 1.0\n" + head};
  for (std::size_t i = 0, j; i < head.size(); i = j + 1) {
    j = head.find('\n', i);
    le.s += head.substr(i, j - i) + "\r\n";
  }
  for (Bytes* b : {&le, &be}) {
    for (const auto& p : pts) b->put(p[0]).put(p[1]).put(p[2]).put<std::uint8_t>(255);
    for (const auto& f : faces) {
      b->put(static_cast<std::uint8_t>(f.size()));
      for (int i : f) b->put(static_cast<std::uint32_t>(i));
    }
  }
  std::vector<Vec3> expected;
  for (const auto& p : pts) expected.push_back(fvec(p[0], p[1], p[2]));
  for (const std::string* file : {&ascii, &le.s, &be.s}) {
    const PolygonSoup s = ply(*file);
    CHECK(same_points(s.points, expected));
    CHECK(faces_of(s) == faces);
  }
}

TEST_CASE("PLY: text numbers round to float as OpenMesh's stream reading did") {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty int y\nproperty float z\n"
      "element face 0\nproperty list uchar int vertex_indices\nend_header\n";
  const PolygonSoup s = ply(head + "0.1 +.5 -0\n1e-40 1e-50 16777217");
  // Rounded once from the text to float (not through double), subnormals kept, underflow to 0.
  CHECK(same_points(s.points, {fvec(0.1f, 0.5f, -0.0f), fvec(1e-40f, 0.0f, 16777216.0f)}));
}

TEST_CASE("PLY: layouts OpenMesh also read: swapped type and name, faces before vertices, no faces") {
  const PolygonSoup a = ply(
      "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_index\n"
      "element vertex 3\nproperty x float\nproperty y float\nproperty z float\nend_header\n"
      "3 2 1 0\n0 0 0\n1 0 0\n0 1 0\n");
  CHECK(a.points.size() == 3);
  CHECK(faces_of(a) == std::vector<std::vector<int>>{{2, 1, 0}});
  const PolygonSoup b = ply(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "end_header\n1 2 3\n");
  CHECK(same_points(b.points, {Vec3(1, 2, 3)}));
  CHECK(b.face_start.empty());
  // Whatever follows the faces is not read (OpenMesh stopped there too).
  const PolygonSoup c = ply(std::string(kAsciiPly).replace(std::string(kAsciiPly).find("end_header"), 10,
                                                             "element junk 5\nproperty int a\nend_header") +
                            "not numbers");
  CHECK(faces_of(c).size() == 2);
}

TEST_CASE("PLY: malformed headers are refused") {
  const std::string ok = kAsciiPly;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = ok;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  check_refused(ply_error("PLX\nformat ascii 1.0\n"), "t.ply", "not a PLY file");
  check_refused(ply_error(""), "t.ply", "not a PLY file");
  check_refused(ply_error(ok.substr(0, ok.find("end_header"))), "t.ply", "no end_header");
  check_refused(ply_error(with("ascii", "binary_middle_endian")), "t.ply", "unknown format");
  check_refused(ply_error(with("format ascii 1.0\n", "")), "t.ply", "no format");
  check_refused(ply_error(with("property float y", "property float16 y")), "t.ply", "unknown property type 'float16'");
  check_refused(ply_error(with("comment", "commetn")), "t.ply", "line 3: unknown header keyword 'commetn'");
  check_refused(ply_error(with("property float z\n", "")), "t.ply", "no property 'z'");
  check_refused(ply_error(with("vertex_indices", "corners")), "t.ply", "no list property vertex_indices");
  check_refused(ply_error(with("uchar int", "float int")), "t.ply", "list count of a floating-point type");
  check_refused(ply_error(with("uchar int", "uchar double")), "t.ply", "indices of a floating-point type");
  check_refused(ply_error(with("element vertex 4", "element vertex -4")), "t.ply", "negative");
  check_refused(ply_error(with("element vertex 4", "element vertex four")), "t.ply", "expected 'element <name> <count>'");
}

TEST_CASE("PLY: counts that the bytes cannot hold are refused before anything is allocated") {
  // 2^31 and 2^31 - 1 vertices in a file of about 200 bytes; 2^32 - 1 faces.
  for (const char* count : {"2147483648", "2147483647", "4294967295", "99999999999999999999"}) {
    std::string s = kAsciiPly;
    s.replace(s.find("vertex 4"), 8, std::string("vertex ") + count);
    REQUIRE(s.size() < 250);
    REQUIRE_THROWS_AS(ply(s), InputError);
  }
  std::string s = kAsciiPly;
  s.replace(s.find("vertex 4"), 8, "vertex 4294967295");
  check_refused(ply_error(s), "t.ply", "header declares 4294967295 vertices but only");
  s = kAsciiPly;
  s.replace(s.find("face 2"), 6, "face 4294967295");
  check_refused(ply_error(s), "t.ply", "header declares 4294967295 faces but only");

  // A binary list count of 4294967295 (uint counts) with 12 bytes behind it.
  Bytes b{false, "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                 "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n"};
  for (int i = 0; i < 9; ++i) b.put<float>(0);
  b.put<std::uint32_t>(4294967295u).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2);
  check_refused(ply_error(b.s), "t.ply", "declares 4294967295 values but only 12 bytes follow");
  // The same list with an int count of -1.
  std::string neg = b.s;
  neg.replace(neg.find("list uint"), 9, "list int ");
  check_refused(ply_error(neg), "t.ply", "negative list count -1");
}

TEST_CASE("PLY: bad values in the data are refused") {
  const std::string head = std::string(kAsciiPly).substr(0, std::string(kAsciiPly).find("0 0 0\n"));
  check_refused(ply_error(head + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 9\n3 0 2 3\n"), "t.ply",
                "face 0 refers to vertex 9, the file has 4");
  check_refused(ply_error(head + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 -1 3\n"), "t.ply",
                "face 1 refers to vertex -1");
  const std::string blanks(40, ' ');  // so that the counts fit and the values themselves are read
  check_refused(ply_error(head + "0 0 0\n1 zero 0\n" + blanks), "t.ply", "line 12: vertex 1: expected a coordinate, found 'zero'");
  check_refused(ply_error(head + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2.5\n"), "t.ply", "expected a vertex index, found '2.5'");
  check_refused(ply_error(head + "0 0 0\n1 0 0\n1 1 0\n" + blanks), "t.ply", "truncated: 3 of 4 vertices");
  check_refused(ply_error(head + "0 0 0\n1 0 0\n1 1 0\n"), "t.ply", "header declares 4 vertices but only 18 bytes follow");
  check_refused(ply_error(head + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n"), "t.ply", "truncated: 1 of 2 faces");
  check_refused(ply_error(head + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2"), "t.ply",
                "face 1: list 'vertex_indices' declares 3 values but only 4 bytes follow");
  check_refused(ply_error(head + "0 0 0\n1 0 nan\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"), "t.ply",
                "vertex 1 has a non-finite coordinate");
  check_refused(ply_error(head + "0 0 0\n1 0 0\n1 1 1e999\n0 1 0\n3 0 1 2\n3 0 2 3\n"), "t.ply",
                "vertex 2 has a non-finite coordinate");
  // Values that are skipped must still be numbers: a word that is not shows the rows are misread.
  std::string coloured = kAsciiPly;
  coloured.replace(coloured.find("element face"), 0, "property uchar red\n");
  check_refused(ply_error(coloured.substr(0, coloured.find("0 0 0\n")) + "0 0 0 9\n1 0 0 red\n" + blanks),
                "t.ply", "line 13: vertex 1: expected a number, found 'red'");
  Bytes b{false, "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                 "property float z\nend_header\n"};
  b.put<float>(0).put<float>(0).put<float>(0).put<float>(1).put<float>(INFINITY).put<float>(0);
  check_refused(ply_error(b.s), "t.ply", "vertex 1 has a non-finite coordinate");
  check_refused(ply_error(b.s.substr(0, b.s.size() - 1)), "t.ply", "header declares 2 vertices but only 23 bytes follow");
}

// ---------------------------------------------------------------------------------------------
// OFF

TEST_CASE("OFF: comments, colours, quads and degenerate faces") {
  const PolygonSoup s = off(
      "COFF\n# a square with a dangling corner\n\n5 4 0   # counts\n"
      "0 0 0 255 0 0 255\n1 0 0 0 255 0 255  # colours are skipped\n1 1 0 0.5 0.5 0.5\n"
      "# between vertices\n0 1 0 1 2 3\n2 2 2\n"
      "4 0 1 2 3 255 255 255\n3 0 0 1\n1 4 10 20 30\n0\n");
  CHECK(same_points(s.points, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(2, 2, 2)}));
  CHECK(faces_of(s) == std::vector<std::vector<int>>{{0, 1, 2, 3}, {0, 0, 1}, {4}, {}});
}

TEST_CASE("OFF: the header variants") {
  const std::vector<Vec3> tri = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  const std::vector<std::vector<int>> one = {{0, 1, 2}};
  // Normals follow the coordinates; texture coordinates and whatever else ends the line are skipped.
  const PolygonSoup n = off("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n");
  CHECK(same_points(n.points, tri));
  const PolygonSoup st = off("STCNOFF\r\n3 1 0\r\n0 0 0 0 0 1 9 9 9 0.5 0.5\r\n1 0 0 0 0 1 9 9 9 0 0\r\n"
                             "0 1 0 0 0 1 9 9 9 1 1\r\n3 0 1 2 9 9 9\r\n");
  CHECK(same_points(st.points, tri));
  CHECK(faces_of(st) == one);
  // Counts on the first line, the edge count left out, numbers across line ends.
  CHECK(faces_of(off("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")) == one);
  CHECK(same_points(off("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").points, tri));
  CHECK(same_points(off("OFF\n3\n1\n0\n0 0\n0\n1 0 0\n0 1 0\n3 0\n1 2\n").points, tri));
  // Face colours without a C in the header are skipped too (OpenMesh read them as the next face).
  CHECK(faces_of(off("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 255 0 0\n3 2 1 0 0 255 0\n")) ==
        std::vector<std::vector<int>>{{0, 1, 2}, {2, 1, 0}});
  // Text numbers round as OpenMesh's `stream >> float` did; the last needs no line end after it.
  CHECK(same_points(off("OFF\n1 0 0\n0.1 1e-40 -1e-50").points, {fvec(0.1f, 1e-40f, -0.0f)}));
}

TEST_CASE("OFF: binary (OpenMesh's little-endian variant)") {
  Bytes b{false, "NOFF BINARY\n"};
  b.put<std::uint32_t>(3).put<std::uint32_t>(1).put<std::uint32_t>(0);
  const float pts[3][3] = {{0.1f, 0.2f, 0.3f}, {1, 0, 0}, {0, 1, 0}};
  for (const auto& p : pts) b.put(p[0]).put(p[1]).put(p[2]).put(0.0f).put(0.0f).put(1.0f);
  b.put<std::uint32_t>(3).put<std::uint32_t>(2).put<std::uint32_t>(0).put<std::uint32_t>(1);
  const PolygonSoup s = off(b.s);
  CHECK(same_points(s.points, {fvec(0.1f, 0.2f, 0.3f), Vec3(1, 0, 0), Vec3(0, 1, 0)}));
  CHECK(faces_of(s) == std::vector<std::vector<int>>{{2, 0, 1}});
  check_refused(off_error(b.s.substr(0, b.s.size() - 2)), "t.off", "face 0 declares 3 corners but only 10 bytes follow");
  std::string lie = b.s;
  lie[12] = '\xff';  // 255 vertices
  check_refused(off_error(lie), "t.off", "header declares 255 vertices but only");
}

TEST_CASE("OFF: malformed files are refused") {
  check_refused(off_error("PLY\n"), "t.off", "not an OFF file");
  check_refused(off_error(""), "t.off", "not an OFF file");
  check_refused(off_error("OFFICE\n1 0 0\n0 0 0\n"), "t.off", "not an OFF file");
  check_refused(off_error("4OFF\n1 0 0\n0 0 0 1\n"), "t.off", "4OFF and nOFF");
  check_refused(off_error("OFF\n"), "t.off", "truncated: no vertex count");
  check_refused(off_error("OFF\nthree 1 0\n"), "t.off", "line 2: expected the vertex count, found 'three'");
  check_refused(off_error("OFF\n-3 1 0\n"), "t.off", "negative vertex count");
  check_refused(off_error("OFF\n4294967295 1 0\n0 0 0\n"), "t.off", "header declares 4294967295 vertices but only 6 bytes follow");
  check_refused(off_error("OFF\n2147483648 0 0\n0 0 0\n"), "t.off", "header declares 2147483648 vertices");
  check_refused(off_error("OFF\n3 99999 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), "t.off", "99999 faces but only");
  const std::string head = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  check_refused(off_error(head + "4294967295 0 1 2\n"), "t.off", "face 0 declares 4294967295 corners but only");
  check_refused(off_error(head + "3 0 1 900\n"), "t.off", "face 0 refers to vertex 900, the file has 3");
  check_refused(off_error(head + "3 0 -1 2\n"), "t.off", "face 0 refers to vertex -1");
  check_refused(off_error(head + "3 0 1 x\n"), "t.off", "line 6: face 0: expected a vertex index, found 'x'");
  check_refused(off_error(head + "3.0 0 1 2\n"), "t.off", "expected its number of corners, found '3.0'");
  check_refused(off_error(head + "3 0 1\n"), "t.off", "truncated: 0 of 1 faces");
  check_refused(off_error(head + "3 0 1"), "t.off", "face 0 declares 3 corners but only 4 bytes follow");
  check_refused(off_error("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), "t.off", "truncated: 1 of 2 faces");
  check_refused(off_error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n"), "t.off", "header declares 3 vertices and 1 faces");
  check_refused(off_error("OFF\n3 1 0\n0 0 0\n1 0 0\n   0.5     \n"), "t.off", "truncated: 2 of 3 vertices");
  check_refused(off_error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1.5e 0\n3 0 1 2\n"), "t.off", "vertex 2: expected a coordinate, found '1.5e'");
  check_refused(off_error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 -inf 0\n3 0 1 2\n"), "t.off", "vertex 2 has a non-finite coordinate");
  check_refused(off_error("OFF\n3 1 0\n0 0 0\n1 0 1e39\n0 1 0\n3 0 1 2\n"), "t.off", "vertex 1 has a non-finite coordinate");
  check_refused(off_error("OFF\n3 1 0\n0 0 0\n\x01\xff 0 0\n0 1 0\n3 0 1 2\n"), "t.off", "found '\\x01\\xff'");
}

// ---------------------------------------------------------------------------------------------
// Any bytes

TEST_CASE("every prefix and every one-byte change of small files is read or refused") {
  Bytes bin{false, "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                   "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"};
  for (int i = 0; i < 9; ++i) bin.put<float>(static_cast<float>(i));
  bin.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2);
  const std::string files[] = {kAsciiPly, bin.s, "COFF\n# c\n3 1 0\n0 0 0 1 2 3\n1 0 0\n0 1 0\n3 0 1 2 4 5 6\n"};
  const bool is_ply[] = {true, true, false};
  std::size_t read = 0, refused = 0;
  for (int k = 0; k < 3; ++k) {
    const std::string& f = files[k];
    std::vector<std::string> variants;
    for (std::size_t n = 0; n < f.size(); ++n) variants.push_back(f.substr(0, n));
    for (std::size_t i = 0; i < f.size(); ++i)
      for (const char c : {'\0', '\xff', '9', ' ', '\n', '-', '#'}) {
        std::string v = f;
        v[i] = c;
        variants.push_back(v);
      }
    for (const std::string& v : variants) {
      PolygonSoup s;
      try {
        if (is_ply[k]) read_ply(v, "f", s); else read_off(v, "f", s);
        ++read;
        for (int c : s.face_corners) REQUIRE((c >= 0 && static_cast<std::size_t>(c) < s.points.size()));
      } catch (const InputError& e) {
        ++refused;
        REQUIRE(std::string(e.what()).rfind("f: ", 0) == 0);
      }
    }
  }
  CHECK(read > 0);
  CHECK(refused > 0);
}

// ---- OBJ (read_obj.cpp) ------------------------------------------------------------------------

namespace {
PolygonSoup obj(const std::string& bytes) {
  PolygonSoup s;
  read_obj(bytes, "t.obj", s);
  return s;
}
std::string obj_error(const std::string& bytes) { return error_of(obj, bytes); }
}  // namespace

TEST_CASE("OBJ: corner forms, negative and forward indices, other lines skipped") {
  const PolygonSoup s = obj(
      "# a square\nmtllib ../../../../../dev/zero\nusemtl x\no square\ng a b\ns 1\n"
      "v 0 0 0\nv 1 0 0 1.0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2//1 -1/1\nf 1 3 4\nv 1 1 0 0.5 0.5 0.5\n"
      "v 0 1 0\r\nl 1 2\n");
  CHECK(same_points(s.points, {fvec(0, 0, 0), fvec(1, 0, 0), fvec(1, 1, 0), fvec(0, 1, 0)}));
  // -1 is the last vertex read so far (vertex 2 at that line); 3 and 4 come later in the file
  CHECK(faces_of(s) == std::vector<std::vector<int>>{{0, 1, 1}, {0, 2, 3}});
  CHECK(same_points(obj("v 0.1 -2e-3 +3\n").points, {fvec(0.1f, -2e-3f, 3.f)}));
}

TEST_CASE("OBJ: malformed files are refused") {
  check_refused(obj_error("v 0 0\n"), "t.obj", "3 coordinates");
  check_refused(obj_error("v 0 x 0\n"), "t.obj", "not a number");
  check_refused(obj_error("v 0 nan 0\n"), "t.obj", "non-finite");
  check_refused(obj_error("v 0 1e39 0\n"), "t.obj", "non-finite");
  check_refused(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), "t.obj", "vertices that do not exist");
  check_refused(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n"), "t.obj", "vertices that do not exist");
  check_refused(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n"), "t.obj", "not a vertex index");
  check_refused(obj_error("v 0 0 0\nf 1 2 99999999999999999999\n"), "t.obj", "not a vertex index");
  check_refused(obj_error("v 0 0 0\nf 1 a 3\n"), "t.obj", "line 2");
}

// ---- STL (read_stl.cpp) ------------------------------------------------------------------------

namespace {
PolygonSoup stl(const std::string& bytes) {
  PolygonSoup s;
  meshsal::detail::read_stl(bytes, "t.stl", s);
  return s;
}
std::string stl_error(const std::string& bytes) { return error_of(stl, bytes); }
// A binary STL of the given triangles (corner coordinates, 9 floats each).
std::string binary_stl(const std::vector<std::vector<float>>& triangles) {
  std::string b(80, ' ');
  const std::uint32_t n = static_cast<std::uint32_t>(triangles.size());
  b.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : triangles) {
    const float normal[3] = {0, 0, 1};
    b.append(reinterpret_cast<const char*>(normal), 12);
    b.append(reinterpret_cast<const char*>(t.data()), 36);
    b.append(2, '\0');
  }
  return b;
}
}  // namespace

TEST_CASE("STL: binary and ASCII of the same triangles read the same, corners merged in order") {
  // two triangles sharing an edge; -0 and +0 are one vertex (as OpenMesh merged them); a
  // triangle with a repeated corner is dropped
  const std::vector<std::vector<float>> tris = {
      {0, 0, 0, 1, 0, 0, 0, 1, 0}, {1, 0, 0, 1, 1, 0, -0.f, 1, 0}, {0, 0, 0, 0, 0, 0, 1, 1, 0}};
  const PolygonSoup b = stl(binary_stl(tris));
  const PolygonSoup a = stl(
      "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
      "facet normal 0 0 1\n outer loop\n  vertex 1 0 0\n  vertex 1 1 0\n  vertex -0 1 0\n endloop\nendfacet\n"
      "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0 0 0\nvertex 1 1 0\nendloop\nendfacet\nendsolid x\n");
  CHECK(same_points(b.points, {fvec(0, 0, 0), fvec(1, 0, 0), fvec(0, 1, 0), fvec(1, 1, 0)}));
  CHECK(faces_of(b) == std::vector<std::vector<int>>{{0, 1, 2}, {1, 3, 2}});
  CHECK(same_points(a.points, b.points));
  CHECK(faces_of(a) == faces_of(b));
}

TEST_CASE("STL: malformed files are refused") {
  check_refused(stl_error("hello"), "t.stl", "not an STL file");
  check_refused(stl_error("solid\nfacet\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n"), "t.stl",
                "a facet with 2 vertices");
  check_refused(stl_error("solid\nfacet\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1"), "t.stl", "not a coordinate");
  check_refused(stl_error("solid\nfacet\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"), "t.stl", "truncated");
  check_refused(stl_error("solid\nfacet\nouter loop\nvertex 0 nan 0\n"), "t.stl", "non-finite");
  check_refused(stl_error(binary_stl({{0, 0, 0, 1, 0, 0, 0, INFINITY, 0}})), "t.stl", "non-finite");
  // a binary file whose count disagrees with its size is not binary, and not ASCII either
  std::string b = binary_stl({{0, 0, 0, 1, 0, 0, 0, 1, 0}});
  b[80] = '\x7f';
  CHECK(!stl_error(b).empty());
}

TEST_CASE("OBJ and STL: text numbers round as OFF and PLY do (underflow to a signed zero)") {
  CHECK(same_points(obj("v 1e-50 -1e-50 1.5e-45\n").points, {fvec(0.f, -0.f, 1.5e-45f)}));
  const PolygonSoup s = stl("solid\nfacet\nouter loop\nvertex 1e-50 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n");
  CHECK(same_points(s.points, {fvec(0, 0, 0), fvec(1, 0, 0), fvec(0, 1, 0)}));
}
