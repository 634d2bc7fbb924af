// The kernel's results and packings as bytes (byte_archive.h), for the ranks that did not run
// them: what a run returns (TriaxialResult) and the packings its callbacks hand on. Decode(Encode
// (x)) equals x bit for bit, field by field.
#pragma once

#include <string>

#include "kernel/protocol/sample_preparation.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate::distributed {

std::string EncodeResult(const kernel::TriaxialResult& result);
kernel::TriaxialResult DecodeResult(const std::string& bytes);

std::string EncodePacking(const kernel::Packing& packing);
kernel::Packing DecodePacking(const std::string& bytes);

std::string EncodePreparedSample(const kernel::PreparedSample& sample);
kernel::PreparedSample DecodePreparedSample(const std::string& bytes);

}  // namespace triaxcal::calibrate::distributed
