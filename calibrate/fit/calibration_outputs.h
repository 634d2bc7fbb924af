// What `triaxcal calibrate` writes into its output folder (with the unit in every column name;
// the writers are where SI becomes kPa, MPa and %):
//
//   resolved.json        the job, every default filled in (written first, by the command)
//   journal.jsonl        every evaluation (calibrate/io/journal.h); resume reads it
//   packings/            the packing of each condition and seed (common random numbers)
//   reference/<c>/       synthetic twins only: the reference run (curve.csv, summary.json) and
//                        the same curve as a lab-format test (reference.json + reference.csv),
//                        all labelled SYNTHETIC
//   best_fit.json        the best point's curves, kept as they are computed
//   calibration.json     the build that wrote it ("triaxcal": calibrate/output/build_info.h),
//   status,
//                        evaluations, wall time (of this invocation, and of every
//                        journaled evaluation over all resumes), the best parameters with their
//                        uncertainty and flags; for twins the true values and the recovery error
//   history.csv          evaluation, objective, best_objective, one column per free parameter,
//                        phase, status; a failed evaluation's objective is "inf" (the penalty
//                        the optimiser saw is in evaluations.csv, column penalised_objective)
//   evaluations.csv      one row per evaluation and condition: status, metrics, errors, forces
//   conditions.csv       condition, lab_metadata, confining_kPa, drainage, density, porosity,
//                        reference, axial_strain_end_pct  (lab_metadata relative to the folder)
//   fit_table.csv        per condition: reference vs simulated peak, strain at peak, modulus,
//                        RMSE, and each condition's share of the objective
//   fit/<c>/curve.csv, summary.json   the best point's run outputs (run_outputs.h formats)
//   fit/<c>/comparison.csv            reference and simulated curves on the comparison grid
//   identifiability.json, sensitivity.csv, correlation.csv   (calibrate/fit/identifiability.h)
//
// Every file goes through WriteFilesAtomically (*.tmp, then renamed).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibrate/fit/calibration.h"
#include "calibrate/fit/calibration_config.h"

namespace triaxcal::calibrate {

inline constexpr const char* kCalibrationSummaryFormat = "triaxcal-calibration/1";

// history.csv's text.
std::string HistoryCsv(const CalibrationJob& job, const std::vector<JournalRecord>& records);

// calibration.json's object. `complete` is false when the search was stopped.
nlohmann::ordered_json CalibrationSummaryJson(const CalibrationJob& job,
                                              const CalibrationResult& result, bool complete);

// Writes every file of the list above except resolved.json, journal.jsonl, packings/,
// reference/ and best_fit.json (which the calibration writes as it goes). When the search was
// stopped only history.csv, evaluations.csv, conditions.csv and calibration.json are written.
void WriteCalibrationOutputs(const CalibrationJob& job, const CalibrationResult& result,
                             const std::string& out_dir, bool complete);

}  // namespace triaxcal::calibrate
