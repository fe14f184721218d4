// A 5x7 bitmap font for the few words and numbers `render` writes on its pictures (value ranges,
// property names, view names). Upper-case letters, digits, some punctuation and the signs <= and
// >= (kLessEqual, kGreaterEqual); lower-case letters are drawn as upper-case, other characters as
// '?'.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace meshsal::font {

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;
inline constexpr int kAdvance = kGlyphWidth + 1;  ///< one blank column between characters
inline constexpr char kLessEqual = '\x01';        ///< the glyph of the sign "less than or equal"
inline constexpr char kGreaterEqual = '\x02';     ///< the glyph of "greater than or equal"

/// Rows of the glyph, top to bottom; bit 4 is the leftmost column.
std::array<std::uint8_t, kGlyphHeight> glyph(char c);

/// Width in pixels of `text` drawn at integer `scale` (no trailing blank column).
inline int text_width(const std::string& text, int scale) {
  return text.empty() ? 0 : (static_cast<int>(text.size()) * kAdvance - 1) * scale;
}

}  // namespace meshsal::font
