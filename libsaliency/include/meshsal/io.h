// meshsal/io.h: reading and writing meshes.
//
// Inputs by extension: .obj .off .ply .stl .om; "-" is standard input and must carry `.om`.
// Reading a non-.om file keeps the file's vertices as vertices 0..n-1 in file order (isolated ones
// too), triangulates polygons (fan from the first corner), drops faces that repeat a vertex, and
// where a face cannot join the mesh without breaking manifoldness it gets its own copies of its
// vertices, appended after the file's vertices and mapped back by `meshsal.source_vertex`.
// Any bytes give a correct read or InputError, never a crash or hang, in time and memory bounded by
// the input's size (docs/robustness.md): OBJ, OFF, PLY and .om are read by meshsal's own readers,
// which check every count and index against the bytes (.om: also its halfedge connectivity, and
// `meshsal.source_vertex`), STL by OpenMesh's. The values of the stages' properties are checked
// by the stages that use them (meshsal/validate.h).
// Outputs: .om keeps every persistent property; "-" is standard output (`.om`). Files are written
// to a temporary file in the target's folder, then renamed over the target.
#pragma once

#include <meshsal/mesh.h>

#include <functional>
#include <iosfwd>
#include <string>

namespace meshsal {

/// What reading found, for logs and for `meshsal-inspect`.
struct ReadReport {
  std::string format;                ///< "obj", "off", "ply", "stl", "om"
  std::size_t file_vertices = 0;     ///< vertices in the file
  std::size_t file_faces = 0;        ///< faces (polygons) in the file
  std::size_t polygons_split = 0;    ///< faces with more than 3 corners, triangulated
  std::size_t degenerate_dropped = 0;///< faces with a repeated or fewer than 3 distinct vertices
  std::size_t nonmanifold_faces = 0; ///< faces that got their own vertex copies
  std::size_t duplicated_vertices = 0;
  std::size_t isolated_vertices = 0; ///< vertices with no face
};

/// Reads a mesh ("-" = stdin). Throws IOError when the file cannot be opened, InputError when its
/// content is unusable (empty, truncated, not the format its extension names, no faces, face
/// indices out of range, non-finite coordinates, counts its bytes cannot hold, corrupt `.om`
/// connectivity, a `.om` from a newer meshsal).
void read_mesh(const std::string& path, Mesh& mesh, ReadReport* report = nullptr);

/// Reads from a stream in the given format ("om", "obj", "off", "ply", "stl").
void read_mesh(std::istream& in, const std::string& format, Mesh& mesh,
               ReadReport* report = nullptr);

/// Writes a mesh ("-" = stdout). Only `.om` keeps the properties; other extensions are refused
/// here (stage outputs in other formats are written by their own functions). Throws IOError.
void write_mesh(const Mesh& mesh, const std::string& path);

/// Writes `.om` bytes to a stream.
void write_mesh(const Mesh& mesh, std::ostream& out);

/// Lower-case extension without the dot ("om" for "-").
std::string format_of(const std::string& path);

/// Writes `path` atomically: `writer` fills a temporary file in the same folder, which is then
/// renamed over `path`; on any failure the temporary file is removed and IOError thrown. "-" writes
/// to stdout directly.
void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& writer);

/// Marks every property that came with the mesh persistent again (OpenMesh re-creates read
/// properties as non-persistent, so a stage that reads, adds and writes would drop them).
void keep_all_properties(Mesh& mesh);

}  // namespace meshsal
