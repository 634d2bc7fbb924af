// A twin experiment's reference curves: simulated by triaxcal at the synthetic reference's
// parameters with its own packing seeds, written as lab-format files that say everywhere that
// they are synthetic, and always read back from those files (a resumed job sees the same
// numbers).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "calibrate/fit/calibration_config.h"
#include "calibrate/fit/simulated_condition.h"
#include "calibrate/lab/lab_data.h"

namespace triaxcal::calibrate {

// Loads (simulating and writing first where missing) the synthetic reference of every condition
// from <out>/reference/<condition>/; appends each reference.json's path to `metadata_paths`.
std::vector<LabTest> SyntheticReferences(const CalibrationJob& job,
                                         const ConditionSimulator& simulate,
                                         const std::filesystem::path& out,
                                         const std::function<void(const std::string&)>& log,
                                         std::vector<std::string>* metadata_paths);

}  // namespace triaxcal::calibrate
