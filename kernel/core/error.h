// The kernel's two error channels for bad input and broken invariants. Physics failures at run
// time are outcomes (a status in a result), not exceptions.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string>

namespace triaxcal {

// Bad input: the message names the key path, the value and the allowed range, e.g.
// "contact.kn_over_ks = -1.33: must be > 0". The command prints it and exits with code 2.
class ConfigError : public std::invalid_argument {
 public:
  explicit ConfigError(const std::string& message) : std::invalid_argument(message) {}
};

// Formats a number the way error messages show it: shortest round-trip-ish, no trailing zeros.
inline std::string FormatValue(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

// Formats a measured or derived quantity for a message or warning: `significant` digits, what
// the quantity means (a porosity to 1e-4, a clearance to 0.01 mm), not the 10 digits that echo a
// user's input back exactly.
inline std::string FormatMeasured(double value, int significant = 4) {
  const double magnitude = std::fabs(value);
  std::ostringstream out;
  if (value == 0.0 || !std::isfinite(value) || magnitude < 1e-3 || magnitude >= 1e9) {
    out.precision(significant);
    out << value;
    return out.str();
  }
  // Fixed notation (60000 N/m, not 6e+04), rounded to `significant` digits, trailing zeros cut.
  const int exponent = static_cast<int>(std::floor(std::log10(magnitude)));
  const int decimals = std::max(0, significant - 1 - exponent);
  // Above 10^significant the digits beyond the significant ones are rounded to zeros.
  const double unit = std::pow(10.0, std::max(0, exponent + 1 - significant));
  out << std::fixed << std::setprecision(decimals)
      << (decimals > 0 ? value : std::round(value / unit) * unit);
  std::string text = out.str();
  if (text.find('.') != std::string::npos) {
    text.erase(text.find_last_not_of('0') + 1);
    if (text.back() == '.') text.pop_back();
  }
  return text;
}

inline void RequirePositive(const std::string& key, double value) {
  if (!(value > 0.0)) throw ConfigError(key + " = " + FormatValue(value) + ": must be > 0");
}

inline void RequireNonNegative(const std::string& key, double value) {
  if (!(value >= 0.0)) throw ConfigError(key + " = " + FormatValue(value) + ": must be >= 0");
}

// Closed interval [lo, hi].
inline void RequireInRange(const std::string& key, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    throw ConfigError(key + " = " + FormatValue(value) + ": must be in [" + FormatValue(lo) +
                      ", " + FormatValue(hi) + "]");
  }
}

// Half-open interval [lo, hi).
inline void RequireInHalfOpenRange(const std::string& key, double value, double lo, double hi) {
  if (!(value >= lo && value < hi)) {
    throw ConfigError(key + " = " + FormatValue(value) + ": must be in [" + FormatValue(lo) +
                      ", " + FormatValue(hi) + ")");
  }
}

}  // namespace triaxcal

// A broken invariant is a programmer error: abort with file and line. Cheap checks stay on in
// release builds.
#define TRIAXCAL_CHECK(cond)                                                          \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                   \
    }                                                                                 \
  } while (0)
