// meshsal/colormap.h: colour maps shared by every output that shows values to a person
// (coloured PLY, rendered PNG).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace meshsal {

using RGB = std::array<std::uint8_t, 3>;

enum class ColorMap {
  Viridis,  ///< perceptually uniform, dark blue (0) to yellow (1); the default
  Magma,    ///< perceptually uniform, black (0) to light yellow (1)
  Turbo,    ///< rainbow-like but smooth; for seeing fine differences, not for judging magnitude
  Gray,     ///< black (0) to white (1)
};

/// Parses "viridis", "magma", "turbo", "gray"; throws OptionError otherwise.
ColorMap parse_colormap(const std::string& name);
const char* colormap_name(ColorMap map);

/// The colour of t in [0,1] (clamped; NaN gives mid gray).
RGB colormap(ColorMap map, double t);

/// A categorical colour for an id: ids that differ get visibly different colours (golden-ratio
/// hue steps, alternating lightness), negative ids are gray.
RGB categorical_color(int id);

/// Categorical colours for ids on a mesh: a greedy colouring of the id adjacency graph (ids that
/// touch get different palette entries) over a 20-colour palette. `ids` are per vertex,
/// `edges` the mesh's vertex pairs. Returns one colour per id value (index = id).
std::vector<RGB> distinct_id_colors(const std::vector<int>& ids,
                                    const std::vector<std::pair<int, int>>& edges);

}  // namespace meshsal
