// 4x4 transposes of doubles in AVX registers, for moving between per-particle records (one row
// per particle: x, y, z, r) and per-component lanes (one register per component, four particles)
// without a scalar load or store per value. Only shuffles: every value arrives bit for bit, so
// code using these computes exactly what the scalar gather and scatter it replaces computed.
//
// Available on the AVX path (kernel/core/simd_path.h), to TRIAXCAL_AVX_FUNCTION callers; callers
// keep a portable path.
#pragma once

#include "kernel/core/simd_path.h"

#if defined(TRIAXCAL_HAVE_AVX_PATH)
#include <immintrin.h>

namespace triaxcal::kernel {

// Rows a, b, c, d in, columns out: c0 = (a0, b0, c0, d0), ..., c3 = (a3, b3, c3, d3). The same
// function turns columns back into rows. Unused outputs cost nothing: the compiler drops them.
TRIAXCAL_AVX_FUNCTION inline void Transpose4(__m256d a, __m256d b, __m256d c, __m256d d,
                                             __m256d* c0, __m256d* c1, __m256d* c2, __m256d* c3) {
  const __m256d ab_even = _mm256_unpacklo_pd(a, b);  // a0 b0 a2 b2
  const __m256d ab_odd = _mm256_unpackhi_pd(a, b);   // a1 b1 a3 b3
  const __m256d cd_even = _mm256_unpacklo_pd(c, d);  // c0 d0 c2 d2
  const __m256d cd_odd = _mm256_unpackhi_pd(c, d);   // c1 d1 c3 d3
  *c0 = _mm256_permute2f128_pd(ab_even, cd_even, 0x20);
  *c1 = _mm256_permute2f128_pd(ab_odd, cd_odd, 0x20);
  *c2 = _mm256_permute2f128_pd(ab_even, cd_even, 0x31);
  *c3 = _mm256_permute2f128_pd(ab_odd, cd_odd, 0x31);
}

// Two columns (p0..p3) and (q0..q3) in, the four pairs (p_k, q_k) out as 128-bit rows.
TRIAXCAL_AVX_FUNCTION inline void Interleave2(__m256d p, __m256d q, __m128d* r0, __m128d* r1,
                                              __m128d* r2, __m128d* r3) {
  const __m256d even = _mm256_unpacklo_pd(p, q);  // p0 q0 p2 q2
  const __m256d odd = _mm256_unpackhi_pd(p, q);   // p1 q1 p3 q3
  *r0 = _mm256_castpd256_pd128(even);
  *r1 = _mm256_castpd256_pd128(odd);
  *r2 = _mm256_extractf128_pd(even, 1);
  *r3 = _mm256_extractf128_pd(odd, 1);
}

}  // namespace triaxcal::kernel

#endif  // TRIAXCAL_HAVE_AVX_PATH
