// read_obj.cpp: meshsal's own reader of Wavefront OBJ (readers.h).
//
// Why not OpenMesh's: it opens the files that `mtllib` names, relative to the mesh's folder, so a
// line such as `mtllib ../../../../dev/zero` makes it read for ever (measured: killed after 10 s,
// memory growing). meshsal needs only `v` and `f`; every other line (vt, vn, g, o, s, usemtl,
// mtllib, l, p, comments) is skipped without being followed.
//   v x y z [w | r g b]    coordinates read as float as OpenMesh read them (text_numbers.h)
//   f a b c ...            each corner `i`, `i/t`, `i//n` or `i/t/n`; i from 1, or negative:
//                          relative to the vertices read so far (-1 is the last one)
#include "readers.h"
#include "text_numbers.h"

#include <meshsal/error.h>

#include <charconv>
#include <cmath>
#include <climits>
#include <cstdint>

namespace meshsal {
namespace detail {
namespace {

// The next whitespace-separated token of a line, advancing `pos`.
std::string_view next_token(std::string_view line, std::size_t& pos) {
  while (pos < line.size() && is_space(line[pos])) ++pos;
  const std::size_t begin = pos;
  while (pos < line.size() && !is_space(line[pos])) ++pos;
  return line.substr(begin, pos - begin);
}

}  // namespace

void read_obj(std::string_view bytes, const std::string& where, PolygonSoup& out) {
  out = PolygonSoup();
  std::size_t line_no = 0, begin = 0;
  auto fail = [&](const std::string& what) {
    throw InputError(where + ": line " + std::to_string(line_no) + ": " + what);
  };
  while (begin < bytes.size()) {
    std::size_t end = bytes.find('\n', begin);
    if (end == std::string_view::npos) end = bytes.size();
    const std::string_view line = bytes.substr(begin, end - begin);
    begin = end + 1;
    ++line_no;
    std::size_t pos = 0;
    const std::string_view key = next_token(line, pos);
    if (key == "v") {
      float x[3];
      for (float& c : x) {
        const std::string_view tok = next_token(line, pos);
        if (tok.empty()) fail("a vertex needs 3 coordinates");
        const Parsed r = parse_float(tok, c);
        if (r == Parsed::not_a_number) fail(quoted(tok) + " is not a number");
        if (r == Parsed::non_finite || !std::isfinite(c))
          fail("vertex " + std::to_string(out.points.size()) + " has a non-finite coordinate");
      }
      out.points.emplace_back(x[0], x[1], x[2]);
    } else if (key == "f") {
      out.face_start.push_back(static_cast<int>(out.face_corners.size()));
      const std::int64_t n = static_cast<std::int64_t>(out.points.size());
      for (std::string_view tok = next_token(line, pos); !tok.empty(); tok = next_token(line, pos)) {
        const std::string_view index = tok.substr(0, tok.find('/'));
        std::int64_t i = 0;
        const auto r = std::from_chars(index.data(), index.data() + index.size(), i);
        if (r.ec != std::errc() || r.ptr != index.data() + index.size() || i == 0)
          fail(quoted(tok) + " is not a vertex index");
        i = i < 0 ? n + i : i - 1;  // negative: relative to the vertices so far
        // forward references are resolved when the whole file is read; out of range is counted
        if (i < 0 || i > INT32_MAX) i = -1;
        out.face_corners.push_back(static_cast<int>(i));
      }
    }
    // anything else: not needed here, and never followed (mtllib)
  }
  const std::int64_t n = static_cast<std::int64_t>(out.points.size());
  std::size_t bad_faces = 0;
  for (std::size_t f = 0; f < out.face_start.size(); ++f) {
    const std::size_t b = out.face_start[f];
    const std::size_t e = f + 1 < out.face_start.size() ? out.face_start[f + 1] : out.face_corners.size();
    for (std::size_t k = b; k < e; ++k)
      if (out.face_corners[k] < 0 || out.face_corners[k] >= n) {
        ++bad_faces;
        break;
      }
  }
  if (bad_faces)
    throw InputError(where + ": " + std::to_string(bad_faces) + " face(s) refer to vertices that do not exist");
}

}  // namespace detail
}  // namespace meshsal
