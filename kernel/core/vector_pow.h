// x^p for x > 0 in arithmetic the force loops can vectorize: std::pow is a library call that
// leaves a SIMD loop scalar (glibc declares its vector variants only under -ffast-math, which
// the kernel does not use: it would change bits between paths). Used by the power-law contact
// (normal_models.h), whose stiffness needs (overlap / R*)^(alpha - 1) for every contact.
//
// exp(p ln x), both halves by the textbook reductions (Muller, "Elementary Functions", ch. 11):
//   ln x:  x = m 2^e with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(s), s = (m - 1) / (m + 1),
//          |s| < 0.172, by its odd series to s^23 (truncation < 1e-19);
//   exp y: y = k ln 2 + r, |r| <= ln(2) / 2, ln 2 split into a 32-bit head and its tail (Cody and
//          Waite) so that k ln 2 is exact, exp r by its Taylor series to r^14 (< 1e-17), times
//          2^k built in the exponent field.
// Relative error below 2e-14 over the range a contact sees (tests/kernel/vector_pow_test.cpp).
// Only +, -, *, / and integer bit operations on 64-bit lanes: the same bits on every path.
// x = 0 (a contact that just closed) gives a number below 1e-300, not 0; x must be finite.
#pragma once

#include <cstdint>
#include <cstring>

namespace triaxcal::kernel {

namespace vector_pow_detail {

inline std::uint64_t Bits(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
inline double FromBits(std::uint64_t u) {
  double x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

// The integer held in the low bits of a double's exponent field (0 to 2047), as a double,
// without an int-to-double conversion (AVX2 has none for 64-bit lanes): 2^52 + e, less 2^52.
inline double ExponentField(std::uint64_t bits) {
  constexpr double kTwo52 = 4503599627370496.0;
  return FromBits((bits >> 52) | Bits(kTwo52)) - kTwo52;
}

}  // namespace vector_pow_detail

inline double VectorLog(double x) {
  using namespace vector_pow_detail;
  constexpr std::uint64_t kMantissa = (std::uint64_t{1} << 52) - 1;
  constexpr std::uint64_t kOneExponent = std::uint64_t{1023} << 52;
  const std::uint64_t bits = Bits(x);
  double m = FromBits((bits & kMantissa) | kOneExponent);  // in [1, 2)
  double e = ExponentField(bits) - 1023.0;
  // Into [sqrt(1/2), sqrt(2)): halve m and count one more power of two.
  const bool high = m > 1.4142135623730951;
  m = high ? 0.5 * m : m;
  e = high ? e + 1.0 : e;
  const double s = (m - 1.0) / (m + 1.0);
  const double s2 = s * s;
  constexpr double kInvOdd[12] = {1.0,        1.0 / 3.0,  1.0 / 5.0,  1.0 / 7.0,
                                  1.0 / 9.0,  1.0 / 11.0, 1.0 / 13.0, 1.0 / 15.0,
                                  1.0 / 17.0, 1.0 / 19.0, 1.0 / 21.0, 1.0 / 23.0};
  double series = kInvOdd[11];
  for (int k = 10; k >= 0; --k) series = series * s2 + kInvOdd[k];
  constexpr double kLn2 = 0.6931471805599453;
  return e * kLn2 + 2.0 * s * series;
}

inline double VectorExp(double y) {
  using namespace vector_pow_detail;
  // Clamped where 2^k would leave the normal range (exp(-708) ~ 3e-308; a contact's factor
  // never comes near either end).
  y = y < -708.0 ? -708.0 : (y > 708.0 ? 708.0 : y);
  constexpr double kInvLn2 = 1.4426950408889634;
  constexpr double kShifter = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
  const double shifted = y * kInvLn2 + kShifter;
  const double k = shifted - kShifter;
  constexpr double kLn2Head = 0.693147180369123816490;  // ln 2's first 32 bits: k * it is exact
  constexpr double kLn2Tail = 1.90821492927058770002e-10;
  const double r = (y - k * kLn2Head) - k * kLn2Tail;
  constexpr double kInvFactorial[15] = {1.0,
                                        1.0,
                                        1.0 / 2.0,
                                        1.0 / 6.0,
                                        1.0 / 24.0,
                                        1.0 / 120.0,
                                        1.0 / 720.0,
                                        1.0 / 5040.0,
                                        1.0 / 40320.0,
                                        1.0 / 362880.0,
                                        1.0 / 3628800,
                                        1.0 / 39916800,
                                        1.0 / 479001600,
                                        1.0 / 6227020800,
                                        1.0 / 87178291200};
  double series = kInvFactorial[14];
  for (int n = 13; n >= 0; --n) series = series * r + kInvFactorial[n];
  // 2^k: k's low bits sit in the shifted value's mantissa.
  const std::uint64_t two_k = (Bits(shifted) + 1023) << 52;
  return series * FromBits(two_k);
}

// x^p, x >= 0 finite (see the file comment for x = 0).
inline double VectorPow(double x, double p) { return VectorExp(p * VectorLog(x)); }

}  // namespace triaxcal::kernel
