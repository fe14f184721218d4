// compact.h (internal): stream compaction, the k < n that pass a test, in ascending order, as a
// branch-free loop writes them (out[m] = k; m += pass). The describe stage runs it three times a
// vertex over thousands of faces, where the scalar loop's stores chain through m; with AVX-512,
// sixteen elements are compressed in a register and stored at once. Both paths write the same
// out[0..m); the vector one may also write into out[m..n), so out must hold n elements and must
// not overlap the inputs.
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(MESHSAL_NO_WIDE_CLONES)
#define MESHSAL_COMPACT_AVX512 1
#include <immintrin.h>
#endif

namespace meshsal::detail {

/// out[0..m) = values[k] (base + k when values is null) for the k < n with key[k] != skip, in
/// order; returns m.
inline std::size_t compact_scalar(std::size_t n, const std::uint32_t* __restrict key, std::uint32_t skip,
                                  const int* __restrict values, int base, int* __restrict out) {
  std::size_t m = 0;
  for (std::size_t k = 0; k < n; ++k) {
    out[m] = values ? values[k] : base + static_cast<int>(k);
    m += key[k] != skip;
  }
  return m;
}

#ifdef MESHSAL_COMPACT_AVX512
__attribute__((target("avx512f"))) inline std::size_t compact_avx512(std::size_t n, const std::uint32_t* __restrict key,
                                                                     std::uint32_t skip, const int* __restrict values,
                                                                     int* __restrict out) {
  const __m512i skip16 = _mm512_set1_epi32(static_cast<int>(skip));
  __m512i idx = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i step = _mm512_set1_epi32(16);
  std::size_t m = 0, k = 0;
  for (; k + 16 <= n; k += 16) {
    const __mmask16 pass = _mm512_cmpneq_epi32_mask(_mm512_loadu_si512(key + k), skip16);
    const __m512i v = values ? _mm512_loadu_si512(values + k) : idx;
    // compressed in a register, then stored whole (a compressing store to memory is slow on some
    // CPUs): out[m + 16) <= out[k + 16) <= out[n)
    _mm512_storeu_si512(out + m, _mm512_maskz_compress_epi32(pass, v));
    m += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(pass)));
    idx = _mm512_add_epi32(idx, step);
  }
  return m + compact_scalar(n - k, key + k, skip, values ? values + k : nullptr, static_cast<int>(k), out + m);
}
#endif

/// compact_scalar with base 0, by the fastest path this CPU has (the same result).
inline std::size_t compact(std::size_t n, const std::uint32_t* key, std::uint32_t skip, const int* values, int* out) {
#ifdef MESHSAL_COMPACT_AVX512
  static const bool wide = __builtin_cpu_supports("avx512f");
  if (wide) return compact_avx512(n, key, skip, values, out);
#endif
  return compact_scalar(n, key, skip, values, 0, out);
}

}  // namespace meshsal::detail
