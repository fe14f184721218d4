// fastmath.h (internal): elementary functions in a form GCC vectorises (std::exp is a call per
// value), for the hot loops of the saliency stage and the fusion.
#pragma once

#include <cstdint>
#include <cstring>

namespace meshsal::detail {

// exp(x) in double for x ≤ 0, in a form the compiler vectorises (std::exp is a call per value):
// x = k·ln 2 + r with |r| ≤ ln 2 / 2 (k by rounding through 1.5·2⁵², ln 2 split in two parts),
// exp(r) by its Taylor series to degree 13 (truncation < 1e-17 relative), 2^k built from the
// exponent bits. Within 2 ulp of std::exp; 0 below −708 (where 2^k would be subnormal).
inline double exp_nonpositive(double x_in) {
  constexpr double log2e = 1.4426950408889634, ln2_hi = 0.693145751953125, ln2_lo = 1.4286068203094173e-06;
  constexpr double shifter = 6755399441055744.0;  // 1.5·2⁵²: adding it rounds to an integer
  // below −708 the result is 0; clamping first keeps k + 1023 positive (no shift of a negative)
  const double x = x_in < -708.0 ? -708.0 : x_in;
  const double t = x * log2e + shifter;
  const double k = t - shifter;
  const double r = (x - k * ln2_hi) - k * ln2_lo;
  double p = 1.0 / 6227020800.0;  // 1/13!
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  std::int64_t bits_t, bits_s;
  std::memcpy(&bits_t, &t, sizeof t);
  std::memcpy(&bits_s, &shifter, sizeof shifter);
  const std::int64_t e = (bits_t - bits_s + 1023) << 52;  // k + 1023 in the exponent field
  double scale;
  std::memcpy(&scale, &e, sizeof e);
  return x_in < -708.0 ? 0.0 : p * scale;
}

}  // namespace meshsal::detail
