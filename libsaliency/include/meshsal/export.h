// meshsal/export.h: per-vertex results in formats other programs read, in the input file's vertex
// order and count (copies made at non-manifold spots are folded back onto their file vertex).
#pragma once

#include <meshsal/colormap.h>
#include <meshsal/mesh.h>

#include <string>
#include <vector>

namespace meshsal {

/// One value per input-file vertex, from a float or int vertex property of the mesh. A file vertex
/// with copies takes the value of the file vertex itself (vertex i < n_source).
std::vector<double> source_values(const Mesh& mesh, const std::string& property);

/// Values one per line ("%.9g"), loadable with numpy.loadtxt. Atomic; "-" = stdout.
void write_values_txt(const std::vector<double>& values, const std::string& path);

struct PlyExport {
  /// Colour source: "" for none; a float property goes through `map` over [lo, hi] (the
  /// property's own range when lo >= hi); an int property (ids) gets categorical colours.
  std::string color_property;
  ColorMap map = ColorMap::Viridis;
  double lo = 0.0, hi = 1.0;
  /// Float property written as the per-vertex `quality` (MeshLab reads it); "" for none.
  std::string quality_property;
  bool binary = true;
};

/// Writes a PLY with the input file's vertices (positions, optional colour and quality) and the
/// mesh's triangles mapped back to file vertices. Atomic; "-" = stdout.
void write_ply(const Mesh& mesh, const std::string& path, const PlyExport& options);

}  // namespace meshsal
