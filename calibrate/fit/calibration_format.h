// How the calibration writes numbers and makes folders, shared by its loop, its simulator and its
// synthetic references: bit-exact hexadecimal for journals and packing keys (a resumed job must
// compare the very same doubles), 6 significant digits for logs and notes, and the rounded
// values and durations of progress lines.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>

namespace triaxcal::calibrate::format {

using Clock = std::chrono::steady_clock;

// Seconds of wall time since `start`.
double SecondsSince(Clock::time_point start);

// The double's 64 bits as 16 hexadecimal digits: what journals and packing keys compare.
std::string Hex(double value);

// The value with 6 significant digits, for logs and notes.
std::string Short(double value);

// Creates `folder` and its parents if missing; throws std::runtime_error naming it otherwise.
void CreateFolder(const std::filesystem::path& folder);

// Seconds for a progress line, to 0.1 s: "12.3 s".
std::string SecondsText(double seconds);

}  // namespace triaxcal::calibrate::format

namespace triaxcal::calibrate {

// A parameter value for a progress line: 4 significant digits, without an exponent between
// 0.001 and 10^7 ("0.5123", "20000", "1.235e+08").
std::string ProgressValue(double value);

// A duration for a progress line: "40 s", "12 min", "3.4 h".
std::string DurationText(double seconds);

}  // namespace triaxcal::calibrate
