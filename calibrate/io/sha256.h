// SHA-256 (FIPS 180-4) of a byte string, for the provenance of imported lab files: the metadata's
// source_sha256 identifies the raw file a curve came from, as the shipped data sets' do.
#pragma once

#include <string>

namespace triaxcal::calibrate {

// The digest as 64 lowercase hexadecimal digits ("" -> "e3b0c442...b855").
std::string Sha256Hex(const std::string& bytes);

}  // namespace triaxcal::calibrate
