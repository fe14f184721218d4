// The README's "Using the library": the whole job on the mesh named on the command line.
#include <meshsal/describe.h>
#include <meshsal/export.h>
#include <meshsal/fusion.h>
#include <meshsal/io.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>

#include <exception>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: app MESH\n";
    return 64;
  }
  try {
    meshsal::Mesh mesh;
    meshsal::read_mesh(argv[1], mesh);   // throws meshsal::InputError / IOError
    meshsal::describe(mesh);             // each stage: a function and an options struct
    meshsal::segment(mesh);
    meshsal::saliency(mesh);
    meshsal::smooth(mesh);               // the chain's map: the paper's method
    meshsal::fuse(mesh);                 // the default map: the chain fused with other cues
    std::vector<double> s = meshsal::source_values(mesh, "meshsal.saliency");  // <meshsal/export.h>
    std::cout << s.size() << " values\n";
  } catch (const std::exception& e) {
    std::cerr << "app: error: " << e.what() << "\n";
    return 1;
  }
}
