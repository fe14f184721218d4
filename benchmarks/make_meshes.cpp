// make_meshes: derived meshes for benchmarks and the bundled sample, made reproducibly from the
// real meshes in ../shared/data (nothing from there is committed except data/bunny.obj, whose
// terms allow it).
//   make_meshes subdivide IN OUT ROUNDS   sqrt(3) subdivision (vertices ~ x3 a round)
//   make_meshes loop      IN OUT ROUNDS   Loop subdivision (vertices ~ x4 a round)
//   make_meshes decimate  IN OUT VERTICES quadric decimation, isolated vertices removed first
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/Sqrt3T.hh>

#include <OpenMesh/Core/System/omstream.hh>

#include <cstdio>
#include <cstdlib>
#include <string>

using TriMesh = OpenMesh::TriMesh_ArrayKernelT<>;

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: make_meshes subdivide|loop|decimate IN OUT N\n");
    return 64;
  }
  const std::string cmd = argv[1], in = argv[2], out = argv[3];
  const int n = std::atoi(argv[4]);
  omlog().disable();
  omout().disable();
  TriMesh mesh;
  mesh.request_vertex_status();
  mesh.request_edge_status();
  mesh.request_face_status();
  if (!OpenMesh::IO::read_mesh(mesh, in)) {
    std::fprintf(stderr, "make_meshes: cannot read %s\n", in.c_str());
    return 65;
  }
  if (cmd == "subdivide" || cmd == "loop") {
    if (cmd == "subdivide") {
      OpenMesh::Subdivider::Uniform::Sqrt3T<TriMesh> sub;
      sub.attach(mesh);
      sub(static_cast<std::size_t>(n));
      sub.detach();
    } else {
      OpenMesh::Subdivider::Uniform::LoopT<TriMesh> sub;
      sub.attach(mesh);
      sub(static_cast<std::size_t>(n));
      sub.detach();
    }
  } else if (cmd == "decimate") {
    for (auto v : mesh.vertices())
      if (mesh.is_isolated(v)) mesh.delete_vertex(v, false);
    mesh.garbage_collection();
    OpenMesh::Decimater::DecimaterT<TriMesh> dec(mesh);
    OpenMesh::Decimater::ModQuadricT<TriMesh>::Handle quadric;
    dec.add(quadric);
    dec.initialize();
    dec.decimate_to(static_cast<std::size_t>(n));
    mesh.garbage_collection();
  } else {
    std::fprintf(stderr, "make_meshes: unknown command %s\n", cmd.c_str());
    return 64;
  }
  if (!OpenMesh::IO::write_mesh(mesh, out)) {
    std::fprintf(stderr, "make_meshes: cannot write %s\n", out.c_str());
    return 74;
  }
  std::fprintf(stderr, "make_meshes: %s: %zu vertices, %zu faces\n", out.c_str(), mesh.n_vertices(),
               mesh.n_faces());
  return 0;
}
