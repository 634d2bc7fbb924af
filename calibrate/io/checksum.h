// FNV-1a, 64 bits, as 16 lower-case hex digits: the one hash of the project's fingerprints (of
// calibration and sweep jobs, batch job files), packing file names and journal line checksums.
// Stable across compilers and libraries, unlike std::hash; not cryptographic: it detects
// accidents (an edited digit, a damaged line), not deliberate forgeries.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

namespace triaxcal::calibrate {

inline std::string Fnv1a64Hex(const std::string& text) {
  std::uint64_t hash = 14695981039346656037ull;
  for (const unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  char out[20];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(hash));
  return out;
}

// A double's 64 bits as 16 lower-case hex digits: how journals, packing keys and fingerprints
// compare numbers, bit for bit (decimal text would round).
inline std::string DoubleBitsHex(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  char out[20];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(bits));
  return out;
}

}  // namespace triaxcal::calibrate
