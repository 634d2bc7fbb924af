// Packings on disk, so a calibration generates each condition's sample once per seed and every
// candidate shears the very same spheres (common random numbers). Binary, little-endian doubles,
// with a magic word, a format version and the count; a truncated or foreign file is refused.
// Written to `<path>.tmp` and renamed, so a killed job never leaves half a packing.
#pragma once

#include <string>

#include "kernel/protocol/sample_preparation.h"

namespace triaxcal::kernel {

// Throws std::runtime_error naming the path on I/O failure.
void SavePacking(const std::string& path, const Packing& packing);
// Throws std::runtime_error naming the path and the problem (missing, truncated, not a packing).
Packing LoadPacking(const std::string& path);

}  // namespace triaxcal::kernel
