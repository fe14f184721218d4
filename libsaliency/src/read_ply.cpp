// read_ply.cpp: meshsal's own reader of PLY files (readers.h).
//
// Why not OpenMesh's reader: it trusts every count (an element or list count of 4294967295 makes
// it reserve gigabytes or loop for minutes past the end of the data), a header without end_header
// makes it loop for ever, and a malformed value leaves the stream failed while it goes on reading.
// This reader parses the header first, checks each element's count against the bytes that are
// left (binary: the exact row size; ASCII: at least 2 bytes a value) and each list's count the same
// way before it allocates or loops, and refuses every value it cannot read.
//
// What it reads; on every file that OpenMesh 9 read correctly it gives the same points and faces:
//   header: "ply", "format ascii|binary_little_endian|binary_big_endian <version>", "element
//           <name> <count>", "property <type> <name>" (OpenMesh also took "<name> <type>"),
//           "property list <count type> <type> <name>", "comment ...", "obj_info ...",
//           "end_header". Types: char uchar short ushort int uint float double and int8 uint8
//           int16 uint16 int32 uint32 float32 float64.
//   data:   the elements in header order. Element "vertex" gives the points from its scalar
//           properties x, y and z (any type; rounded to float as OpenMesh did); element "face"
//           gives the polygons from its integer list property vertex_indices (or vertex_index).
//           Every other property and element is skipped; reading stops once both are read
//           (OpenMesh did not look past the faces either).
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

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw InputError(where + ": " + what);
}


// ---------------------------------------------------------------------------------------------
// Header

enum class Format { ascii, binary_le, binary_be };

enum class Type { i8, u8, i16, u16, i32, u32, f32, f64 };

std::size_t size_of(Type t) {
  switch (t) {
    case Type::i8: case Type::u8: return 1;
    case Type::i16: case Type::u16: return 2;
    case Type::i32: case Type::u32: case Type::f32: return 4;
    case Type::f64: return 8;
  }
  return 0;  // not reached
}

bool is_integer(Type t) { return t != Type::f32 && t != Type::f64; }

bool type_named(std::string_view s, Type& t) {
  struct Name { const char* name; Type type; };
  static const Name names[] = {
      {"char", Type::i8},    {"int8", Type::i8},     {"uchar", Type::u8},    {"uint8", Type::u8},
      {"short", Type::i16},  {"int16", Type::i16},   {"ushort", Type::u16},  {"uint16", Type::u16},
      {"int", Type::i32},    {"int32", Type::i32},   {"uint", Type::u32},    {"uint32", Type::u32},
      {"float", Type::f32},  {"float32", Type::f32}, {"double", Type::f64},  {"float64", Type::f64}};
  for (const Name& n : names)
    if (s == n.name) return t = n.type, true;
  return false;
}

// What a property is to this reader.
enum class Role { skip, x, y, z, corners };

struct Property {
  std::string name;
  bool is_list = false;
  Type count_type = Type::u8;  // lists only
  Type type = Type::f32;
  Role role = Role::skip;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

struct Header {
  Format format = Format::ascii;
  std::vector<Element> elements;
  int vertex = -1, face = -1;  // indices into elements
  std::size_t data = 0;        // offset of the first byte after the header
};

// The header's lines, split into words ('\r' counts as a blank, so CRLF files read the same).
class HeaderLines {
public:
  explicit HeaderLines(std::string_view bytes) : bytes_(bytes) {}

  // The next line's words; false at the end of the bytes (a line without '\n' at the end counts).
  bool next(std::vector<std::string_view>& words) {
    if (pos_ >= bytes_.size()) return false;
    ++line_;
    const std::size_t nl = bytes_.find('\n', pos_);
    const std::size_t end = nl == std::string_view::npos ? bytes_.size() : nl;
    words.clear();
    std::size_t p = pos_;
    while (p < end) {
      while (p < end && is_space(bytes_[p])) ++p;
      const std::size_t start = p;
      while (p < end && !is_space(bytes_[p])) ++p;
      if (p > start) words.push_back(bytes_.substr(start, p - start));
    }
    pos_ = nl == std::string_view::npos ? bytes_.size() : nl + 1;
    return true;
  }
  std::size_t line() const { return line_; }
  std::size_t pos() const { return pos_; }

private:
  std::string_view bytes_;
  std::size_t pos_ = 0, line_ = 0;
};

Header parse_header(std::string_view bytes, const std::string& where) {
  HeaderLines lines(bytes);
  std::vector<std::string_view> w;
  if (!lines.next(w) || w.size() != 1 || (w[0] != "ply" && w[0] != "PLY"))
    fail(where, "not a PLY file (the first line is not 'ply')");
  auto bad = [&](const std::string& what) { fail(where, "line " + std::to_string(lines.line()) + ": " + what); };

  Header h;
  bool have_format = false, ended = false;
  while (!ended && lines.next(w)) {
    if (w.empty()) continue;
    const std::string_view key = w[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      if (w.size() != 1) bad("unexpected words after end_header");
      ended = true;
    } else if (key == "format") {
      if (have_format) bad("a second format line");
      float version;
      if (w.size() != 3 || parse_float(w[2], version) != Parsed::number)
        bad("expected 'format <ascii|binary_little_endian|binary_big_endian> <version>'");
      if (w[1] == "ascii") h.format = Format::ascii;
      else if (w[1] == "binary_little_endian") h.format = Format::binary_le;
      else if (w[1] == "binary_big_endian") h.format = Format::binary_be;
      else bad("unknown format " + quoted(w[1]));
      have_format = true;
    } else if (key == "element") {
      std::int64_t count = 0;
      if (w.size() != 3 || !parse_integer(w[2], count))
        bad("expected 'element <name> <count>'");
      if (count < 0) bad("negative element count " + std::to_string(count));
      Element e;
      e.name = std::string(w[1]);
      e.count = static_cast<std::uint64_t>(count);
      const int index = static_cast<int>(h.elements.size());
      if (e.name == "vertex" || e.name == "face") {
        int& slot = e.name == "vertex" ? h.vertex : h.face;
        if (slot >= 0) bad("a second '" + e.name + "' element");
        slot = index;
      }
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) bad("a property before any element");
      Property p;
      if (w.size() >= 2 && w[1] == "list") {
        if (w.size() != 5) bad("expected 'property list <count type> <type> <name>'");
        if (!type_named(w[2], p.count_type)) bad("unknown property type " + quoted(w[2]));
        if (!type_named(w[3], p.type)) bad("unknown property type " + quoted(w[3]));
        if (!is_integer(p.count_type)) bad("a list count of a floating-point type");
        p.is_list = true;
        p.name = std::string(w[4]);
      } else {
        if (w.size() != 3) bad("expected 'property <type> <name>'");
        // OpenMesh also took "property <name> <type>", as some writers have it.
        if (type_named(w[1], p.type)) p.name = std::string(w[2]);
        else if (type_named(w[2], p.type)) p.name = std::string(w[1]);
        else bad("unknown property type " + quoted(w[1]));
      }
      Element& e = h.elements.back();
      const int index = static_cast<int>(h.elements.size()) - 1;
      if (index == h.vertex && (p.name == "x" || p.name == "y" || p.name == "z")) {
        if (p.is_list) bad("vertex coordinate '" + p.name + "' is a list");
        for (const Property& q : e.properties)
          if (q.name == p.name) bad("a second vertex property '" + p.name + "'");
        p.role = p.name == "x" ? Role::x : p.name == "y" ? Role::y : Role::z;
      }
      if (index == h.face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        for (const Property& q : e.properties)
          if (q.role == Role::corners) bad("both vertex_indices and vertex_index");
        if (!is_integer(p.type)) bad("face vertex indices of a floating-point type");
        p.role = Role::corners;
      }
      e.properties.push_back(std::move(p));
    } else {
      bad("unknown header keyword " + quoted(key));
    }
  }
  if (!ended) fail(where, "truncated header (no end_header line)");
  if (!have_format) fail(where, "no format line in the header");
  if (h.vertex < 0) fail(where, "no 'vertex' element in the header");
  bool has[3] = {false, false, false};
  for (const Property& p : h.elements[h.vertex].properties)
    if (p.role == Role::x || p.role == Role::y || p.role == Role::z)
      has[static_cast<int>(p.role) - static_cast<int>(Role::x)] = true;
  for (int k = 0; k < 3; ++k)
    if (!has[k]) fail(where, std::string("the vertex element has no property '") + "xyz"[k] + "'");
  if (h.face >= 0) {
    bool corners = false;
    for (const Property& p : h.elements[h.face].properties) corners |= p.role == Role::corners;
    if (!corners) fail(where, "the face element has no list property vertex_indices");
  }
  h.data = lines.pos();
  return h;
}

// ---------------------------------------------------------------------------------------------
// Element readers. Both fill the soup the same way; they differ in how one value is read.

std::string count_message(const Element& e, std::uint64_t left) {
  const std::string what = e.name == "vertex" ? "vertices" : e.name == "face" ? "faces" : "'" + e.name + "' elements";
  return "header declares " + std::to_string(e.count) + " " + what + " but only " + std::to_string(left) +
         " bytes follow";
}

std::string truncated_message(const Element& e, std::uint64_t row) {
  const std::string what = e.name == "vertex" ? "vertices" : e.name == "face" ? "faces" : "'" + e.name + "' elements";
  return "truncated: " + std::to_string(row) + " of " + std::to_string(e.count) + " " + what;
}

// Binary values. Every read has been checked against the bytes before.
class BinaryData {
public:
  BinaryData(std::string_view bytes, std::size_t pos, bool big_endian)
      : bytes_(bytes), pos_(pos), big_endian_(big_endian) {}

  std::uint64_t left() const { return bytes_.size() - pos_; }
  void skip(std::uint64_t n) { pos_ += static_cast<std::size_t>(n); }

  // The value of an integer type (the header refuses floating-point list counts and indices).
  std::int64_t integer(Type t) {
    switch (t) {
      case Type::i8: return static_cast<std::int8_t>(raw(1));
      case Type::u8: return static_cast<std::uint8_t>(raw(1));
      case Type::i16: return static_cast<std::int16_t>(raw(2));
      case Type::u16: return static_cast<std::uint16_t>(raw(2));
      case Type::i32: return static_cast<std::int32_t>(raw(4));
      case Type::u32: return static_cast<std::uint32_t>(raw(4));
      case Type::f32: case Type::f64: break;  // not reached: the header refuses such counts and indices
    }
    return 0;
  }

  // The value as a float: float32 as it is, float64 rounded (as OpenMesh did), integers converted.
  float real(Type t) {
    switch (t) {
      case Type::f32: {
        const auto u = static_cast<std::uint32_t>(raw(4));
        float f;
        std::memcpy(&f, &u, sizeof f);
        return f;
      }
      case Type::f64: {
        const std::uint64_t u = raw(8);
        double d;
        std::memcpy(&d, &u, sizeof d);
        return static_cast<float>(d);
      }
      default: return static_cast<float>(integer(t));
    }
  }

private:
  std::uint64_t raw(std::size_t n) {
    const auto* b = reinterpret_cast<const unsigned char*>(bytes_.data() + pos_);
    pos_ += n;
    std::uint64_t u = 0;
    if (big_endian_) {
      for (std::size_t i = 0; i < n; ++i) u = u << 8 | b[i];
    } else {
      for (std::size_t i = n; i-- > 0;) u = u << 8 | b[i];
    }
    return u;
  }

  std::string_view bytes_;
  std::size_t pos_;
  bool big_endian_;
};

// ASCII values: whitespace-separated words, read as a stream (line ends mean nothing, as in
// OpenMesh's reader).
class TextData {
public:
  TextData(std::string_view bytes, std::size_t pos) : bytes_(bytes), pos_(pos) {}

  std::uint64_t left() const { return bytes_.size() - pos_; }

  // The next word; empty at the end of the bytes.
  std::string_view word() {
    while (pos_ < bytes_.size() && is_space(bytes_[pos_])) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < bytes_.size() && !is_space(bytes_[pos_])) ++pos_;
    last_ = start;
    return bytes_.substr(start, pos_ - start);
  }

  std::size_t line_of_last_word() const {
    std::size_t line = 1;
    for (std::size_t i = 0; i < last_; ++i) line += bytes_[i] == '\n';
    return line;
  }

private:
  std::string_view bytes_;
  std::size_t pos_;
  std::size_t last_ = 0;
};

class ElementReader {
public:
  ElementReader(std::string_view bytes, const std::string& where, const Header& h, PolygonSoup& soup)
      : where_(where), header_(h), soup_(soup), binary_(bytes, h.data, h.format == Format::binary_be),
        text_(bytes, h.data) {}

  void read_all() {
    bool have_vertices = false, have_faces = header_.face < 0;
    for (std::size_t e = 0; e < header_.elements.size() && !(have_vertices && have_faces); ++e) {
      read_element(header_.elements[e]);
      have_vertices |= static_cast<int>(e) == header_.vertex;
      have_faces |= static_cast<int>(e) == header_.face;
    }
  }

private:
  bool ascii() const { return header_.format == Format::ascii; }
  std::uint64_t left() const { return ascii() ? text_.left() : binary_.left(); }
  // What counts are checked against: the bytes left, in ASCII one more (the last value of the file
  // needs no separator after it).
  std::uint64_t capacity() const { return ascii() ? text_.left() + 1 : binary_.left(); }

  // At least this many bytes a row: binary the scalars and list counts, ASCII 2 a value.
  std::uint64_t min_row_bytes(const Element& e) const {
    std::uint64_t n = 0;
    for (const Property& p : e.properties) n += ascii() ? 2 : size_of(p.is_list ? p.count_type : p.type);
    return n;
  }

  void read_element(const Element& e) {
    const std::uint64_t row_bytes = min_row_bytes(e);
    if (row_bytes == 0) return;  // no properties: the rows take no bytes
    if (e.count > capacity() / row_bytes) fail(where_, count_message(e, left()));
    const bool is_vertex = &e == &header_.elements[header_.vertex];
    const bool is_face = header_.face >= 0 && &e == &header_.elements[header_.face];
    if ((is_vertex || is_face) && e.count > kMaxCount)  // the soup's indices are ints
      fail(where_, "too many " + std::string(is_vertex ? "vertices" : "faces") + " (" + std::to_string(e.count) + ")");

    bool fixed_rows = !ascii();
    for (const Property& p : e.properties) fixed_rows &= !p.is_list && p.role == Role::skip;
    if (fixed_rows) {  // an element skipped whole: binary rows of one size
      binary_.skip(e.count * row_bytes);
      return;
    }
    if (is_vertex) soup_.points.reserve(e.count);
    if (is_face) {  // three corners a face, if the bytes left can hold them
      std::uint64_t corner_bytes = 2;
      for (const Property& p : e.properties)
        if (p.role == Role::corners && !ascii()) corner_bytes = size_of(p.type);
      soup_.face_start.reserve(e.count);
      soup_.face_corners.reserve(std::min<std::uint64_t>(3 * e.count, capacity() / corner_bytes));
    }
    for (std::uint64_t row = 0; row < e.count; ++row) {
      float c[3] = {0, 0, 0};
      for (const Property& p : e.properties) {
        switch (p.role) {
          case Role::x: c[0] = coordinate(e, row, p); break;
          case Role::y: c[1] = coordinate(e, row, p); break;
          case Role::z: c[2] = coordinate(e, row, p); break;
          case Role::corners: corners(e, row, p); break;
          case Role::skip: skip(e, row, p); break;
        }
      }
      if (is_vertex) {
        if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2]))
          fail(where_, "vertex " + std::to_string(row) + " has a non-finite coordinate");
        soup_.points.emplace_back(c[0], c[1], c[2]);
      }
    }
  }

  // --- one value ---

  [[noreturn]] void bad_word(const Element& e, std::uint64_t row, const std::string& what,
                             std::string_view word) const {
    fail(where_, "line " + std::to_string(text_.line_of_last_word()) + ": " + e.name + " " +
                     std::to_string(row) + ": expected " + what + ", found " + quoted(word));
  }

  std::string_view word(const Element& e, std::uint64_t row) {
    const std::string_view w = text_.word();
    if (w.empty()) fail(where_, truncated_message(e, row));
    return w;
  }

  float coordinate(const Element& e, std::uint64_t row, const Property& p) {
    if (!ascii()) {
      if (binary_.left() < size_of(p.type)) fail(where_, truncated_message(e, row));
      return binary_.real(p.type);
    }
    // OpenMesh read text coordinates into a float, whatever type the header gave.
    const std::string_view w = word(e, row);
    float x = 0;
    switch (parse_float(w, x)) {
      case Parsed::number: break;
      case Parsed::non_finite: fail(where_, "vertex " + std::to_string(row) + " has a non-finite coordinate");
      case Parsed::not_a_number: bad_word(e, row, "a coordinate", w);
    }
    return x;
  }

  std::int64_t integer(const Element& e, std::uint64_t row, Type t, const char* what) {
    if (!ascii()) {
      if (binary_.left() < size_of(t)) fail(where_, truncated_message(e, row));
      return binary_.integer(t);
    }
    const std::string_view w = word(e, row);
    std::int64_t v;
    if (!parse_integer(w, v)) bad_word(e, row, what, w);
    return v;
  }

  // A list's count, checked against what is left: the items need at least that many bytes.
  std::uint64_t list_count(const Element& e, std::uint64_t row, const Property& p) {
    const std::int64_t n = integer(e, row, p.count_type, "a list count");
    const std::uint64_t item_bytes = ascii() ? 2 : size_of(p.type);
    if (n < 0) fail(where_, e.name + " " + std::to_string(row) + ": negative list count " + std::to_string(n));
    if (static_cast<std::uint64_t>(n) > capacity() / item_bytes)
      fail(where_, e.name + " " + std::to_string(row) + ": list '" + p.name + "' declares " +
                       std::to_string(n) + " values but only " + std::to_string(left()) + " bytes follow");
    return static_cast<std::uint64_t>(n);
  }

  void corners(const Element& e, std::uint64_t row, const Property& p) {
    const std::uint64_t n = list_count(e, row, p);
    if (soup_.face_corners.size() + n > kMaxCount) fail(where_, "too many face corners");
    const std::uint64_t nv = header_.elements[header_.vertex].count;
    soup_.face_start.push_back(static_cast<int>(soup_.face_corners.size()));
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::int64_t i = integer(e, row, p.type, "a vertex index");
      if (i < 0 || static_cast<std::uint64_t>(i) >= nv)
        fail(where_, "face " + std::to_string(row) + " refers to vertex " + std::to_string(i) +
                         ", the file has " + std::to_string(nv));
      soup_.face_corners.push_back(static_cast<int>(i));
    }
  }

  void skip(const Element& e, std::uint64_t row, const Property& p) {
    const std::uint64_t n = p.is_list ? list_count(e, row, p) : 1;
    if (!ascii()) {
      const std::uint64_t bytes = n * size_of(p.type);  // fits: list_count checked it
      if (binary_.left() < bytes) fail(where_, truncated_message(e, row));
      binary_.skip(bytes);
      return;
    }
    // Skipped text values must be numbers (a word that is not shows that the rows are not what the
    // header says); their range is not checked, nor whether an integer property holds an integer.
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::string_view w = word(e, row);
      if (number_syntax(w) == Parsed::not_a_number) bad_word(e, row, "a number", w);
    }
  }

  const std::string& where_;
  const Header& header_;
  PolygonSoup& soup_;
  BinaryData binary_;
  TextData text_;
};

}  // namespace

void read_ply(std::string_view bytes, const std::string& where, PolygonSoup& out) {
  const Header h = parse_header(bytes, where);
  PolygonSoup soup;
  ElementReader(bytes, where, h, soup).read_all();
  out = std::move(soup);
}

}  // namespace detail
}  // namespace meshsal
