#include "calibrate/fit/calibration_format.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <system_error>

#include "calibrate/io/checksum.h"

namespace triaxcal::calibrate::format {

namespace fs = std::filesystem;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string Hex(double value) { return DoubleBitsHex(value); }

std::string Short(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

void CreateFolder(const fs::path& folder) {
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) throw std::runtime_error("cannot create " + folder.string() + ": " + error.message());
}

std::string SecondsText(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f s", seconds);
  return text;
}

}  // namespace triaxcal::calibrate::format

namespace triaxcal::calibrate {

std::string ProgressValue(double value) {
  char text[32];
  const double magnitude = std::fabs(value);
  if (value == 0.0 || !std::isfinite(value)) {
    std::snprintf(text, sizeof text, "%g", value);
  } else if (magnitude < 1e-3 || magnitude >= 1e7) {
    std::snprintf(text, sizeof text, "%.3e", value);
  } else {
    // Digits after the point for 4 significant ones; above 1000 the value rounded to them.
    const int exponent = static_cast<int>(std::floor(std::log10(magnitude)));
    if (exponent >= 3) {
      const double unit = std::pow(10.0, exponent - 3);
      std::snprintf(text, sizeof text, "%.0f", std::round(value / unit) * unit);
    } else {
      std::snprintf(text, sizeof text, "%.*f", 3 - exponent, value);
    }
  }
  return text;
}

std::string DurationText(double seconds) {
  char text[32];
  if (seconds < 120.0) {
    std::snprintf(text, sizeof text, "%.0f s", seconds);
  } else if (seconds < 7200.0) {
    std::snprintf(text, sizeof text, "%.0f min", seconds / 60.0);
  } else {
    std::snprintf(text, sizeof text, "%.1f h", seconds / 3600.0);
  }
  return text;
}

}  // namespace triaxcal::calibrate
