// text_numbers.h (internal): numbers in mesh text files, read as OpenMesh's stream extraction
// read them (`stream >> float`), for the OBJ, OFF, PLY and STL readers (readers.h).
#pragma once

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>

namespace meshsal {
namespace detail {

inline bool is_digit(char c) { return c >= '0' && c <= '9'; }

// The stream extraction's whitespace (isspace in the C locale).
inline bool is_space(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (x != b[i]) return false;
  }
  return true;
}

// "inf", "-Infinity", "nan", "NaN(1)": the spellings strtof would take for a non-finite value.
inline bool spells_non_finite(std::string_view t) {
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.remove_prefix(1);
  if (iequals(t, "inf") || iequals(t, "infinity") || iequals(t, "nan")) return true;
  return t.size() > 4 && iequals(t.substr(0, 4), "nan(") && t.back() == ')';
}

enum class Parsed { number, not_a_number, non_finite };

// The decimal exponent of the leading significant digit, plus one: > 0 iff |value| >= 1. The
// mantissa is known to hold a non-zero digit; `s` points at it (after the sign).
inline long magnitude(std::string_view s) {
  long mag = 0;
  std::size_t i = 0;
  while (i < s.size() && s[i] == '0') ++i;
  if (i < s.size() && is_digit(s[i])) {
    while (i < s.size() && is_digit(s[i])) ++i, ++mag;
  }
  if (i < s.size() && s[i] == '.') ++i;
  if (mag == 0) {
    while (i < s.size() && s[i] == '0') ++i, --mag;
  }
  while (i < s.size() && s[i] != 'e' && s[i] != 'E') ++i;
  if (i < s.size()) {
    ++i;
    bool neg = false;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) neg = s[i++] == '-';
    long e = 0;
    for (; i < s.size(); ++i) e = std::min(e * 10 + (s[i] - '0'), 1000000000L);  // saturates
    mag += neg ? -e : e;
  }
  return mag;
}

// The syntax of a decimal number as the stream read one: [sign] digits [. digits] [e [sign] digits],
// at least one mantissa digit, and nothing else. "nan", "inf" and the like are non_finite.
inline Parsed number_syntax(std::string_view tok) {
  std::size_t i = 0;
  if (!tok.empty() && (tok[0] == '+' || tok[0] == '-')) ++i;
  std::size_t digits = 0;
  while (i < tok.size() && is_digit(tok[i])) ++i, ++digits;
  if (i < tok.size() && tok[i] == '.') {
    ++i;
    while (i < tok.size() && is_digit(tok[i])) ++i, ++digits;
  }
  if (digits == 0) return spells_non_finite(tok) ? Parsed::non_finite : Parsed::not_a_number;
  if (i < tok.size() && (tok[i] == 'e' || tok[i] == 'E')) {
    ++i;
    if (i < tok.size() && (tok[i] == '+' || tok[i] == '-')) ++i;
    const std::size_t exponent = i;
    while (i < tok.size() && is_digit(tok[i])) ++i;
    if (i == exponent) return Parsed::not_a_number;
  }
  return i == tok.size() ? Parsed::number : Parsed::not_a_number;
}

// A text number into a float, with the value OpenMesh's `stream >> float` gave: correctly rounded;
// one too large for a float is non-finite (the stream failed there), one too small becomes a signed
// zero (the stream kept strtof's zero).
inline Parsed parse_float(std::string_view tok, float& out) {
  const Parsed syntax = number_syntax(tok);
  if (syntax != Parsed::number) return syntax;
  const bool has_sign = tok[0] == '+' || tok[0] == '-';
  const char* first = tok.data() + (has_sign && tok[0] == '+' ? 1 : 0);  // from_chars takes no '+'
  const auto r = std::from_chars(first, tok.data() + tok.size(), out);
  if (r.ec == std::errc()) return Parsed::number;
  if (r.ec != std::errc::result_out_of_range) return Parsed::not_a_number;
  // Out of range: the correctly rounded value is 0 or infinite; the magnitude tells which.
  if (magnitude(tok.substr(has_sign ? 1 : 0)) > 0) return Parsed::non_finite;
  out = has_sign && tok[0] == '-' ? -0.0f : 0.0f;
  return Parsed::number;
}

// A decimal integer ([sign] digits), saturated far beyond any count or index this reader accepts.
inline bool parse_integer(std::string_view tok, std::int64_t& out) {
  std::size_t i = 0;
  const bool neg = !tok.empty() && tok[0] == '-';
  if (!tok.empty() && (tok[0] == '+' || tok[0] == '-')) ++i;
  if (i == tok.size()) return false;
  constexpr std::int64_t kCap = std::int64_t(1) << 62;
  std::int64_t v = 0;
  for (; i < tok.size(); ++i) {
    if (!is_digit(tok[i])) return false;
    v = v < kCap / 10 ? v * 10 + (tok[i] - '0') : kCap;
  }
  out = neg ? -v : v;
  return true;
}

// A token as it may appear in a one-line message: at most 24 characters, odd bytes as \xNN.
inline std::string quoted(std::string_view tok) {
  static const char* hex = "0123456789abcdef";
  std::string s = "'";
  for (std::size_t i = 0; i < tok.size() && i < 24; ++i) {
    const auto c = static_cast<unsigned char>(tok[i]);
    if (c >= 0x20 && c < 0x7f) {
      s += static_cast<char>(c);
    } else {
      s += "\\x";
      s += hex[c >> 4];
      s += hex[c & 15];
    }
  }
  if (tok.size() > 24) s += "...";
  return s + "'";
}

}  // namespace detail
}  // namespace meshsal
