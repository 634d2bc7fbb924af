#include "calibrate/fit/calibration.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <system_error>
#include <utility>

#include "calibrate/evaluation.h"
#include "calibrate/fit/calibration_format.h"
#include "calibrate/fit/dem_simulator.h"
#include "calibrate/fit/packing_average.h"
#include "calibrate/fit/synthetic_references.h"
#include "calibrate/fit/unbroken_bond_runs.h"
#include "calibrate/io/output_files.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

using format::Clock;
using format::CreateFolder;
using format::Hex;
using format::SecondsSince;
using format::Short;
namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kBestFitFile = "best_fit.json";
constexpr const char* kBestFitFormat = "triaxcal-best-fit/1";
constexpr const char* kPhaseOptimisation = "optimisation";
constexpr const char* kPhaseIdentifiability = "identifiability";
constexpr const char* kPhaseScatter = "scatter";
constexpr const char* kPhaseTruth = "truth";
// A twin's fit farther than this many standard errors from the truth gets a note.
constexpr double kTruthStandardErrors = 3.0;
// A unit coordinate this close to 0 or 1 counts as on the bound: the optimiser's x tolerance
// (1e-3 by default) cannot tell it from the bound.
constexpr double kOnBound = 1e-4;

// A number of a payload; JSON null (how nlohmann writes NaN) reads as NaN.
double Number(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number()) return kNaN;
  return it->get<double>();
}

json Finite(double value) { return std::isfinite(value) ? json(value) : json(); }

// TriaxialResult leaves a porosity, its target and its tolerance 0 when they were never set (a
// packing that could not be prepared, a porosity not held): null, not a value of 0.
json UnlessUnset(double value) { return Finite(value > 0.0 ? value : kNaN); }

json HexVector(const std::vector<double>& x) {
  json out = json::array();
  for (double v : x) out.push_back(Hex(v));
  return out;
}

// --- The calibration ----------------------------------------------------------------------------

// Per-condition outputs whose normalised sensitivities are reported.
const char* const kOutputKeys[] = {"peak_kPa", "strain_at_peak_pct", "modulus_MPa", "q_end_kPa",
                                   "second_end"};

class Calibration {
 public:
  Calibration(const CalibrationJob& job, const ConditionSimulator& simulate,
              const CalibrationOptions& options)
      : job_(job),
        simulate_(simulate),
        options_(options),
        out_(options.out_dir),
        bond_searched_(!job.parameters.parameters()[kBondTensileIndex].fixed) {}

  CalibrationResult Run();

 private:
  void Log(const std::string& line) const {
    if (options_.log) options_.log(line);
  }
  bool StopRequested() const {
    return options_.stop_requested != nullptr && options_.stop_requested->load();
  }
  EvaluationOutcome Evaluate(const std::vector<double>& u);
  // A candidate simulated with the packings of `seeds`, averaged (AverageOverPackings).
  std::vector<SimulatedCondition> SimulateOver(const std::vector<double>& values,
                                               const std::vector<std::uint64_t>& seeds) const;
  // Simulates, in one batch, the points of `points` (unit coordinates, the calibration's
  // packings) that are neither journaled nor simulated yet, for Evaluate to take in turn: the
  // finite-difference points of a Jacobian or of the identifiability step, which a sequence
  // would run one after another, fill as many cores and MPI ranks as they have runs. The same
  // numbers as one at a time: each point is planned from what was learnt before the batch, and
  // the finite-difference points of one centre take the centre's packings either way (their
  // distance to it is one step, to each other more).
  void Prefetch(const std::vector<std::vector<double>>& points);
  // The same for the sample-scatter points of the identifiability step (the optimum's unit
  // coordinates, then a packing seed), each on its own packing: their runs in one batch.
  void PrefetchScatter(const std::vector<std::vector<double>>& points);
  // Keeps a prefetched batch's results for Evaluate: point i's sims, its share of the time since
  // `start`, the batch's number.
  void KeepBatch(const std::vector<std::vector<double>>& points,
                 std::vector<std::vector<SimulatedCondition>> sims, Clock::time_point start);
  json ConditionPayload(std::size_t c, const SimulatedCondition& sim,
                        const ConditionFit& fit) const;
  FitCurve MakeFitCurve(std::size_t c, const SimulatedCondition& sim,
                        const ConditionFit& fit) const;
  void WriteBestFitCache(const std::vector<double>& u, const std::vector<FitCurve>& curves) const;
  std::optional<std::vector<FitCurve>> ReadBestFitCache(const std::vector<double>& u) const;
  std::vector<FitCurve> BestCurves(const std::vector<double>& u);
  // How many journal records `record`'s evaluation was planned from (CalibrationOptions::
  // plan_as_of).
  std::size_t PlannedFrom(const JournalRecord& record) const;
  // The best ok journaled value of the search's points; with_differences adds the finite
  // differences (points with the calibration's packings a continuation may start from).
  double BestJournaledValue(bool with_differences) const;
  // The 2 p finite-difference points around the optimum, and the free parameter each moves.
  struct Neighbour {
    std::size_t parameter = 0;
    std::vector<double> u;  // unit coordinates; equal to the optimum where a bound leaves no room
    double theta = 0.0;     // the moved parameter's physical value
    const JournalRecord* record = nullptr;
  };
  std::vector<Neighbour> Neighbours(const CalibrationResult& result) const;
  // Evaluates (or replays) every neighbour that differs from `centre`, in order.
  void EvaluateNeighbours(const std::vector<Neighbour>& neighbours,
                          const std::vector<double>& centre);
  // The result's best point, values, objective and record, from result->optimizer.
  void AdoptOptimizerBest(CalibrationResult* result) const;
  // Evaluates (or replays) the neighbours of the optimum; while one scores below it, runs the
  // local phase again from the best such point (IdentifiabilityOptions::
  // better_neighbour_continuations).
  void ContinueFromBetterNeighbours(CalibrationResult* result,
                                    const ResidualObjective& residual_objective);
  // The steps of Run(), in order.
  void LoadReferences(CalibrationResult* result);
  void OpenJournal();
  // The journaled objective, with each point's residuals read from its journal record.
  ResidualObjective JournaledResiduals();
  void Search(const ResidualObjective& residual_objective, CalibrationResult* result);
  // A note where the best parameters' packings missed their porosity (a fixed preparation
  // friction; with the density searched such a condition failed).
  void NotePorosityDrift(CalibrationResult* result) const;
  void Identifiability(CalibrationResult* result);
  void ScoreTruth(CalibrationResult* result);
  std::string ParameterText(const std::vector<double>& values) const;
  // The first progress line's account of the evaluation budget (SplitEvaluationBudget).
  std::string SearchBudgetText() const;

  const CalibrationJob& job_;
  const ConditionSimulator& simulate_;
  const CalibrationOptions& options_;
  fs::path out_;
  std::vector<ReferenceCurve> references_;
  // Points simulated by Prefetch and not evaluated yet, with their share of the batch's time and
  // the batch's number (1, 2, ...; the journal's payload key "batch", which
  // scripts/mpi_schedule.py reads).
  struct Prefetched {
    std::vector<SimulatedCondition> sims;
    double seconds = 0.0;
    int batch = 0;
  };
  std::map<std::vector<double>, Prefetched> prefetched_;
  int prefetch_batches_ = 0;
  // Simulated candidates whose runs a stronger bond would repeat; filled only where the bond
  // strength is searched (a fixed one never differs between candidates).
  UnbrokenBondRuns unbroken_bonds_{kBondTensileIndex};
  const bool bond_searched_;
  std::optional<Journal> journal_;
  // Every evaluation goes through it, so its counts are the job's.
  std::optional<JournaledObjective> objective_;
  std::string phase_ = kPhaseOptimisation;
  int computed_ = 0;
  double computed_seconds_ = 0.0;  // time spent on the computed_ evaluations
};

std::string Calibration::ParameterText(const std::vector<double>& values) const {
  std::string text;
  for (std::size_t j : job_.parameters.free()) {
    text += (text.empty() ? "" : " ") + job_.parameters.parameters()[j].name + "=" +
            ProgressValue(values[j]);
  }
  return text;
}

std::string Calibration::SearchBudgetText() const {
  const EvaluationBudgetParts budget = SplitEvaluationBudget(job_);
  if (job_.parameters.dimension() == 0) return "evaluation budget: 1 (every parameter fixed)";
  const OptimizerOptions& o = job_.optimizer;
  std::string sources;
  if (o.global_algorithm) {
    sources = "optimizer.global_max_evaluations " + std::to_string(o.global_max_evaluations);
  }
  if (o.local_algorithm) {
    sources += (sources.empty() ? "" : " + ") + std::string("optimizer.max_evaluations ") +
               std::to_string(o.max_evaluations);
  }
  std::string text =
      "evaluation budget: the search's " + std::to_string(budget.search) + " (" + sources + ")";
  if (budget.Added() > 0) {
    text += "; after it the method may add up to " + std::to_string(budget.Added()) + ": " +
            AddedEvaluationsText(budget);
  }
  return text;
}

json Calibration::ConditionPayload(std::size_t c, const SimulatedCondition& sim,
                                   const ConditionFit& fit) const {
  const kernel::TriaxialResult& r = sim.result;
  json p;
  p["name"] = job_.conditions[c].name;
  p["status"] = kernel::TriaxialStatusName(r.status);
  p["message"] = r.message;
  p["fit_ok"] = fit.ok;
  p["failure"] = fit.failure;
  p["objective"] = Finite(fit.ok ? fit.objective : kNaN);
  p["peak_kPa"] = Finite(fit.ok ? fit.peak_kPa : kNaN);
  p["strain_at_peak_pct"] = Finite(fit.ok ? fit.strain_at_peak_pct : kNaN);
  p["modulus_MPa"] = Finite(fit.ok ? fit.modulus_MPa : kNaN);
  p["deviator_rmse_kPa"] = Finite(fit.ok ? fit.deviator_rmse_kPa : kNaN);
  p["deviator_nrmse"] = Finite(fit.ok ? fit.deviator_nrmse : kNaN);
  p["peak_relative_error"] = Finite(fit.ok ? fit.peak_relative_error : kNaN);
  p["modulus_relative_error"] = Finite(fit.ok ? fit.modulus_relative_error : kNaN);
  p["second_rmse"] = Finite(fit.ok ? fit.second_rmse : kNaN);
  p["second_nrmse"] = Finite(fit.ok ? fit.second_nrmse : kNaN);
  p["q_end_kPa"] = Finite(fit.ok && !fit.deviator_kPa.empty() ? fit.deviator_kPa.back() : kNaN);
  p["second_end"] = Finite(fit.ok && !fit.second.empty() ? fit.second.back() : kNaN);
  p["residuals"] = fit.ok ? json(fit.residuals) : json::array();
  p["particles"] = r.particles;
  p["porosity_consolidated"] = UnlessUnset(r.porosity_consolidated);
  p["porosity_target"] = UnlessUnset(r.porosity_target);
  p["porosity_tolerance"] = UnlessUnset(r.porosity_tolerance);
  p["preparation_attempts"] = r.preparation_attempts.size();
  json preparations = json::array();
  for (const PackingPreparation& k : sim.preparations) {
    preparations.push_back(PreparationRecord(k, job_.simulation.base.contact.linear));
  }
  p["preparations"] = preparations;
  p["preparation_steps"] = r.generation_steps;
  p["consolidation_steps"] = r.consolidation_steps;
  p["preparation_wall_time_s"] = r.preparation_wall_time_s;
  p["consolidation_wall_time_s"] = r.consolidation_wall_time_s;
  p["shear_wall_time_s"] = r.shear_wall_time_s;
  p["shear_steps"] = r.shear_steps;
  p["time_step_s"] = r.time_step;
  p["time_step_limit_s"] = r.time_step_limit;  // 0: shearing did not start
  p["time_step_over_limit"] = r.time_step_over_limit;
  p["bonds_installed"] = sim.bonds.bonds_installed;
  p["bonds_broken_tensile"] = sim.bonds.broken_tensile;
  p["bonds_broken_shear"] = sim.bonds.broken_shear;
  p["max_bond_tension_N"] = sim.bonds.max_bond_tension_N;
  p["max_bond_shear_N"] = sim.bonds.max_bond_shear_N;
  p["max_normal_force_N"] = sim.bonds.max_normal_force_N;
  p["max_shear_force_N"] = sim.bonds.max_shear_force_N;
  p["wall_time_s"] = r.wall_time_s;
  return p;
}

FitCurve Calibration::MakeFitCurve(std::size_t c, const SimulatedCondition& sim,
                                   const ConditionFit& fit) const {
  const ConditionSpec& condition = job_.conditions[c];
  FitCurve curve;
  curve.curve_csv = CurveCsv(sim.result.curve);
  curve.summary = SummaryJson(sim.result, condition.drainage, condition.confining_stress);
  curve.deviator_kPa = fit.deviator_kPa;
  curve.second = fit.second;
  return curve;
}

void Calibration::WriteBestFitCache(const std::vector<double>& u,
                                    const std::vector<FitCurve>& curves) const {
  json conditions = json::array();
  for (std::size_t c = 0; c < curves.size(); ++c) {
    conditions.push_back({{"name", job_.conditions[c].name},
                          {"curve_csv", curves[c].curve_csv},
                          {"summary_json", curves[c].summary.dump()},
                          {"deviator_kPa", curves[c].deviator_kPa},
                          {"second", curves[c].second}});
  }
  const json cache = {
      {"format", kBestFitFormat}, {"x_bits", HexVector(u)}, {"conditions", conditions}};
  WriteFilesAtomically({{(out_ / kBestFitFile).string(), cache.dump() + "\n"}});
}

std::optional<std::vector<FitCurve>> Calibration::ReadBestFitCache(
    const std::vector<double>& u) const {
  std::ifstream in(out_ / kBestFitFile, std::ios::binary);
  if (!in) return std::nullopt;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const json cache = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (cache.is_discarded() || !cache.is_object() || cache.value("format", "") != kBestFitFormat ||
      cache.value("x_bits", json()) != HexVector(u)) {
    return std::nullopt;
  }
  const json& conditions = cache["conditions"];
  if (!conditions.is_array() || conditions.size() != job_.conditions.size()) return std::nullopt;
  std::vector<FitCurve> curves;
  for (const json& item : conditions) {
    FitCurve curve;
    curve.curve_csv = item.value("curve_csv", "");
    curve.summary = ordered_json::parse(item.value("summary_json", "{}"), nullptr,
                                        /*allow_exceptions=*/false);
    if (curve.summary.is_discarded()) return std::nullopt;
    for (const json& v : item.value("deviator_kPa", json::array())) {
      curve.deviator_kPa.push_back(v.is_number() ? v.get<double>() : kNaN);
    }
    for (const json& v : item.value("second", json::array())) {
      curve.second.push_back(v.is_number() ? v.get<double>() : kNaN);
    }
    curves.push_back(std::move(curve));
  }
  return curves;
}

double Calibration::BestJournaledValue(bool with_differences) const {
  double best = std::numeric_limits<double>::infinity();
  for (const JournalRecord& r : journal_->records()) {
    const std::string phase = r.payload.value("phase", "");
    if (r.status == "ok" &&
        (phase == kPhaseOptimisation || (with_differences && phase == kPhaseIdentifiability))) {
      best = std::min(best, r.value);
    }
  }
  return best;
}

std::vector<SimulatedCondition> Calibration::SimulateOver(
    const std::vector<double>& values, const std::vector<std::uint64_t>& seeds) const {
  return SimulateOverPackings(simulate_, job_, values, job_.bond_shear_over_tensile, seeds,
                              [this] { return StopRequested(); });
}

void Calibration::Prefetch(const std::vector<std::vector<double>>& points) {
  // A simulator without a batch over candidates runs them one at a time anyway.
  if (!simulate_.several()) return;
  std::vector<std::vector<double>> pending, values;
  for (const std::vector<double>& u : points) {
    // Points with a packing seed of their own (scatter seeds) go through PrefetchScatter.
    if (u.size() != job_.parameters.dimension()) continue;
    if (journal_->Find(u) != nullptr || prefetched_.count(u) != 0) continue;
    if (std::find(pending.begin(), pending.end(), u) != pending.end()) continue;
    std::vector<double> v = job_.parameters.Values(u);
    // Evaluate takes an earlier candidate's runs for it: nothing to run.
    if (unbroken_bonds_.Find(v, job_.packing_seeds)) continue;
    pending.push_back(u);
    values.push_back(std::move(v));
  }
  if (pending.size() < 2) return;  // one point gains nothing from a batch
  const Clock::time_point start = Clock::now();
  KeepBatch(pending,
            SimulateCandidatesOverPackings(simulate_, job_, values, job_.bond_shear_over_tensile,
                                           job_.packing_seeds, [this] { return StopRequested(); }),
            start);
}

void Calibration::PrefetchScatter(const std::vector<std::vector<double>>& points) {
  if (!simulate_.several() || points.empty()) return;
  const std::size_t p = job_.parameters.dimension();
  std::vector<std::vector<double>> pending;
  std::vector<std::uint64_t> seeds;
  for (const std::vector<double>& x : points) {
    TRIAXCAL_CHECK(x.size() == p + 1 && std::equal(x.begin(), x.end() - 1, points[0].begin()));
    if (journal_->Find(x) != nullptr || prefetched_.count(x) != 0) continue;
    pending.push_back(x);
    seeds.push_back(static_cast<std::uint64_t>(x.back()));
  }
  if (pending.size() < 2) return;  // one point gains nothing from a batch
  const Clock::time_point start = Clock::now();
  const std::vector<double> u(points[0].begin(), points[0].end() - 1);
  KeepBatch(pending,
            SimulateOnEachPacking(simulate_, job_, job_.parameters.Values(u),
                                  job_.bond_shear_over_tensile, seeds,
                                  [this] { return StopRequested(); }),
            start);
}

void Calibration::KeepBatch(const std::vector<std::vector<double>>& points,
                            std::vector<std::vector<SimulatedCondition>> sims,
                            Clock::time_point start) {
  const double share = SecondsSince(start) / static_cast<double>(points.size());
  ++prefetch_batches_;
  for (std::size_t i = 0; i < points.size(); ++i) {
    prefetched_[points[i]] = {std::move(sims[i]), share, prefetch_batches_};
  }
}

EvaluationOutcome Calibration::Evaluate(const std::vector<double>& x) {
  if (StopRequested()) throw CalibrationInterrupted();
  const Clock::time_point start = Clock::now();
  // A point with one coordinate more than the parameters carries another packing seed (the
  // sample-scatter evaluations of the identifiability step: one other packing, compared with
  // the mean over objective.packing_seeds); the journal keys on it too.
  std::vector<double> u = x;
  std::vector<std::uint64_t> seeds = job_.packing_seeds;
  if (u.size() == job_.parameters.dimension() + 1) {
    seeds = {static_cast<std::uint64_t>(u.back())};
    u.pop_back();
  }
  const std::uint64_t seed = seeds.front();
  const std::vector<double> values = job_.parameters.Values(u);
  std::vector<SimulatedCondition> sims;
  double batch_seconds = 0.0;  // this point's share of a Prefetch batch
  int batch = 0;
  int repeats = -1;  // the record whose runs this candidate repeats (UnbrokenBondRuns)
  if (const auto found = prefetched_.find(x); found != prefetched_.end()) {
    sims = std::move(found->second.sims);
    batch_seconds = found->second.seconds;
    batch = found->second.batch;
    prefetched_.erase(found);
  } else if (const std::optional<UnbrokenBondRuns::Match> match =
                 unbroken_bonds_.Find(values, seeds)) {
    sims = RepeatedRuns(*match->conditions);
    repeats = match->record;
  } else {
    sims = SimulateOver(values, seeds);
  }
  std::vector<ConditionFit> fits;
  json conditions = json::array();
  json failures = json::array();
  for (std::size_t c = 0; c < sims.size(); ++c) {
    const kernel::TriaxialResult& r = sims[c].result;
    ConditionFit fit;
    if (r.status != kernel::TriaxialStatus::kCompleted) {
      fit.failure = "simulation " + kernel::TriaxialStatusName(r.status) + ": " + r.message;
    } else {
      const LabTest simulated =
          CurveAsLabTest(r.curve, job_.conditions[c].drainage, job_.conditions[c].confining_stress,
                         job_.conditions[c].name);
      fit = CompareWithReference(references_[c], simulated, job_.objective);
    }
    if (!fit.ok) failures.push_back(job_.conditions[c].name + ": " + fit.failure);
    conditions.push_back(ConditionPayload(c, sims[c], fit));
    fits.push_back(std::move(fit));
  }
  EvaluationOutcome outcome;
  outcome.value = CombineObjective(fits, job_.objective);
  outcome.status = failures.empty() ? "ok" : "failed";
  json parameters = json::object();
  for (std::size_t i = 0; i < values.size(); ++i) {
    parameters[job_.parameters.parameters()[i].name] = values[i];
  }
  outcome.payload = {{"phase", phase_},          {"packing_seed", seed},
                     {"packing_seeds", seeds},   {"parameters", parameters},
                     {"conditions", conditions}, {"failures", failures}};
  if (batch > 0) outcome.payload["batch"] = batch;  // simulated with the others of its batch
  if (repeats >= 0) outcome.payload[kRepeatsRunsOfKey] = repeats;
  const double previous_best = BestJournaledValue(/*with_differences=*/false);
  const int index = static_cast<int>(journal_->records().size());
  if (bond_searched_ && repeats < 0) unbroken_bonds_.Remember(index, values, seeds, sims);
  ++computed_;
  if (failures.empty() && phase_ == kPhaseOptimisation && outcome.value < previous_best) {
    // The best point's curves are kept as they are computed, so the final report needs no rerun.
    std::vector<FitCurve> curves;
    for (std::size_t c = 0; c < sims.size(); ++c)
      curves.push_back(MakeFitCurve(c, sims[c], fits[c]));
    WriteBestFitCache(u, curves);
  }
  // The progress line's best includes the differences: a continuation starts from one.
  const bool candidate = phase_ == kPhaseOptimisation || phase_ == kPhaseIdentifiability;
  const double best_so_far = BestJournaledValue(/*with_differences=*/true);
  const double best =
      failures.empty() && candidate ? std::min(best_so_far, outcome.value) : best_so_far;
  // Progress: this evaluation, the search's budget and, said apart, what the method may add
  // after it ("budget 24; at most 104 in all" read as a contradiction of max_evaluations 24),
  // and the time the rest would take at the mean so far (an upper bound: the optimiser usually
  // stops sooner). SearchBudgetText, logged before the search, spells out the parts.
  const double seconds = SecondsSince(start) + batch_seconds;
  outcome.seconds_before = batch_seconds;
  computed_seconds_ += seconds;
  const EvaluationBudgetParts budget = SplitEvaluationBudget(job_);
  const int left = std::max(0, budget.Total() - (index + 1));
  std::string where = phase_ + "; search budget " + std::to_string(budget.search);
  if (budget.Added() > 0) where += ", up to " + std::to_string(budget.Added()) + " more after it";
  Log("evaluation " + std::to_string(index) + " (" + where + "): " +
      (failures.empty() ? "objective " + Short(outcome.value)
                        : "FAILED, penalty " + Short(outcome.value) + " (" +
                              failures[0].get<std::string>() + ")") +
      ", best " + (std::isfinite(best) ? Short(best) : std::string("-")) + "  " +
      ParameterText(values) + "  [" + format::SecondsText(seconds) + "; at most " +
      DurationText(left * computed_seconds_ / computed_) + " left]" +
      (repeats >= 0 ? "; the runs of evaluation " + std::to_string(repeats) +
                          ", where no bond broke (stronger bonds repeat them)"
                    : std::string()));
  // Journaled next (JournaledObjective), so told now: what a resume is told of this record.
  if (options_.on_record) options_.on_record(outcome.payload);
  return outcome;
}

std::vector<FitCurve> Calibration::BestCurves(const std::vector<double>& u) {
  if (std::optional<std::vector<FitCurve>> cached = ReadBestFitCache(u)) return *cached;
  // The cache belongs to another point (a job resumed after its cache was removed, or a best
  // point that was a finite difference): simulate the best point again, planned from the
  // records its evaluation was planned from. The kernel is deterministic, so these are the
  // journaled curves; a difference is said, not hidden.
  Log("re-simulating the best point for its curves (no matching " + std::string(kBestFitFile) +
      ")");
  const JournalRecord* record = journal_->Find(u);
  if (options_.plan_as_of && record != nullptr) options_.plan_as_of(PlannedFrom(*record));
  const std::vector<double> values = job_.parameters.Values(u);
  const std::vector<SimulatedCondition> sims = SimulateOver(values, job_.packing_seeds);
  if (options_.plan_as_of) options_.plan_as_of(std::nullopt);
  std::vector<FitCurve> curves;
  for (std::size_t c = 0; c < sims.size(); ++c) {
    ConditionFit fit;
    if (sims[c].result.status == kernel::TriaxialStatus::kCompleted) {
      fit = CompareWithReference(
          references_[c],
          CurveAsLabTest(sims[c].result.curve, job_.conditions[c].drainage,
                         job_.conditions[c].confining_stress, job_.conditions[c].name),
          job_.objective);
    }
    curves.push_back(MakeFitCurve(c, sims[c], fit));
    const json* journaled =
        record != nullptr && record->status == "ok" ? &record->payload["conditions"][c] : nullptr;
    if (journaled != nullptr && fit.ok && journaled->value("peak_kPa", kNaN) != fit.peak_kPa) {
      Log("warning: condition '" + job_.conditions[c].name + "': the best point simulated again " +
          "peaks at " + Short(fit.peak_kPa) + " kPa, its journaled evaluation at " +
          Short(journaled->value("peak_kPa", kNaN)) + " kPa: its curves are not the fit table's");
    }
  }
  WriteBestFitCache(u, curves);
  return curves;
}

std::size_t Calibration::PlannedFrom(const JournalRecord& record) const {
  // The candidates of a batch are planned together, from the records before the first of them
  // (DemSimulator::SimulateCandidates); the batch's records are journaled one after another.
  const int batch = record.payload.value("batch", 0);
  int first = record.index;
  const std::vector<JournalRecord>& records = journal_->records();
  while (batch > 0 && first > 0 && records[first - 1].payload.value("batch", 0) == batch) --first;
  return static_cast<std::size_t>(first);
}

// The residuals of a record, all conditions, scaled by 1/sqrt(C) so that their squares sum to
// the objective; empty if the record failed.
std::vector<double> RecordResiduals(const JournalRecord& record) {
  std::vector<double> r;
  if (record.status != "ok") return r;
  const json& conditions = record.payload["conditions"];
  const double scale = 1.0 / std::sqrt(static_cast<double>(conditions.size()));
  for (const json& c : conditions) {
    for (const json& v : c["residuals"])
      r.push_back(v.is_number() ? scale * v.get<double>() : kNaN);
  }
  return r;
}

std::vector<double> RecordOutputs(const JournalRecord& record) {
  std::vector<double> y;
  for (const json& c : record.payload["conditions"]) {
    for (const char* key : kOutputKeys) y.push_back(record.status == "ok" ? Number(c, key) : kNaN);
  }
  return y;
}

std::vector<Calibration::Neighbour> Calibration::Neighbours(const CalibrationResult& result) const {
  const ParameterSpace& space = job_.parameters;
  const double h = job_.identifiability.relative_step;
  std::vector<Neighbour> neighbours;
  for (std::size_t j = 0; j < space.dimension(); ++j) {
    const ParameterSpec& spec = space.parameters()[space.free()[j]];
    const double theta = result.best_values[space.free()[j]];
    const double porosity_step = j < job_.porosity_steps.size() ? job_.porosity_steps[j] : 0.0;
    double up, down;
    if (porosity_step > 0.0) {  // a porosity's relative step is no density step (porosity_steps.h)
      up = theta + porosity_step;
      down = theta - porosity_step;
    } else if (spec.log_scale) {
      up = theta * std::exp(h);
      down = theta * std::exp(-h);
    } else if (theta != 0.0) {
      up = theta * (1.0 + h);
      down = theta * (1.0 - h);
    } else {
      up = theta + h * (spec.upper - spec.lower);
      down = theta - h * (spec.upper - spec.lower);
    }
    for (const double moved : {up, down}) {
      Neighbour n;
      n.parameter = j;
      n.u = result.best_point;
      n.u[j] = space.ToUnit(j, moved);
      n.theta = space.FromUnit(j, n.u[j]);
      neighbours.push_back(std::move(n));
    }
  }
  return neighbours;
}

void Calibration::EvaluateNeighbours(const std::vector<Neighbour>& neighbours,
                                     const std::vector<double>& centre) {
  std::vector<std::vector<double>> points;
  for (const Neighbour& n : neighbours) {
    if (n.u != centre) points.push_back(n.u);
  }
  Prefetch(points);
  for (const Neighbour& n : neighbours) {
    if (n.u == centre) continue;
    if (StopRequested()) throw CalibrationInterrupted();
    objective_->Evaluate(n.u);
  }
}

void Calibration::AdoptOptimizerBest(CalibrationResult* result) const {
  result->best_point = result->optimizer.best_x;
  result->best_values = job_.parameters.Values(result->best_point);
  result->best_objective = result->optimizer.best_value;
  if (const JournalRecord* best = journal_->Find(result->best_point)) {
    result->best_record = best->index;
  }
}

void Calibration::ContinueFromBetterNeighbours(CalibrationResult* result,
                                               const ResidualObjective& residual_objective) {
  const IdentifiabilityOptions& id = job_.identifiability;
  const OptimizerOptions& search = job_.optimizer;
  for (int round = 1; round <= id.better_neighbour_continuations; ++round) {
    if (!search.local_algorithm) return;  // a global-only search has no local phase to resume
    phase_ = kPhaseIdentifiability;
    const std::vector<Neighbour> neighbours = Neighbours(*result);
    EvaluateNeighbours(neighbours, result->best_point);
    // The best neighbour that beats the optimum by more than the optimiser would call a gain.
    const double threshold =
        result->best_objective - search.relative_f_tolerance * std::fabs(result->best_objective);
    const Neighbour* better = nullptr;
    double better_value = threshold;
    for (const Neighbour& n : neighbours) {
      const JournalRecord* record = journal_->Find(n.u);
      if (record == nullptr || record->status != "ok" || !(record->value < better_value)) continue;
      better = &n;
      better_value = record->value;
    }
    if (better == nullptr) return;
    const std::string name =
        job_.parameters.parameters()[job_.parameters.free()[better->parameter]].name;
    const std::string from = name + " = " + ProgressValue(better->theta);
    Log("continuation " + std::to_string(round) + ": the finite-difference point " + from +
        " has objective " + Short(better_value) + ", below the optimum's " +
        Short(result->best_objective) + ": the local search goes on from it");
    phase_ = kPhaseOptimisation;
    OptimizerOptions local = search;
    local.global_algorithm.reset();
    local.prefetch = [this](const std::vector<std::vector<double>>& points) { Prefetch(points); };
    const std::size_t n = job_.parameters.dimension();
    OptimizerSummary more = Minimize(residual_objective, better->u, std::vector<double>(n, 0.0),
                                     std::vector<double>(n, 1.0), local, options_.stop_requested);
    OptimizerSummary& summary = result->optimizer;
    for (OptimizerPhaseSummary phase : more.phases) {
      phase.message =
          "continuation " + std::to_string(round) + " from " + from + ": " + phase.message;
      summary.message += "; " + phase.message;
      summary.phases.push_back(std::move(phase));
    }
    summary.status = more.status;
    summary.evaluations += more.evaluations;
    if (more.best_value < summary.best_value) {
      summary.best_x = more.best_x;
      summary.best_value = more.best_value;
      AdoptOptimizerBest(result);
    }
    if (more.status == OptimizerStatus::kStopped ||
        more.status == OptimizerStatus::kStopValueReached) {
      return;
    }
  }
}

void Calibration::Identifiability(CalibrationResult* result) {
  const ParameterSpace& space = job_.parameters;
  const std::size_t p = space.dimension();
  const std::vector<double>& u_star = result->best_point;
  const JournalRecord* center = journal_->Find(u_star);
  TRIAXCAL_CHECK(center != nullptr);
  if (center->status != "ok") {
    result->notes.push_back("identifiability: the best point's evaluation failed; no analysis");
    return;
  }
  phase_ = kPhaseIdentifiability;
  std::string porosity_steps;
  for (std::size_t j = 0; j < p && j < job_.porosity_steps.size(); ++j) {
    if (job_.porosity_steps[j] <= 0.0) continue;
    porosity_steps +=
        ", " + space.parameters()[space.free()[j]].name + " +-" + Short(job_.porosity_steps[j]);
  }
  Log("identifiability: finite differences of " + std::to_string(p) + " parameters (step " +
      Short(100.0 * job_.identifiability.relative_step) + " %" + porosity_steps + ")");
  // plus[j] and minus[j]: parameter j moved up and down (Neighbours' order).
  const std::vector<Neighbour> neighbours = Neighbours(*result);
  std::vector<Neighbour> plus(p), minus(p);
  std::vector<double> scales(p), values(p);
  for (std::size_t j = 0; j < p; ++j) {
    plus[j] = neighbours[2 * j];
    minus[j] = neighbours[2 * j + 1];
    const ParameterSpec& spec = space.parameters()[space.free()[j]];
    values[j] = result->best_values[space.free()[j]];
    scales[j] = values[j] > 0.0 ? values[j] : spec.upper - spec.lower;
  }
  // Evaluate (or replay) every side that differs from the centre, through the journal.
  EvaluateNeighbours(neighbours, u_star);
  // The optimum with other packings, for the sample-scatter uncertainty.
  phase_ = kPhaseScatter;
  std::vector<std::vector<double>> scatter_points;
  for (const std::uint64_t seed : job_.identifiability.scatter_seeds) {
    scatter_points.push_back(u_star);
    scatter_points.back().push_back(static_cast<double>(seed));
  }
  PrefetchScatter(scatter_points);
  for (const std::vector<double>& x : scatter_points) {
    if (StopRequested()) throw CalibrationInterrupted();
    objective_->Evaluate(x);
  }
  // Records may have moved while appending: look them up once all are in.
  center = journal_->Find(u_star);
  for (std::size_t j = 0; j < p; ++j) {
    for (Neighbour* side : {&plus[j], &minus[j]}) side->record = journal_->Find(side->u);
  }

  const std::vector<double> r0 = RecordResiduals(*center);
  const std::vector<double> y0 = RecordOutputs(*center);
  IdentifiabilityInput input;
  input.residuals = r0;
  input.calibration_packings = static_cast<int>(job_.packing_seeds.size());
  input.reference_samples = job_.reference == ReferenceKind::kSynthetic
                                ? static_cast<int>(job_.synthetic.seeds.size())
                                : 1;
  input.jacobian.assign(r0.size(), std::vector<double>(p, kNaN));
  input.unavailable_reason.assign(p, "");
  for (std::size_t c = 0; c < job_.conditions.size(); ++c) {
    for (const char* key : kOutputKeys)
      input.outputs.push_back(job_.conditions[c].name + ":" + key);
  }
  input.output_sensitivity.assign(input.outputs.size(), std::vector<double>(p, kNaN));
  // Normalisers of the outputs: the reference's own values.
  std::vector<double> y_ref;
  for (const ReferenceCurve& ref : references_) {
    y_ref.insert(y_ref.end(), {ref.peak_kPa, ref.strain_at_peak_pct, ref.modulus_MPa, ref.peak_kPa,
                               ref.second_scale});
  }
  for (std::size_t j = 0; j < p; ++j) {
    input.parameters.push_back(space.parameters()[space.free()[j]].name);
    input.values.push_back(values[j]);
    input.scales.push_back(scales[j]);
    // Central where both sides succeeded, else one-sided with the centre.
    const Neighbour* hi = plus[j].record->status == "ok" ? &plus[j] : nullptr;
    const Neighbour* lo = minus[j].record->status == "ok" ? &minus[j] : nullptr;
    const Neighbour centre_side{j, u_star, values[j], center};
    if (hi == nullptr && lo == nullptr) {
      input.unavailable_reason[j] = "both finite-difference simulations failed";
      continue;
    }
    if (hi == nullptr) hi = &centre_side;
    if (lo == nullptr) lo = &centre_side;
    const double d_theta = hi->theta - lo->theta;
    if (!(d_theta != 0.0)) {
      input.unavailable_reason[j] = "the bounds leave no room for a finite difference";
      continue;
    }
    const std::vector<double> r_hi = RecordResiduals(*hi->record);
    const std::vector<double> r_lo = RecordResiduals(*lo->record);
    if (r_hi.size() != r0.size() || r_lo.size() != r0.size()) {
      input.unavailable_reason[j] = "residual vectors of different lengths";
      continue;
    }
    for (std::size_t i = 0; i < r0.size(); ++i) {
      input.jacobian[i][j] = (r_hi[i] - r_lo[i]) / d_theta * scales[j];
    }
    const std::vector<double> y_hi = RecordOutputs(*hi->record);
    const std::vector<double> y_lo = RecordOutputs(*lo->record);
    for (std::size_t i = 0; i < y0.size(); ++i) {
      const double norm = std::fabs(y_ref[i]) > 0.0 ? std::fabs(y_ref[i]) : 1.0;
      input.output_sensitivity[i][j] = (y_hi[i] - y_lo[i]) / d_theta * scales[j] / norm;
    }
  }
  for (const std::vector<double>& x : scatter_points) {
    const JournalRecord* record = journal_->Find(x);
    const std::vector<double> r = RecordResiduals(*record);
    if (r.size() != r0.size()) {
      result->notes.push_back("sample scatter: the optimum failed with packing seed " +
                              std::to_string(static_cast<std::uint64_t>(x.back())) +
                              "; left out of the scatter uncertainty");
      continue;
    }
    std::vector<double> shift(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) shift[i] = r[i] - r0[i];
    input.scatter_residual_shifts.push_back(shift);
  }
  IdentifiabilityResult analysis = AnalyseIdentifiability(input, job_.identifiability);

  // The bond strength: did any bond break at the optimum or its neighbours?
  std::vector<BondActivity> activity(job_.conditions.size());
  auto gather = [&](const JournalRecord* record) {
    const json& conditions = record->payload["conditions"];
    for (std::size_t c = 0; c < conditions.size() && c < activity.size(); ++c) {
      const json& x = conditions[c];
      BondActivity& a = activity[c];
      a.condition = job_.conditions[c].name;
      a.bonds_installed = std::max(a.bonds_installed, x.value("bonds_installed", 0L));
      a.broken_tensile += x.value("bonds_broken_tensile", 0L);
      a.broken_shear += x.value("bonds_broken_shear", 0L);
      a.max_bond_tension_N = std::max(a.max_bond_tension_N, x.value("max_bond_tension_N", 0.0));
      a.max_bond_shear_N = std::max(a.max_bond_shear_N, x.value("max_bond_shear_N", 0.0));
      a.max_normal_force_N = std::max(a.max_normal_force_N, x.value("max_normal_force_N", 0.0));
      a.max_shear_force_N = std::max(a.max_shear_force_N, x.value("max_shear_force_N", 0.0));
    }
  };
  gather(center);
  for (std::size_t j = 0; j < p; ++j) {
    gather(plus[j].record);
    gather(minus[j].record);
  }
  const double tensile = result->best_values[3];
  const double shear = tensile * job_.bond_shear_over_tensile;
  const ParameterSpec& bond = space.parameters()[3];
  if (tensile > 0.0) {
    if (const std::optional<std::string> reason = DiagnoseBondStrength(activity, tensile, shear)) {
      if (!bond.fixed) {
        for (ParameterIdentifiability& par : analysis.parameters) {
          if (par.name == bond.name) AddFlag(&par, "bond_never_breaks", *reason);
        }
      } else {
        result->notes.push_back("bond strength fixed at " + Short(tensile) + " N: " + *reason);
      }
    }
  }
  // An optimum on a bound: the data want a value outside the box, so neither the value nor its
  // linearised uncertainty means what it would inside.
  for (std::size_t j = 0; j < p; ++j) {
    if (u_star[j] > kOnBound && u_star[j] < 1.0 - kOnBound) continue;
    const ParameterSpec& spec = space.parameters()[space.free()[j]];
    const bool lower = u_star[j] <= kOnBound;
    for (ParameterIdentifiability& par : analysis.parameters) {
      if (par.name != spec.name) continue;
      AddFlag(&par, "at_bound",
              "the optimum lies on the " + std::string(lower ? "lower" : "upper") + " bound " +
                  Short(lower ? spec.lower : spec.upper) +
                  ": the data push the parameter outside the box, so its value and uncertainty "
                  "are not a calibration (widen the bounds, or the model cannot follow the "
                  "data there)");
    }
  }
  for (std::size_t j = 0; j < p; ++j) {
    for (const Neighbour* side : {&plus[j], &minus[j]}) {
      if (side->record->status == "ok" && side->record->value < result->best_objective) {
        result->notes.push_back(FlagNotAtMinimum(input.parameters[j], side->theta,
                                                 side->record->value, result->best_objective,
                                                 &analysis));
      }
    }
  }
  result->outputs = input.outputs;
  result->output_sensitivity = input.output_sensitivity;
  result->identifiability = std::move(analysis);
}

void Calibration::ScoreTruth(CalibrationResult* result) {
  const ParameterSpace& space = job_.parameters;
  const std::vector<ParameterSpec>& specs = space.parameters();
  const std::vector<double>& truth = job_.synthetic.values;
  // The truth must be a point of this job's search space: inside the bounds, and every fixed
  // parameter at its true value.
  std::string why_not;
  for (std::size_t i = 0; i < specs.size() && why_not.empty(); ++i) {
    const ParameterSpec& spec = specs[i];
    if (spec.fixed && spec.value != truth[i]) {
      why_not = "the job fixes " + spec.name + " at " + Short(spec.value) + ", the truth is " +
                Short(truth[i]);
    } else if (!spec.fixed && (truth[i] < spec.lower || truth[i] > spec.upper)) {
      why_not = "the true " + spec.name + " " + Short(truth[i]) + " lies outside the bounds [" +
                Short(spec.lower) + ", " + Short(spec.upper) + "]";
    }
  }
  if (why_not.empty() && job_.bond_shear_over_tensile != job_.synthetic.bond_shear_over_tensile) {
    why_not = "the job's bond_shear_over_tensile " + Short(job_.bond_shear_over_tensile) +
              " is not the truth's " + Short(job_.synthetic.bond_shear_over_tensile);
  }
  if (!why_not.empty()) {
    result->notes.push_back("truth not scored: " + why_not);
    return;
  }
  std::vector<double> u(space.dimension());
  for (std::size_t j = 0; j < u.size(); ++j) u[j] = space.ToUnit(j, truth[space.free()[j]]);
  phase_ = kPhaseTruth;
  Log("scoring the true parameters with the calibration's packings");
  if (StopRequested()) throw CalibrationInterrupted();
  objective_->Evaluate(u);
  const JournalRecord* record = journal_->Find(u);
  TRIAXCAL_CHECK(record != nullptr);
  result->truth_record = record->index;
  if (record->status != "ok") {
    result->notes.push_back("truth scoring: the simulation at the true parameters failed (" +
                            record->payload["failures"][0].get<std::string>() + ")");
    return;
  }
  result->truth_objective = record->value;
  const std::string scores = "the true parameters score " + Short(record->value) +
                             " with the calibration's packings, the fit " +
                             Short(result->best_objective);
  if (record->value < result->best_objective) {
    result->notes.push_back(scores +
                            ": the search stopped short of a better point (a larger "
                            "budget, restarts or a global phase would reach it)");
  } else {
    result->notes.push_back(
        scores +
        ": the fit is the better point on these packings, so its distance from the "
        "truth is the sample scatter between the reference's packings and the "
        "calibration's (averaging more packings on both sides shrinks it)");
  }
  // Does the report's uncertainty cover the fit's distance from the truth? 3 standard errors:
  // a normal error exceeds that in 0.3 % of fits.
  if (result->identifiability) {
    for (const ParameterIdentifiability& par : result->identifiability->parameters) {
      const std::size_t i = space.Find(par.name);
      const std::optional<double> z = StandardErrorsFrom(par, truth[i]);
      if (!z || *z <= kTruthStandardErrors) continue;
      result->notes.push_back(
          par.name + " lies " + Short(std::fabs(par.value - truth[i])) + " from the truth, " +
          Short(*z) +
          " standard errors (Gauss-Newton and scatter combined): the report's uncertainty "
          "understates this parameter's error in this twin (linearised errors miss a valley "
          "that flattens beyond the finite differences, or too few scatter seeds)");
    }
  }
}

CalibrationResult Calibration::Run() {
  const Clock::time_point start = Clock::now();
  CalibrationResult result;
  CreateFolder(out_);
  LoadReferences(&result);  // 1.
  OpenJournal();            // 2-4: the journaled search.
  Search(JournaledResiduals(), &result);
  NotePorosityDrift(&result);
  if (result.best_record >= 0 && result.optimizer.status != OptimizerStatus::kStopped) {
    Log("optimiser: " + result.optimizer.message);
    result.best_curves = BestCurves(result.best_point);
    // 5. Identifiability.
    if (job_.identifiability.enabled) Identifiability(&result);
    // 6. A twin's truth.
    if (job_.reference == ReferenceKind::kSynthetic && job_.synthetic.score_truth) {
      ScoreTruth(&result);
    }
  }
  result.computed_evaluations = objective_->computed_evaluations();
  // Not objective_'s replay count: the differences are looked up again after a continuation.
  result.replayed_evaluations =
      static_cast<int>(journal_->records().size()) - result.computed_evaluations;
  result.records = journal_->records();
  result.wall_time_s = SecondsSince(start);
  return result;
}

void Calibration::LoadReferences(CalibrationResult* result) {
  if (job_.reference == ReferenceKind::kSynthetic) {
    result->reference_tests =
        SyntheticReferences(job_, simulate_, out_, options_.log, &result->reference_metadata_paths);
  } else {
    for (const ConditionSpec& c : job_.conditions) {
      result->reference_tests.push_back(c.lab);
      result->reference_metadata_paths.push_back(c.lab_metadata_path);
      // A unit the magnitudes suggest (LabUnitWarnings): said when the run starts and kept in
      // calibration.json's notes, where the fit's result is read.
      for (const std::string& warning : c.lab.warnings) {
        Log("warning: condition '" + c.name + "': " + warning);
        result->notes.push_back("lab data of condition '" + c.name + "': " + warning);
      }
    }
  }
  for (std::size_t c = 0; c < job_.conditions.size(); ++c) {
    references_.push_back(MakeReferenceCurve(result->reference_tests[c],
                                             job_.conditions[c].axial_strain_end * 100.0,
                                             job_.objective, job_.conditions[c].name));
  }
  result->references = references_;
}

void Calibration::OpenJournal() {
  journal_ = Journal::Open((out_ / kJournalFile).string(), job_.fingerprint);
  if (!journal_->records().empty()) {
    Log("resuming: " + std::to_string(journal_->records().size()) +
        " evaluations in the journal are replayed, not recomputed" +
        (journal_->discarded_lines() > 0 ? " (a torn last line was discarded)" : ""));
  }
  if (options_.on_record) {
    for (const JournalRecord& r : journal_->records()) options_.on_record(r.payload);
  }
  Log(SearchBudgetText());
}

ResidualObjective Calibration::JournaledResiduals() {
  objective_.emplace([this](const std::vector<double>& u) { return Evaluate(u); }, &*journal_);
  // The residuals come from the journal record (computed or replayed), so a resumed
  // Levenberg-Marquardt search sees the same numbers as the killed one.
  return [this](const std::vector<double>& u) {
    ResidualValue v;
    v.value = objective_->Evaluate(u);
    if (const JournalRecord* record = journal_->Find(u)) v.residuals = RecordResiduals(*record);
    return v;
  };
}

void Calibration::Search(const ResidualObjective& residual_objective, CalibrationResult* result) {
  const std::size_t n = job_.parameters.dimension();
  if (n == 0) {
    // Every parameter fixed (a prediction): the one point, evaluated once.
    result->optimizer.best_x.clear();
    result->optimizer.best_value = residual_objective({}).value;
    result->optimizer.evaluations = 1;
    result->optimizer.status = OptimizerStatus::kConverged;
    result->optimizer.message = "no free parameter: the fixed point evaluated once";
  } else {
    OptimizerOptions search = job_.optimizer;
    search.prefetch = [this](const std::vector<std::vector<double>>& points) { Prefetch(points); };
    result->optimizer =
        Minimize(residual_objective, job_.parameters.StartPoint(), std::vector<double>(n, 0.0),
                 std::vector<double>(n, 1.0), search, options_.stop_requested);
  }
  AdoptOptimizerBest(result);
  // A reached stop value is the user's "good enough": no continuation then.
  if (result->best_record >= 0 && result->optimizer.status != OptimizerStatus::kStopped &&
      result->optimizer.status != OptimizerStatus::kStopValueReached &&
      job_.identifiability.enabled) {
    ContinueFromBetterNeighbours(result, residual_objective);
  }
}

void Calibration::NotePorosityDrift(CalibrationResult* result) const {
  // With the density searched, a condition off its porosity failed; with a fixed preparation
  // friction the porosity is whatever that friction gives, which the report says.
  const kernel::SampleOptions& sample = job_.simulation.base.sample;
  const JournalRecord* best = journal_->Find(result->best_point);
  if (best != nullptr && !sample.auto_generation_friction) {
    const json& conditions = best->payload["conditions"];
    std::string drift;
    for (std::size_t c = 0; c < conditions.size() && c < job_.conditions.size(); ++c) {
      const double target = ConditionPorosity(job_, c, result->best_values);
      const double reached = Number(conditions[c], "porosity_consolidated");
      if (std::isfinite(reached) && std::fabs(reached - target) > sample.porosity_tolerance) {
        drift += (drift.empty() ? "" : ", ") + job_.conditions[c].name + " " + Short(reached) +
                 " (target " + Short(target) + ")";
      }
    }
    if (!drift.empty()) {
      result->notes.push_back(
          "consolidated porosity more than simulation.sample.porosity_tolerance = " +
          Short(sample.porosity_tolerance) + " from its target at the best parameters: " + drift +
          "; the job fixes simulation.sample.generation_friction, so the packings are not made "
          "to the target porosity (\"auto\" searches for it)");
    }
  }
}

}  // namespace

EvaluationBudgetParts SplitEvaluationBudget(const CalibrationJob& job) {
  const OptimizerOptions& o = job.optimizer;
  EvaluationBudgetParts parts;
  if (job.parameters.dimension() == 0) {  // a prediction: the fixed point, evaluated once
    parts.search = 1;
    return parts;
  }
  parts.search = (o.global_algorithm ? o.global_max_evaluations : 0) +
                 (o.local_algorithm ? o.max_evaluations : 0);
  if (job.identifiability.enabled) {
    parts.finite_differences = 2 * static_cast<int>(job.parameters.free().size());
    parts.scatter = static_cast<int>(job.identifiability.scatter_seeds.size());
    // A global-only search has no local phase to continue.
    if (o.local_algorithm) {
      parts.continuations = job.identifiability.better_neighbour_continuations;
      parts.per_continuation = o.max_evaluations + parts.finite_differences;
    }
  }
  if (job.reference == ReferenceKind::kSynthetic && job.synthetic.score_truth) parts.truth = 1;
  return parts;
}

int EvaluationBudget(const CalibrationJob& job) { return SplitEvaluationBudget(job).Total(); }

std::string AddedEvaluationsText(const EvaluationBudgetParts& parts) {
  std::string text;
  auto add = [&text](int count, const std::string& what) {
    if (count > 0) text += (text.empty() ? "" : ", ") + std::to_string(count) + " " + what;
  };
  add(parts.finite_differences, "finite-difference points");  // 2 per free parameter
  add(parts.scatter, parts.scatter == 1 ? "scatter packing" : "scatter packings");
  if (parts.continuations > 0) {
    text += std::string(text.empty() ? "" : ", ") + "up to " + std::to_string(parts.continuations) +
            (parts.continuations == 1 ? " continuation" : " continuations") + " of up to " +
            std::to_string(parts.per_continuation) + " evaluations" +
            (parts.continuations == 1 ? "" : " each") +
            " (a local search and its finite differences)";
  }
  add(parts.truth, "run of the true parameters");
  return text;
}

CalibrationResult RunCalibration(const CalibrationJob& job, const ConditionSimulator& simulate,
                                 const CalibrationOptions& options) {
  Calibration calibration(job, simulate, options);
  return calibration.Run();
}

}  // namespace triaxcal::calibrate
