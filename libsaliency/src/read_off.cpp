// read_off.cpp: meshsal's own reader of OFF files (readers.h).
//
// Why not OpenMesh's reader: it trusts the counts (a vertex count of 4294967295 reserves gigabytes,
// and its loops then run that many times past the end of the data), it goes on after a malformed
// number (the stream fails and every later value is garbage or left as it was), and it knows no
// '#' comments. This reader checks every count against the bytes that are left before it
// allocates anything, and refuses whatever it cannot read as a number where one is needed.
//
// What it reads; on every file that OpenMesh 9 read correctly it gives the same points and faces:
//   line 1: [ST][C][N]OFF [BINARY]. The prefixes say what follows the coordinates of a vertex:
//           N a normal (3 numbers), C a colour, ST a texture coordinate. 4OFF and nOFF (points of
//           another dimension) are refused, as OpenMesh did.
//   ASCII:  the counts "vertices faces [edges]" (also on line 1, after OFF); then one vertex a
//           line, "x y z [nx ny nz]", the rest of the line (colour, texture coordinate) skipped;
//           then one face a line, "n i_1 .. i_n", the rest of the line (a colour) skipped. Numbers
//           may run over line ends, as in OpenMesh's stream reading. '#' starts a comment that runs
//           to the end of the line.
//   BINARY: OpenMesh's variant, little-endian: u32 vertex, face and edge counts; per vertex 3 f32
//           [3 f32 normal] [3 i32 colour] [2 f32 texture coordinate]; per face u32 n, n u32
//           indices (face colours are not part of it).
// Coordinates are rounded to float, as OpenMesh did (it read them into a Vec3f), text numbers with
// the same rounding as its stream extraction (correctly rounded, subnormals kept, a value too small
// for a float becomes a signed zero).
#include "readers.h"
#include "text_numbers.h"

#include <meshsal/error.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace meshsal {
namespace detail {
namespace {

constexpr std::uint64_t kMaxCount = static_cast<std::uint64_t>(std::numeric_limits<int>::max());


// ---------------------------------------------------------------------------------------------
// Tokenizer: whitespace-separated words, '#' comments to the end of the line, line numbers for
// the messages (counted only when a message needs one).

class Text {
public:
  Text(std::string_view bytes, std::size_t pos, const std::string& where)
      : bytes_(bytes), pos_(pos), where_(where) {}

  std::size_t left() const { return bytes_.size() - pos_; }

  // The next word; empty at the end of the bytes.
  std::string_view token() {
    skip_blanks();
    const std::size_t start = pos_;
    while (pos_ < bytes_.size() && !is_space(bytes_[pos_]) && bytes_[pos_] != '#') ++pos_;
    last_ = start;
    return bytes_.substr(start, pos_ - start);
  }

  // Skips the rest of the current line (whatever it holds) and its line end.
  void next_line() {
    const void* nl = std::memchr(bytes_.data() + pos_, '\n', bytes_.size() - pos_);
    pos_ = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - bytes_.data()) + 1 : bytes_.size();
  }

  // Whether a word follows on the current line (comments do not count).
  bool word_on_this_line() const {
    std::size_t p = pos_;
    while (p < bytes_.size() && bytes_[p] != '\n' && is_space(bytes_[p])) ++p;
    return p < bytes_.size() && bytes_[p] != '\n' && bytes_[p] != '#';
  }

  // Whether the next line that holds a word holds exactly one word, an integer (the current line
  // holds none). Looks ahead only; reads each byte at most once more.
  bool next_word_line_is_one_integer() const {
    std::size_t p = pos_;
    for (;;) {  // find the first word, remembering where its line ends
      while (p < bytes_.size() && is_space(bytes_[p])) ++p;
      if (p < bytes_.size() && bytes_[p] == '#') {
        while (p < bytes_.size() && bytes_[p] != '\n') ++p;
        continue;
      }
      break;
    }
    const std::size_t start = p;
    while (p < bytes_.size() && !is_space(bytes_[p]) && bytes_[p] != '#') ++p;
    std::int64_t v;
    if (start == p || !parse_integer(bytes_.substr(start, p - start), v)) return false;
    while (p < bytes_.size() && bytes_[p] != '\n' && is_space(bytes_[p])) ++p;
    return p >= bytes_.size() || bytes_[p] == '\n' || bytes_[p] == '#';
  }

  // "where: line N: what", N the line of the last word read.
  [[noreturn]] void fail_here(const std::string& what) const {
    std::size_t line = 1;
    for (std::size_t i = 0; i < last_ && i < bytes_.size(); ++i) line += bytes_[i] == '\n';
    fail(where_, "line " + std::to_string(line) + ": " + what);
  }
  [[noreturn]] static void fail(const std::string& where, const std::string& what) {
    throw InputError(where + ": " + what);
  }

private:
  void skip_blanks() {
    while (pos_ < bytes_.size()) {
      const char c = bytes_[pos_];
      if (is_space(c)) {
        ++pos_;
      } else if (c == '#') {
        next_line();
      } else {
        break;
      }
    }
  }

  std::string_view bytes_;
  std::size_t pos_;
  std::size_t last_ = 0;
  const std::string& where_;
};

// ---------------------------------------------------------------------------------------------
// Header: the keyword on line 1

struct OffHeader {
  bool texcoords = false, colours = false, normals = false, binary = false;
  std::size_t body = 0;  // where the text after the keyword starts (or, binary, the data)
};

OffHeader parse_header(std::string_view bytes, const std::string& where) {
  OffHeader h;
  std::size_t p = 0;
  auto at = [&](std::string_view s) { return bytes.substr(p, s.size()) == s; };
  auto first_word = [&] {
    std::size_t end = 0;
    while (end < bytes.size() && !is_space(bytes[end])) ++end;
    return quoted(bytes.substr(0, end));
  };
  if (at("ST")) h.texcoords = true, p += 2;
  if (at("C")) h.colours = true, p += 1;
  if (at("N")) h.normals = true, p += 1;
  bool other_dimension = false;
  if (at("4")) other_dimension = true, p += 1;
  if (at("n")) other_dimension = true, p += 1;
  if (!at("OFF"))
    Text::fail(where, "not an OFF file (it starts with " + first_word() + ", not [ST][C][N]OFF)");
  if (other_dimension)
    Text::fail(where, "4OFF and nOFF files (points of a dimension other than 3) are not supported");
  p += 3;
  if (p < bytes.size() && !is_space(bytes[p]) && bytes[p] != '#')
    Text::fail(where, "not an OFF file (it starts with " + first_word() + ", not [ST][C][N]OFF)");
  std::size_t q = p;
  while (q < bytes.size() && (bytes[q] == ' ' || bytes[q] == '\t')) ++q;
  if (bytes.substr(q, 6) == "BINARY") {
    // The data starts after the line end, as in OpenMesh (which reads the first line whole).
    h.binary = true;
    const std::size_t nl = bytes.find('\n', q);
    h.body = nl == std::string_view::npos ? bytes.size() : nl + 1;
  } else {
    h.body = p;
  }
  return h;
}

// ---------------------------------------------------------------------------------------------
// ASCII body

// The vertex and face counts against the bytes left (plus `slack`), at the least size of a vertex
// and of a face, before anything is reserved; then against what the soup's int indices can hold.
void check_counts(std::uint64_t nv, std::uint64_t nf, std::uint64_t vertex_bytes, std::uint64_t face_bytes,
                  std::uint64_t left, std::uint64_t slack, const std::string& where) {
  const std::uint64_t room = left + slack;
  if (nv > room / vertex_bytes)
    Text::fail(where, "header declares " + std::to_string(nv) + " vertices but only " + std::to_string(left) +
                          " bytes follow");
  if (nf > (room - nv * vertex_bytes) / face_bytes)
    Text::fail(where, "header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                          " faces but only " + std::to_string(left) + " bytes follow");
  if (nv > kMaxCount) Text::fail(where, "too many vertices (" + std::to_string(nv) + ")");
  if (nf > kMaxCount) Text::fail(where, "too many faces (" + std::to_string(nf) + ")");
}

// A count in the header: a non-negative integer.
std::uint64_t read_count(Text& text, const char* what) {
  const std::string_view tok = text.token();
  if (tok.empty()) text.fail_here(std::string("truncated: no ") + what);
  std::int64_t v;
  if (!parse_integer(tok, v)) text.fail_here(std::string("expected the ") + what + ", found " + quoted(tok));
  if (v < 0) text.fail_here(std::string("negative ") + what + " " + std::to_string(v));
  return static_cast<std::uint64_t>(v);
}

// The counts "vertices faces [edges]", checked against the bytes that follow: at least 2 bytes a
// number (a digit and a separator) for each of the vertices' numbers and each face's count.
void read_counts(Text& text, const OffHeader& h, const std::string& where, std::uint64_t& nv, std::uint64_t& nf) {
  nv = read_count(text, "vertex count");
  nf = read_count(text, "face count");
  // The edge count is optional (some writers leave it out; OpenMesh then took the first
  // coordinate for it): on the line of the face count, or alone on the next line.
  if (text.word_on_this_line() || text.next_word_line_is_one_integer()) read_count(text, "edge count");
  text.next_line();

  // (slack 1: the last number of the file needs no separator after it)
  check_counts(nv, nf, 2 * (h.normals ? 6 : 3), 2, text.left(), 1, where);
}

void read_ascii(std::string_view bytes, const std::string& where, const OffHeader& h, PolygonSoup& soup) {
  Text text(bytes, h.body, where);
  std::uint64_t nv, nf;
  read_counts(text, h, where, nv, nf);

  // Vertices: x y z [nx ny nz], then the rest of the line is skipped (OpenMesh read the colour and
  // texture coordinate from there, which meshsal does not keep).
  soup.points.reserve(nv);
  for (std::uint64_t v = 0; v < nv; ++v) {
    float c[3];
    for (float& x : c) {
      const std::string_view tok = text.token();
      if (tok.empty())
        Text::fail(where, "truncated: " + std::to_string(v) + " of " + std::to_string(nv) + " vertices");
      switch (parse_float(tok, x)) {
        case Parsed::number: break;
        case Parsed::non_finite: Text::fail(where, "vertex " + std::to_string(v) + " has a non-finite coordinate");
        case Parsed::not_a_number:
          text.fail_here("vertex " + std::to_string(v) + ": expected a coordinate, found " + quoted(tok));
      }
    }
    for (int k = 0; h.normals && k < 3; ++k) {  // not kept, but they must be there and be numbers
      const std::string_view tok = text.token();
      if (tok.empty())
        Text::fail(where, "truncated: " + std::to_string(v) + " of " + std::to_string(nv) + " vertices");
      if (number_syntax(tok) == Parsed::not_a_number)
        text.fail_here("vertex " + std::to_string(v) + ": expected a normal coordinate, found " + quoted(tok));
    }
    text.next_line();
    soup.points.emplace_back(c[0], c[1], c[2]);
  }

  // Faces: n i_1 .. i_n, then the rest of the line (a colour) is skipped.
  soup.face_start.reserve(nf);
  soup.face_corners.reserve(std::min<std::uint64_t>(3 * nf, text.left() / 2));
  for (std::uint64_t f = 0; f < nf; ++f) {
    const std::string_view tok = text.token();
    if (tok.empty())
      Text::fail(where, "truncated: " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    std::int64_t n;
    if (!parse_integer(tok, n) || n < 0)
      text.fail_here("face " + std::to_string(f) + ": expected its number of corners, found " + quoted(tok));
    if (static_cast<std::uint64_t>(n) > (text.left() + 1) / 2)
      text.fail_here("face " + std::to_string(f) + " declares " + std::to_string(n) +
                     " corners but only " + std::to_string(text.left()) + " bytes follow");
    if (soup.face_corners.size() + static_cast<std::uint64_t>(n) > kMaxCount) Text::fail(where, "too many face corners");
    soup.face_start.push_back(static_cast<int>(soup.face_corners.size()));
    for (std::int64_t k = 0; k < n; ++k) {
      const std::string_view t = text.token();
      if (t.empty())
        Text::fail(where, "truncated: " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
      std::int64_t i;
      if (!parse_integer(t, i))
        text.fail_here("face " + std::to_string(f) + ": expected a vertex index, found " + quoted(t));
      if (i < 0 || static_cast<std::uint64_t>(i) >= nv)
        Text::fail(where, "face " + std::to_string(f) + " refers to vertex " + std::to_string(i) +
                              ", the file has " + std::to_string(nv));
      soup.face_corners.push_back(static_cast<int>(i));
    }
    text.next_line();
  }
  // Whatever follows the faces is not read, as in OpenMesh.
}

// ---------------------------------------------------------------------------------------------
// Binary body

std::uint32_t load_u32_le(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 | std::uint32_t(b[3]) << 24;
}

float load_f32_le(const char* p) {
  const std::uint32_t u = load_u32_le(p);
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

void read_binary(std::string_view bytes, const std::string& where, const OffHeader& h, PolygonSoup& soup) {
  std::size_t pos = h.body;
  auto left = [&] { return static_cast<std::uint64_t>(bytes.size() - pos); };
  if (left() < 12) Text::fail(where, "truncated: the binary header needs 12 bytes, " + std::to_string(left()) + " follow");
  const std::uint64_t nv = load_u32_le(bytes.data() + pos), nf = load_u32_le(bytes.data() + pos + 4);
  pos += 12;  // the edge count is not used

  const std::uint64_t vertex_bytes = 12 + (h.normals ? 12 : 0) + (h.colours ? 12 : 0) + (h.texcoords ? 8 : 0);
  check_counts(nv, nf, vertex_bytes, 4, left(), 0, where);

  soup.points.reserve(nv);
  for (std::uint64_t v = 0; v < nv; ++v, pos += vertex_bytes) {
    const char* p = bytes.data() + pos;
    const float x = load_f32_le(p), y = load_f32_le(p + 4), z = load_f32_le(p + 8);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      Text::fail(where, "vertex " + std::to_string(v) + " has a non-finite coordinate");
    soup.points.emplace_back(x, y, z);
  }

  soup.face_start.reserve(nf);
  soup.face_corners.reserve(std::min<std::uint64_t>(3 * nf, left() / 4));
  for (std::uint64_t f = 0; f < nf; ++f) {
    if (left() < 4)
      Text::fail(where, "truncated: " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    const std::uint64_t n = load_u32_le(bytes.data() + pos);
    pos += 4;
    if (n > left() / 4)
      Text::fail(where, "face " + std::to_string(f) + " declares " + std::to_string(n) +
                            " corners but only " + std::to_string(left()) + " bytes follow");
    if (soup.face_corners.size() + n > kMaxCount) Text::fail(where, "too many face corners");
    soup.face_start.push_back(static_cast<int>(soup.face_corners.size()));
    for (std::uint64_t k = 0; k < n; ++k, pos += 4) {
      const std::uint64_t i = load_u32_le(bytes.data() + pos);
      if (i >= nv)
        Text::fail(where, "face " + std::to_string(f) + " refers to vertex " + std::to_string(i) +
                              ", the file has " + std::to_string(nv));
      soup.face_corners.push_back(static_cast<int>(i));
    }
  }
}

}  // namespace

void read_off(std::string_view bytes, const std::string& where, PolygonSoup& out) {
  const OffHeader h = parse_header(bytes, where);
  PolygonSoup soup;
  if (h.binary) {
    read_binary(bytes, where, h, soup);
  } else {
    read_ascii(bytes, where, h, soup);
  }
  out = std::move(soup);
}

}  // namespace detail
}  // namespace meshsal
