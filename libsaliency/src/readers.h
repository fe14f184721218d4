// readers.h (internal): meshsal's own readers of untrusted mesh bytes.
//
// Every reader here takes the whole file as bytes and either fills its output or throws
// InputError with a one-line message that starts with `where` (the file name or "stdin"). None
// reads outside the bytes, none allocates more than a small multiple of their size (a header that
// declares more elements than the remaining bytes can hold is refused before anything is
// allocated), and each runs in time linear in the size: no input can crash, hang or exhaust
// memory. docs/robustness.md states the guarantees; fuzz/ holds the fuzz targets that check them.
#pragma once

#include <meshsal/mesh.h>

#include <string>
#include <string_view>
#include <vector>

namespace meshsal {
namespace detail {

/// A file's vertices and polygons as they are in the file, before meshsal builds its triangle mesh
/// from them (io.cpp: triangulation, degenerate faces, non-manifold spots).
struct PolygonSoup {
  std::vector<Vec3> points;        ///< in file order (coordinates rounded to float, as OpenMesh did)
  std::vector<int> face_start;     ///< face f: face_corners[face_start[f] .. face_start[f + 1])
  std::vector<int> face_corners;   ///< indices into points, each checked to be in range
};

/// Wavefront OBJ: `v` and `f` lines (corners i, i/t, i//n, i/t/n; negative indices relative);
/// every other line skipped, material libraries never opened.
void read_obj(std::string_view bytes, const std::string& where, PolygonSoup& out);

/// OFF, ASCII: [ST][C][N][4][n]OFF headers, '#' comments; "OFF BINARY" too.
void read_off(std::string_view bytes, const std::string& where, PolygonSoup& out);

/// PLY 1.0: ascii, binary_little_endian, binary_big_endian; any scalar types; other elements and
/// properties skipped; faces from the list property vertex_indices (or vertex_index).
void read_ply(std::string_view bytes, const std::string& where, PolygonSoup& out);

/// OpenMesh `.om` (versions 1.0 to 2.2) into a meshsal mesh: positions, the faces (rebuilt
/// through add_face from each face's halfedge loop, so that the connectivity is always
/// consistent), and the custom vertex, face and mesh properties of known types. Everything is
/// checked against the bytes before it is used.
void read_om(std::string_view bytes, const std::string& where, Mesh& mesh);

}  // namespace detail
}  // namespace meshsal
