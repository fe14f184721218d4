// meshsal/geometry.h: small geometric helpers shared by the stages.
#pragma once

#include <meshsal/mesh.h>

#include <string>
#include <vector>

namespace meshsal {

/// A direction of the file's coordinates that points up for the viewer (render, prior.h).
enum class UpAxis { PosX, PosY, PosZ, NegX, NegY, NegZ };
inline constexpr UpAxis kUpAxes[] = {UpAxis::PosX, UpAxis::PosY, UpAxis::PosZ,
                                     UpAxis::NegX, UpAxis::NegY, UpAxis::NegZ};

/// Parses "x", "y", "z", "-x", "-y", "-z" (also "+x"...); throws OptionError otherwise.
UpAxis parse_up_axis(const std::string& name);
/// "x", "y", "z", "-x", "-y", "-z".
const char* up_axis_name(UpAxis axis);
/// The unit vector of the axis.
Vec3 up_vector(UpAxis axis);
/// Per mesh vertex: its height along the axis, (⟨p, up⟩ − min) / (max − min) with min and max over
/// the vertices that belong to a face; 0 for vertices without a face, and everywhere when the mesh
/// is flat along the axis or has no face. Invariant to translation and scale. `lo`/`hi` (optional)
/// receive min and max (0 without a face).
std::vector<double> height_map(const Mesh& mesh, UpAxis up, double* lo = nullptr, double* hi = nullptr);

/// Per mesh vertex: 1 when it belongs to a face, else 0.
std::vector<char> in_face(const Mesh& mesh);
/// Maps the active entries of `v` onto [0,1] by their range (all 0 when it is constant) and sets
/// the others to 0; `lo`/`hi` (optional) receive the range (0 when nothing is active).
void minmax_normalise(std::vector<double>& v, const std::vector<char>& active, double* lo = nullptr,
                      double* hi = nullptr);

/// The mesh's scale: the diagonal of its bounding box in its principal axes (eigenvectors of the
/// covariance of the vertices that belong to a face; all vertices if none does). Unlike the
/// axis-aligned box's diagonal it does not change when the mesh is rotated. Every stage that needs
/// a length relative to the mesh uses this one. Returns 0 for a mesh with a single point.
double mesh_scale(const Mesh& mesh);

/// Unnormalised face normal (length = twice the face's area); zero for a degenerate face.
Vec3 face_area_normal(const Mesh& mesh, Mesh::FaceHandle f);

/// Per-vertex unit normals: the normalised sum of the incident faces' unnormalised normals
/// (area-weighted). A vertex whose incident faces all have zero area, or that has none, gets the
/// zero vector; `vertex_normals_valid` reports how many are non-zero.
std::vector<Vec3> vertex_normals(const Mesh& mesh);

/// Total surface area.
double surface_area(const Mesh& mesh);

/// Flat (n_faces x 3) vertex indices of the triangles.
std::vector<int> triangle_indices(const Mesh& mesh);

/// Each vertex's one-ring in circulation order (`vv_range`'s), as compressed rows: vertex v's
/// neighbours are ring[start[v] .. start[v + 1]). Filled in parallel, each vertex its own rows, so
/// the same arrays for any thread count.
void vertex_rings(const Mesh& mesh, std::vector<int>& start, std::vector<int>& ring);

}  // namespace meshsal
