// simd.h (internal): MESHSAL_AVX2_CLONES marks a hot loop to be compiled twice, for AVX2 and for
// the baseline x86-64 (SSE2), the loader picking one by the CPU (GCC target_clones, an ifunc).
// Only for loops whose arithmetic is the same either way: elementwise operations, or sums in
// explicitly fixed lanes; the AVX2 clone has no fused multiply-add, so it rounds the same.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define MESHSAL_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MESHSAL_AVX2_CLONES
#endif

// MESHSAL_WIDE_CLONES: the same with an AVX-512 clone too (x86-64-v4: AVX-512 F/BW/CD/DQ/VL, which
// brings FMA): a file using it must be compiled with -ffp-contract=off, so that no clone fuses a
// multiply and an add and every clone rounds as the baseline does. -DMESHSAL_NO_WIDE_CLONES builds
// the baseline alone (to check that the clones give its bits).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(MESHSAL_NO_WIDE_CLONES)
#define MESHSAL_WIDE_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define MESHSAL_WIDE_CLONES
#endif

namespace meshsal::detail {
/// Four doubles as one value (GCC vector extension): elementwise + and * are the IEEE operations
/// of each lane, AVX registers in an AVX2 clone and two SSE2 registers in the baseline, so both
/// round the same (no fused multiply-add in either target). Loaded with std::memcpy; never passed
/// or returned by value (that would change the calling convention between the clones).
typedef double Double4 __attribute__((vector_size(32)));
/// Eight doubles, the same way: one AVX-512 register, two AVX ones, four SSE2 ones.
typedef double Double8 __attribute__((vector_size(64)));
}  // namespace meshsal::detail

