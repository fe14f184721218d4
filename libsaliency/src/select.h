// select.h (internal): the k-th smallest of many doubles (the medians of the fusion's patch
// distances and curvature, and of the patches' descriptor gradients) by counting, not by a
// partial sort.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

namespace meshsal::detail {

/// An unsigned key of x in the order of the values: a non-negative double's bits with the sign
/// bit set, a negative one's bits inverted (so −0 sorts just below +0, and NaNs beyond ±∞).
inline std::uint64_t order_key(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return (b >> 63) ? ~b : (b | (std::uint64_t(1) << 63));
}

inline double from_order_key(std::uint64_t k) {
  const std::uint64_t b = (k >> 63) ? (k & ~(std::uint64_t(1) << 63)) : ~k;
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

/// The top 16 bits of x's order key: the first level of kth_smallest's counting (2^16 bins).
inline std::uint32_t top_bin(double x) { return static_cast<std::uint32_t>(order_key(x) >> 48); }

/// The bin of counts that holds rank (0-based, below the counts' total), and rank made relative to
/// that bin's first value.
template <class Count>
std::uint32_t bin_of_rank(const std::vector<Count>& count, std::size_t& rank) {
  std::size_t below = 0, bin = 0;
  while (below + count[bin] <= rank) below += count[bin++];
  rank -= below;
  return static_cast<std::uint32_t>(bin);
}

/// The k-th smallest value of v (0-based, k < v.size(); v is not changed): for values without
/// NaN, the value std::nth_element would put at position k (the same bits, but for a zero, which
/// here is −0 when one of the zeros at that rank is −0). Two counting passes over the keys' top 16
/// bits and then their next 16, each keeping only the bin that holds rank k, and a partial sort of
/// what is left: about 3 reads a value instead of nth_element's ~10 compares and swaps (5 against 16
/// ms for 1.5 M values). A constant vector is the worst case: every value stays a candidate, and
/// the last step is nth_element on all of them.
inline double kth_smallest(const std::vector<double>& v, std::size_t k) {
  std::vector<std::uint32_t> count(std::size_t(1) << 16);
  std::vector<std::uint64_t> kept;
  // level 1: the top 16 bits over every value; level 2: the next 16 over the kept ones
  for (double x : v) ++count[top_bin(x)];
  const std::uint32_t top = bin_of_rank(count, k);
  for (double x : v) {
    const std::uint64_t key = order_key(x);
    if ((key >> 48) == top) kept.push_back(key);
  }
  std::fill(count.begin(), count.end(), 0u);
  for (std::uint64_t key : kept) ++count[(key >> 32) & 0xffff];
  const std::uint32_t next = bin_of_rank(count, k);
  std::size_t m = 0;
  for (std::uint64_t key : kept)
    if (((key >> 32) & 0xffff) == next) kept[m++] = key;
  kept.resize(m);
  std::nth_element(kept.begin(), kept.begin() + static_cast<std::ptrdiff_t>(k), kept.end());
  return from_order_key(kept[k]);
}

}  // namespace meshsal::detail
