// How the calibration writes numbers and makes folders, shared by its loop, its simulator and its
// synthetic references: bit-exact hexadecimal for journals and packing keys (a resumed job must
// compare the very same doubles), 6 significant digits for logs and notes.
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

}  // namespace triaxcal::calibrate::format
