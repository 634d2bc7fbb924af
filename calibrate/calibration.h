// A calibration: fit the DEM micro-parameters of a CalibrationJob to its reference curves.
//
//   1. References: the lab tests, or (twin experiment) curves simulated at the synthetic
//      reference's parameters with its own packing seed, written to <out>/reference/ as
//      lab-format files labelled synthetic, and always read back from there (so a resumed job
//      sees the very same numbers).
//   2. Common random numbers: each condition's packing is prepared once per (sample, porosity,
//      confining stress, seed), stored in <out>/packings/ (kernel/state/packing_io.h) and reused
//      by every candidate, so the objective is a deterministic function of the parameters.
//   3. The objective (calibrate/objective.h) of a candidate runs all its conditions as one batch
//      through RunTriaxialBatch (calibrate/evaluation.h). Every evaluation is journaled
//      (calibrate/journal.h) with its parameters, per-condition metrics and residuals, objective,
//      status and time; a killed job (SIGKILL included) replays the journal and computes only
//      what it had not finished, ending at the same answer. A failed simulation is journaled with
//      its reason and penalised (ObjectiveOptions::failure_penalty); it never ends the job.
//   4. The optimiser (calibrate/optimizer.h) searches the unit box of the free parameters.
//   5. Identifiability at the optimum (calibrate/identifiability.h): where a finite-difference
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

#include "calibrate/calibration_config.h"
#include "calibrate/identifiability.h"
#include "calibrate/journal.h"
#include "calibrate/objective.h"
#include "calibrate/optimizer.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {

// Contact forces are sampled at this many evenly spaced axial strains of each test (start and end
// included) for the bond diagnosis: the largest force seen is then within a few % of strain of
// the peak state, and each sample costs one pass over the contacts.
inline constexpr int kForceSamples = 11;

// Where one packing's density search ended: the contacts it prepared with, the preparation
// friction it ended with and the porosity that gave (within its tolerance).
struct PackingPreparation {
  std::uint64_t packing_seed = 0;
  // The contacts the candidate's run used.
  kernel::LinearContactParams contact;
  // The searched packing it sheared (consolidated with `contact`): its own search's end, or,
  // when `searched` is false, a near earlier candidate's (DemSimulator).
  kernel::EarlierPreparation preparation;
  bool searched = true;
};

// How far a candidate's contacts may lie from a searched packing's for the candidate to
// consolidate that packing instead of searching its own: |ln(ratio)| of the normal and shear
// stiffness coefficients (kn and ks; Hertz-Mindlin's 4/3 E* and 8 G*), the friction and the
// rolling friction each at most this (DemSimulator). The porosity decides in the end: a packing
// that settles outside the tolerance is searched after all.
inline constexpr double kReconsolidationReach = 0.25;
bool WithinReconsolidationReach(const kernel::LinearContactParams& searched,
                                const kernel::LinearContactParams& candidate);

// A preparation as its journal record (each condition's "preparations") and back
// (DemSimulator::Learn): the packing seed, whether it was searched, the run's contacts (keys
// "run_...") and the packing's, the preparation friction and porosity. Of each contact set kn,
// ks and friction always, the law's other parameters (rolling friction, G in Pa so that it
// reads back bit for bit, nu) where they differ from `law`, the job's, which the reader takes
// for a key left out (a linear job's records have none of them).
nlohmann::json PreparationRecord(const PackingPreparation& preparation,
                                 const kernel::LinearContactParams& law);
PackingPreparation PreparationFromRecord(const nlohmann::json& record,
                                         const kernel::LinearContactParams& law);

// What one condition of one candidate gave.
struct SimulatedCondition {
  kernel::TriaxialResult result;  // with its curve
  BondActivity bonds;             // bond counts and the largest forces of the sampled states
  // One per packing whose preparation met its porosity (journaled: a later candidate's search
  // starts from the nearest, DemSimulator::Learn).
  std::vector<PackingPreparation> preparations;
};

// Simulates every condition of the job, in job order, at the physical parameter values `values`
// (CalibrationJob::parameters order) with packings of `seed`. Physics failures are statuses in
// the results, never exceptions.
using ConditionSimulator = std::function<std::vector<SimulatedCondition>(
    const std::vector<double>& values, double bond_shear_over_tensile, std::uint64_t seed)>;

// Thrown out of the objective when the stop flag was raised while an evaluation ran: the
// evaluation is then not journaled (it would otherwise count as a failure) and is recomputed on
// resume.
class CalibrationInterrupted : public std::runtime_error {
 public:
  CalibrationInterrupted() : std::runtime_error("calibration stopped on request") {}
};

struct DemSimulatorOptions {
  // How a candidate's batch uses the cores (calibrate/evaluation.h). Missing packings are
  // prepared with the same split, as many at once as runs would be.
  BatchOptions batch;
  // Where packings are stored; created if missing.
  std::string packing_folder;
  // Polled by the runs; false stops them (status kStopped). May be empty.
  std::function<bool()> keep_going;
  // Progress messages (packing prepared), never two at once. May be empty.
  std::function<void(const std::string&)> log;
};

// The simulator of a real calibration. Each candidate's runs are consolidated with that
// candidate's contacts and held to their porosity target within
// simulation.sample.porosity_tolerance whatever the candidate's stiffness and friction (a
// condition out of it fails with its reason). What every candidate shares, per condition and
// packing seed, is made once, saved in the packing folder and reused (common random numbers):
// the compaction's start (the cloud compacted to near its target, kernel::MakeCompactionStart)
// and what a reference preparation from it at the approach contacts measured: the shift of the
// porosity model that every candidate's density search starts from (kept beside the start as
// <name>.shift.json; a target those contacts cannot reach still measures it).
//
// Where a candidate's packing comes from. A journaled candidate whose contacts lie within
// kReconsolidationReach of this one's hands over its searched packing: this candidate
// consolidates it with its own contacts (a few hundred steps instead of a search), so that
// neighbours (a Jacobian's finite differences, a short step) shear the same spheres and differ
// by their parameters, not by a new packing. If it settles outside the tolerance, or no
// searched packing is near, the candidate searches its own, starting where the nearest
// journaled search ended. Searched packings are kept in memory (kKeptSearchedPackings per
// condition and seed) and, when not kept (a resumed job), made again bit for bit from the
// shared start with the friction the journal records.
// The conditions of a candidate run in one RunTriaxialBatch; contact forces are sampled at
// kForceSamples strains per test.
class DemSimulator {
 public:
  DemSimulator(const CalibrationJob& job, DemSimulatorOptions options);
  std::vector<SimulatedCondition> operator()(const std::vector<double>& values,
                                             double bond_shear_over_tensile, std::uint64_t seed);
  // Learns which searched packing each run of a journaled evaluation sheared and where its
  // search ended (the payload's conditions[].preparations). A later candidate takes the
  // searched packing of the nearest journaled candidate in contacts (log kn, log ks, log
  // friction; the latest of equals) if it lies within kReconsolidationReach, so that a
  // Jacobian's neighbours and a bond-only difference shear what their centre sheared; a
  // search starts from where the nearest search ended. On the Table 2 twin, with every
  // candidate searching, that start cut the attempts per packing from 2.42 at the first
  // candidate to 1.48 over the next 36; the same contacts remake the same packing.
  void Learn(const nlohmann::json& payload);

 private:
  struct StartOrFailure {
    kernel::PreparationStart start;
    kernel::TriaxialStatus status = kernel::TriaxialStatus::kCompleted;
    std::string message;
  };
  // Prepares and saves the shared starts of these conditions that are neither remembered nor on
  // disk, several at once (each is the same whatever the split).
  void PrepareMissingStarts(const std::vector<kernel::TriaxialOptions>& conditions);
  using Logger = std::function<void(const std::string&)>;
  // Makes one condition's compaction start (saved as `path` + ".start") and its model shift
  // (`path` + ".shift.json"); remembers nothing (runs on a worker thread; `log` must be safe to
  // call from it).
  StartOrFailure PrepareStart(const std::string& name, const std::string& path,
                              const kernel::TriaxialOptions& options, int threads,
                              const Logger& log) const;
  // Of the journaled runs of this condition and packing seed (Learn), the one nearest these
  // contacts, among all or among those that searched their own packing; null if none.
  const PackingPreparation* NearestLearnt(std::size_t condition, std::uint64_t seed,
                                          const kernel::LinearContactParams& contact,
                                          bool searched_only) const;
  // The condition's shared start: remembered, else loaded from disk (prepared before).
  StartOrFailure StartFor(std::size_t condition, const kernel::TriaxialOptions& options);

  const CalibrationJob* job_;
  DemSimulatorOptions options_;
  std::map<std::string, StartOrFailure> starts_;  // by reference packing file name
  struct SearchedPacking {
    kernel::EarlierPreparation preparation;
    std::shared_ptr<const kernel::Packing> packing;  // as the search made it, not consolidated
  };
  static constexpr std::size_t kKeptSearchedPackings = 4;
  void KeepSearchedPacking(std::size_t condition, std::uint64_t seed,
                           const kernel::EarlierPreparation& preparation,
                           std::shared_ptr<const kernel::Packing> packing);
  // The searched packing `preparation` describes: kept, else made again (its steps added to
  // `steps`).
  const SearchedPacking& SearchedPackingOf(std::size_t condition, std::uint64_t seed,
                                           const kernel::TriaxialOptions& options,
                                           const kernel::EarlierPreparation& preparation,
                                           long* steps);
  std::map<std::pair<std::size_t, std::uint64_t>, std::deque<SearchedPacking>> searched_packings_;
  // The journaled preparations, by condition and packing seed, in journal order.
  std::map<std::pair<std::size_t, std::uint64_t>, std::vector<PackingPreparation>> learnt_;
  // Each condition's run time in the last call, s (0 = none yet): the next call's start order.
  std::vector<double> last_run_seconds_;
};

// The mean response of one candidate over several packings: per condition, the curves of every
// packing (same order in each element of `per_packing`) averaged row by row at the first
// packing's strains (the others interpolated linearly there; the mean ends at the shortest
// curve's end strain, with a last row interpolated there), every curve column alike; bond
// counts, steps (preparation, consolidation, shear), preparation attempts and wall times summed
// (what the candidate cost), the largest forces the largest of any packing, consolidated
// porosities and particle counts averaged; the other run facts (generated porosity, porosity
// target and tolerance) are the first packing's; the time step, its limit and their ratio are
// those of the packing whose step is nearest its limit. A
// condition any of whose packings did not complete takes that packing's result (its failure).
// One packing is returned unchanged.
std::vector<SimulatedCondition> AverageOverPackings(
    const std::vector<std::vector<SimulatedCondition>>& per_packing);

// A ConditionSimulator bound to a DemSimulator (which must outlive it).
ConditionSimulator AsConditionSimulator(DemSimulator* simulator);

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

// A parameter value for a progress line: 4 significant digits, without an exponent between
// 0.001 and 10^7 ("0.5123", "20000", "1.235e+08").
std::string ProgressValue(double value);

// A duration for a progress line: "40 s", "12 min", "3.4 h".
std::string DurationText(double seconds);

// Runs steps 1-5 of the file comment. Throws ConfigError for a bad reference or a journal of
// another job, CalibrationInterrupted when stopped mid-evaluation (the optimiser's own stop
// returns with optimizer.status == kStopped instead), std::runtime_error when a synthetic
// reference simulation fails (there is nothing to fit then).
CalibrationResult RunCalibration(const CalibrationJob& job, const ConditionSimulator& simulate,
                                 const CalibrationOptions& options);

}  // namespace triaxcal::calibrate
