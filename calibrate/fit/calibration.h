// A calibration: fit the DEM micro-parameters of a CalibrationJob to its reference curves.
//
//   1. References: the lab tests, or (twin experiment) curves simulated at the synthetic
//      reference's parameters with its own packing seed, written to <out>/reference/ as
//      lab-format files labelled synthetic, and always read back from there (so a resumed job
//      sees the very same numbers).
//   2. Common random numbers: each condition's packing is prepared once per (sample, porosity,
//      confining stress, seed), stored in <out>/packings/ (kernel/state/packing_io.h) and reused
//      by every candidate, so the objective is a deterministic function of the parameters.
//   3. The objective (calibrate/fit/objective.h) of a candidate runs all its conditions as one
//   batch
//      through RunTriaxialBatch (calibrate/evaluation.h). Every evaluation is journaled
//      (calibrate/io/journal.h) with its parameters, per-condition metrics and residuals,
//      objective, status and time; a killed job (SIGKILL included) replays the journal and computes
//      only what it had not finished, ending at the same answer. A failed simulation is journaled
//      with its reason and penalised (ObjectiveOptions::failure_penalty); it never ends the job.
//      A candidate that differs from a simulated one only by stronger bonds, where no bond of
//      that one broke, takes its runs without running them: they would be the same, bit for
//      bit (calibrate/fit/unbroken_bond_runs.h; journaled with kRepeatsRunsOfKey).
//   4. The optimiser (calibrate/fit/optimizer.h) searches the unit box of the free parameters.
//   5. Identifiability at the optimum (calibrate/fit/identifiability.h): where a finite-difference
//      point scores below the optimum, the local phase first goes on from it (at most
//      better_neighbour_continuations times); then central differences of
//      every residual and output in every free parameter (journaled like any evaluation), the
//      Gauss-Newton uncertainty, correlations, flags; the optimum simulated again with the
//      scatter seeds' packings for the sample-scatter uncertainty; and for the bond strength
//      whether any bond broke, from the largest bond forces seen in several states of every test.
//   6. A twin's truth scored with the calibration's packings: below the fit, the search stopped
//      short; above it, the remaining error is the sample scatter's.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "calibrate/fit/calibration_config.h"
#include "calibrate/fit/calibration_format.h"
#include "calibrate/fit/identifiability.h"
#include "calibrate/fit/objective.h"
#include "calibrate/fit/optimizer.h"
#include "calibrate/fit/simulated_condition.h"
#include "calibrate/io/journal.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {

struct CalibrationOptions {
  // Output folder: journal.jsonl, reference/, best_fit.json are written here (the writers of
  // calibration_outputs.h add the rest).
  std::string out_dir;
  // Raised (e.g. by Ctrl-C) to stop: no new evaluation starts; a running one is abandoned
  // unjournaled (CalibrationInterrupted).
  const std::atomic<bool>* stop_requested = nullptr;
  // One line per evaluation and stage. May be empty.
  std::function<void(const std::string&)> log;
  // Told every journal record's payload in journal order: those already journaled when the job
  // starts or resumes, then each new one as it is journaled (DemSimulator::Learn, so that a
  // resumed job's simulator knows what a fresh one would). May be empty.
  std::function<void(const nlohmann::json& payload)> on_record;
  // Told, before the best point is simulated again for its curves (a resumed job without its
  // best_fit.json, or a best point that was a finite difference), how many journal records that
  // evaluation was planned from (those before the first of its batch), and nullopt after it: a
  // simulator that plans from the records it was told (DemSimulator::PlanAsOf) so remakes the
  // journaled runs. May be empty.
  std::function<void(std::optional<std::size_t> records)> plan_as_of;
};

// The best point's simulated curves, as run outputs (curve.csv and summary.json of run_outputs.h).
struct FitCurve {
  std::string curve_csv;
  nlohmann::ordered_json summary;
  // The simulated deviator and second curve on the comparison grid.
  std::vector<double> deviator_kPa;
  std::vector<double> second;
};

struct CalibrationResult {
  OptimizerSummary optimizer;
  // Evaluations computed in this process, and those the journal already held when it started
  // (answered from it, not recomputed).
  int computed_evaluations = 0;
  int replayed_evaluations = 0;
  // Best point of the optimisation: unit coordinates, all physical values, its objective and its
  // journal record.
  std::vector<double> best_point;
  std::vector<double> best_values;
  double best_objective = 0.0;
  int best_record = -1;
  // Every journal record (optimisation and identifiability), for history.csv.
  std::vector<JournalRecord> records;
  // Per condition: the reference (lab or synthetic) test, where its metadata file is, and its
  // curve on the comparison grid.
  std::vector<LabTest> reference_tests;
  std::vector<std::string> reference_metadata_paths;
  std::vector<ReferenceCurve> references;
  std::vector<FitCurve> best_curves;
  // Identifiability at the best point; absent when disabled or stopped.
  std::optional<IdentifiabilityResult> identifiability;
  // Normalised output sensitivities (rows: outputs, columns: free parameters), as analysed.
  std::vector<std::string> outputs;
  std::vector<std::vector<double>> output_sensitivity;
  // A twin's true parameters scored with the calibration's packings (SyntheticReference::
  // score_truth): its objective and journal record; absent when not scored (the note says why).
  std::optional<double> truth_objective;
  int truth_record = -1;
  // Notes for the report: a better point found by the finite differences, a fixed bond
  // strength that no bond reached, ...
  std::vector<std::string> notes;
  double wall_time_s = 0.0;
};

// Journal file name inside out_dir.
inline constexpr const char* kJournalFile = "journal.jsonl";
// Journal payload key of an evaluation that ran nothing: its runs are those of the record it
// names, which stronger bonds repeat step for step (calibrate/fit/unbroken_bond_runs.h).
inline constexpr const char* kRepeatsRunsOfKey = "repeats_runs_of";

// The evaluations a job may spend, in the parts its progress lines name: the search's budget,
// which the job's optimizer section asks for (global_max_evaluations of the global phase,
// max_evaluations of the local one, whose restarts share it), and the evaluations the method
// adds after the search: with identifiability two finite differences per free parameter and
// one run per scatter seed, and for every continuation from a better finite-difference point
// another local phase and its differences; and one for a twin's truth. The optimiser may stop
// sooner; never later.
struct EvaluationBudgetParts {
  int search = 0;
  int finite_differences = 0;  // of the first identifiability pass
  int scatter = 0;
  int continuations = 0;     // how many may follow
  int per_continuation = 0;  // each: a local phase and its finite differences
  int truth = 0;
  int Added() const {
    return finite_differences + scatter + continuations * per_continuation + truth;
  }
  int Total() const { return search + Added(); }
};
EvaluationBudgetParts SplitEvaluationBudget(const CalibrationJob& job);

// The most evaluations the job can spend, the journal's included: SplitEvaluationBudget's total.
int EvaluationBudget(const CalibrationJob& job);

// What the method may add to the search's budget, for the first progress line: "4
// finite-difference points, 3 scatter packings, up to 2 continuations of up to 28 evaluations
// each (a local search and its finite differences), 1 run of the true parameters" ("" when
// nothing).
std::string AddedEvaluationsText(const EvaluationBudgetParts& parts);

// Runs steps 1-5 of the file comment. Throws ConfigError for a bad reference or a journal of
// another job, CalibrationInterrupted when stopped mid-evaluation (the optimiser's own stop
// returns with optimizer.status == kStopped instead), std::runtime_error when a synthetic
// reference simulation fails (there is nothing to fit then).
CalibrationResult RunCalibration(const CalibrationJob& job, const ConditionSimulator& simulate,
                                 const CalibrationOptions& options);

}  // namespace triaxcal::calibrate
