// kernels.h (internal): a small dense kernel shared by the segment stage and the fusion.
#pragma once

#include <cstddef>

namespace meshsal::detail {

/// C = A · Bᵀ, m × p and column-major (leading dimension m), for A(j, k) = A[j + k·lda] and
/// B(r, k) = B[r·b_step + k·ldb], k < d. Each entry is summed from 0 over k = 0, 1, … in turn, a
/// product then a sum, without a fused multiply-add: the bits of Eigen's product of the same
/// matrices in this build (its product kernel sums so), 8 × 4 entries at a time in registers,
/// vectorised by the AVX2 clone. The fusion's 3 000² patch distances take ~19 ms of CPU a scale
/// with it against ~30 ms with Eigen's product (which this portable build compiles without AVX).
void product_abt(const double* A, std::ptrdiff_t lda, std::ptrdiff_t m, const double* B, std::ptrdiff_t b_step,
                 std::ptrdiff_t ldb, std::ptrdiff_t p, std::ptrdiff_t d, double* C);

}  // namespace meshsal::detail
