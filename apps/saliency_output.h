// apps/saliency_output.h: how meshsal-smooth and meshsal write the final map, chosen by OUTPUT's
// extension: .om (the mesh with every property), .ply (viridis vertex colours and the value as the
// per-vertex `quality` MeshLab reads), .txt (one value per line, input vertex order).
#pragma once

#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>

#include <string>

namespace meshsal::cli {

/// Refuses an OUTPUT whose extension is none of .om .ply .txt (before any work is done).
inline void check_saliency_output(const std::string& output) {
  const std::string f = format_of(output);
  if (f != "om" && f != "ply" && f != "txt")
    throw OptionError("OUTPUT must end in .om, .ply or .txt (or be - for .om on stdout)");
}

inline void write_saliency_output(const Mesh& mesh, const std::string& output) {
  const std::string f = format_of(output);
  const std::string name = props::saliency.name;
  if (f == "om") {
    write_mesh(mesh, output);
  } else if (f == "ply") {
    PlyExport ply;
    ply.color_property = name;
    ply.map = ColorMap::Viridis;
    ply.lo = 0.0, ply.hi = 1.0;
    ply.quality_property = name;
    write_ply(mesh, output, ply);
  } else {
    write_values_txt(source_values(mesh, name), output);
  }
}

}  // namespace meshsal::cli
