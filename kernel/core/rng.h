// Seeded random numbers for sample generation. std::mt19937_64 is specified bit-for-bit by the
// standard, but the std distributions are not, so the conversions to doubles are written here:
// the same seed gives the same packing with every compiler and standard library.
#pragma once

#include <cstdint>
#include <random>

namespace triaxcal::kernel {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
  std::mt19937_64 engine_;
};

}  // namespace triaxcal::kernel
