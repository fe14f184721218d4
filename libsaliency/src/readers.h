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
  std::vector<int> face_start;     ///< face f starts at face_corners[face_start[f]] (one entry a face;
                                   ///< it ends where the next starts, the last at the end)
  std::vector<int> face_corners;   ///< indices into points, each checked to be in range
};

/// Wavefront OBJ: `v` and `f` lines (corners i, i/t, i//n, i/t/n; negative indices relative);
/// every other line skipped, material libraries never opened.
void read_obj(std::string_view bytes, const std::string& where, PolygonSoup& out);

/// OFF: [ST][C][N]OFF headers (4OFF, nOFF refused, as OpenMesh did), '#' comments, counts on the
/// header line or the next; OpenMesh's little-endian "OFF BINARY" too. The rest of a vertex's and
/// of a face's line (colours) is skipped, so one face a line.
void read_off(std::string_view bytes, const std::string& where, PolygonSoup& out);

/// PLY 1.0: ascii, binary_little_endian, binary_big_endian; any scalar types; other elements and
/// properties (lists too) skipped; faces from the list property vertex_indices (or vertex_index).
/// Header keywords other than format, element, property, comment, obj_info are refused.
void read_ply(std::string_view bytes, const std::string& where, PolygonSoup& out);

/// STL, binary (when the size is exactly 84 + 50 × the triangle count) or ASCII; corners merged
/// into vertices as OpenMesh's reader merged them, triangles with a repeated vertex dropped.
void read_stl(std::string_view bytes, const std::string& where, PolygonSoup& out);

/// OpenMesh `.om` (versions 1.0 to 2.2) into a meshsal mesh: positions, the faces (rebuilt
/// through add_face from each face's halfedge loop, so that the connectivity is always
/// consistent), and the custom vertex, face and mesh properties of known types. Everything is
/// checked against the bytes before it is used.
void read_om(std::string_view bytes, const std::string& where, Mesh& mesh);

}  // namespace detail
}  // namespace meshsal
