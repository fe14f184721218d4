#include "kernels.h"

#include "simd.h"

#include <cstring>

namespace meshsal::detail {

MESHSAL_AVX2_CLONES
void product_abt(const double* __restrict A, std::ptrdiff_t lda, std::ptrdiff_t m, const double* __restrict B,
                 std::ptrdiff_t b_step, std::ptrdiff_t ldb, std::ptrdiff_t p, std::ptrdiff_t d, double* __restrict C) {
  auto one = [&](std::ptrdiff_t j, std::ptrdiff_t r) {  // an entry on its own, in the same order
    double sum = 0;
    for (std::ptrdiff_t k = 0; k < d; ++k) sum += A[j + k * lda] * B[r * b_step + k * ldb];
    C[j + r * m] = sum;
  };
  std::ptrdiff_t r = 0;
  for (; r + 4 <= p; r += 4) {  // 8 rows × 4 columns, the 32 sums in registers
    std::ptrdiff_t j = 0;
    for (; j + 8 <= m; j += 8) {
      Double4 s[4][2] = {};
      for (std::ptrdiff_t k = 0; k < d; ++k) {
        const double* a = A + j + k * lda;
        const double* b = B + r * b_step + k * ldb;
        Double4 lo, hi;
        std::memcpy(&lo, a, sizeof lo), std::memcpy(&hi, a + 4, sizeof hi);
        for (int q = 0; q < 4; ++q) {
          const double bq = b[q * b_step];
          const Double4 b4 = {bq, bq, bq, bq};
          s[q][0] += lo * b4, s[q][1] += hi * b4;
        }
      }
      for (int q = 0; q < 4; ++q) std::memcpy(C + j + (r + q) * m, s[q], sizeof s[q]);
    }
    for (; j < m; ++j)
      for (std::ptrdiff_t c = r; c < r + 4; ++c) one(j, c);
  }
  for (; r < p; ++r)
    for (std::ptrdiff_t j = 0; j < m; ++j) one(j, r);
}

}  // namespace meshsal::detail
