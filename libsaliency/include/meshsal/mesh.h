// meshsal/mesh.h: the mesh type every stage works on.
//
// A triangle mesh with double-precision points. Meshes come from `read_mesh` (meshsal/io.h), which
// keeps the input file's vertices as vertices 0..n_source-1 in file order; vertices that OpenMesh
// needs to duplicate at non-manifold spots are appended after them, and the vertex property
// `meshsal.source_vertex` maps every vertex to its file vertex (see meshsal/properties.h).
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

namespace meshsal {

struct MeshTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};

using Mesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;
using Vec3 = OpenMesh::Vec3d;

}  // namespace meshsal
