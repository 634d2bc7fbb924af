#include "calibrate/calibration.h"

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
#include <mutex>
#include <system_error>
#include <utility>

#include "calibrate/evaluation.h"
#include "calibrate/run_outputs.h"
#include "kernel/core/error.h"
#include "kernel/protocol/sample_preparation.h"
#include "kernel/state/packing_io.h"

namespace triaxcal::calibrate {
namespace {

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

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

Drainage LabDrainage(kernel::Drainage drainage) {
  return drainage == kernel::Drainage::kDrained ? Drainage::kDrained : Drainage::kUndrained;
}

// A number of a payload; JSON null (how nlohmann writes NaN) reads as NaN.
double Number(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number()) return kNaN;
  return it->get<double>();
}

json Finite(double value) { return std::isfinite(value) ? json(value) : json(); }

std::string Hex(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  char text[17];
  std::snprintf(text, sizeof text, "%016" PRIx64, bits);
  return text;
}

json HexVector(const std::vector<double>& x) {
  json out = json::array();
  for (double v : x) out.push_back(Hex(v));
  return out;
}

std::string Short(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

std::string Cell12(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

void CreateFolder(const fs::path& folder) {
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) throw std::runtime_error("cannot create " + folder.string() + ": " + error.message());
}

// --- Synthetic references, as lab-format files ------------------------------------------------

// The lab-format metadata of a synthetic reference: every key the loader requires, each saying
// loudly that this is not laboratory data.
ordered_json SyntheticMetadata(const CalibrationJob& job, std::size_t c,
                               const kernel::TriaxialResult& result) {
  const ConditionSpec& condition = job.conditions[c];
  const std::vector<double>& v = job.synthetic.values;
  const std::string parameters =
      "friction " + Short(v[0]) + ", kn " + Short(v[1]) + " N/m, kn/ks " + Short(v[2]) +
      ", bond tensile " + Short(v[3]) + " N (shear " +
      Short(v[3] * job.synthetic.bond_shear_over_tensile) + " N), porosity " +
      Short(ConditionPorosity(job, c, v)) + ", packing " + SeedsDescription(job.synthetic);
  const double p0 = result.curve.empty() ? condition.confining_stress / 1000.0
                                         : result.curve.front().mean_effective / 1000.0;
  return ordered_json{
      {"format", kLabTestFormat},
      {"test_id", "SYNTHETIC-" + condition.name},
      {"data_set", "synthetic"},
      {"material",
       "SYNTHETIC reference curve simulated by triaxcal (twin experiment), not a "
       "material and not laboratory data: " +
           parameters},
      {"test_type", "triaxial_compression"},
      {"drainage", DrainageName(LabDrainage(condition.drainage))},
      {"curve_file", "reference.csv"},
      {"columns",
       {{"axial_strain_pct", "simulated axial strain (synthetic)"},
        {"deviator_kPa", "simulated deviator (synthetic)"},
        {"volumetric_strain_pct", "simulated volumetric strain (synthetic)"},
        {"excess_pore_pressure_kPa", "simulated excess pore pressure (synthetic; 0 drained)"},
        {"mean_effective_kPa", "simulated mean effective stress (synthetic)"}}},
      {"confining_kPa", condition.confining_stress / 1000.0},
      {"mean_effective_initial_kPa", p0 > 0.0 ? p0 : condition.confining_stress / 1000.0},
      {"void_ratio_initial", nullptr},
      {"dry_density_g_cm3", nullptr},
      {"relative_density_pct", nullptr},
      {"density_note", "synthetic: DEM porosity " + Short(ConditionPorosity(job, c, v)) +
                           " (consolidated " + Short(result.porosity_consolidated) + ")"},
      {"specific_gravity", nullptr},
      {"specific_gravity_note", "synthetic: particle density " +
                                    Short(job.simulation.base.sample.particle_density) +
                                    " kg/m3 in the simulation"},
      {"specimen_preparation", nullptr},
      {"source", "triaxcal calibrate, synthetic_reference of the job in ../../resolved.json"},
      {"source_file", "reference/" + condition.name + "/curve.csv"},
      {"source_sha256", "not applicable: synthetic"},
      {"licence", "synthetic data made by triaxcal; no restriction"},
      {"attribution", "SYNTHETIC (triaxcal twin experiment)"},
      {"notes",
       {"SYNTHETIC: made by triaxcal at the synthetic reference's parameters with "
        "packing " +
        SeedsDescription(job.synthetic) +
        ", different from the calibration's; never mix with laboratory data."}},
      {"conversion", {"curve.csv of the reference run, columns renamed to the lab format"}}};
}

std::string SyntheticCurveCsv(const std::vector<kernel::CurvePoint>& curve) {
  std::string out =
      "axial_strain_pct,deviator_kPa,volumetric_strain_pct,excess_pore_pressure_kPa,"
      "mean_effective_kPa\n";
  for (const kernel::CurvePoint& c : curve) {
    out += Cell12(c.axial_strain * 100.0) + "," + Cell12(c.deviator / 1000.0) + "," +
           Cell12(c.volumetric_strain * 100.0) + "," + Cell12(c.excess_pore_pressure / 1000.0) +
           "," + Cell12(c.mean_effective / 1000.0) + "\n";
  }
  return out;
}

// One parameter set simulated on the packing of each seed and averaged (AverageOverPackings).
// `stop_requested` (may be empty) is asked before each packing: when it says stop, or a run
// stopped because it did, this throws CalibrationInterrupted.
std::vector<SimulatedCondition> SimulateOverPackings(const ConditionSimulator& simulate,
                                                     const CalibrationJob& job,
                                                     const std::vector<double>& values,
                                                     double bond_shear_over_tensile,
                                                     const std::vector<std::uint64_t>& seeds,
                                                     const std::function<bool()>& stop_requested) {
  const auto stopping = [&] { return stop_requested && stop_requested(); };
  std::vector<std::vector<SimulatedCondition>> per_packing;
  for (const std::uint64_t seed : seeds) {
    if (stopping()) throw CalibrationInterrupted();
    per_packing.push_back(simulate(values, bond_shear_over_tensile, seed));
    TRIAXCAL_CHECK(per_packing.back().size() == job.conditions.size());
    for (const SimulatedCondition& sim : per_packing.back()) {
      if (sim.result.status == kernel::TriaxialStatus::kStopped && stopping()) {
        throw CalibrationInterrupted();
      }
    }
  }
  return AverageOverPackings(per_packing);
}

// Loads (simulating and writing first where missing) the synthetic reference of every condition.
std::vector<LabTest> SyntheticReferences(const CalibrationJob& job,
                                         const ConditionSimulator& simulate, const fs::path& out,
                                         const std::function<void(const std::string&)>& log,
                                         std::vector<std::string>* metadata_paths) {
  const fs::path root = out / "reference";
  bool missing = false;
  for (const ConditionSpec& c : job.conditions) {
    missing |= !fs::exists(root / c.name / "reference.json");
  }
  if (missing) {
    if (log)
      log("simulating the synthetic reference curves (packing " + SeedsDescription(job.synthetic) +
          ")");
    const std::vector<SimulatedCondition> runs =
        SimulateOverPackings(simulate, job, job.synthetic.values,
                             job.synthetic.bond_shear_over_tensile, job.synthetic.seeds, nullptr);
    for (std::size_t c = 0; c < runs.size(); ++c) {
      const kernel::TriaxialResult& r = runs[c].result;
      // Runs stop only when asked to (Ctrl-C): nothing is written, the next start redoes it.
      if (r.status == kernel::TriaxialStatus::kStopped) throw CalibrationInterrupted();
      if (r.status != kernel::TriaxialStatus::kCompleted) {
        throw std::runtime_error("synthetic reference of condition '" + job.conditions[c].name +
                                 "' failed (" + kernel::TriaxialStatusName(r.status) +
                                 "): " + r.message);
      }
    }
    for (std::size_t c = 0; c < runs.size(); ++c) {
      const ConditionSpec& condition = job.conditions[c];
      const fs::path folder = root / condition.name;
      if (fs::exists(folder / "reference.json")) continue;
      CreateFolder(folder);
      ordered_json summary =
          SummaryJson(runs[c].result, condition.drainage, condition.confining_stress);
      summary["synthetic"] = true;
      summary["note"] =
          "SYNTHETIC reference run of a twin experiment (triaxcal calibrate), not "
          "laboratory data";
      // reference.json last: its presence marks the folder complete.
      WriteFilesAtomically(
          {{(folder / "curve.csv").string(), CurveCsv(runs[c].result.curve)},
           {(folder / "summary.json").string(), summary.dump(2) + "\n"},
           {(folder / "reference.csv").string(), SyntheticCurveCsv(runs[c].result.curve)}});
      WriteFilesAtomically({{(folder / "reference.json").string(),
                             SyntheticMetadata(job, c, runs[c].result).dump(2) + "\n"}});
    }
  }
  std::vector<LabTest> tests;
  for (const ConditionSpec& c : job.conditions) {
    const std::string path = (root / c.name / "reference.json").string();
    tests.push_back(LoadLabTest(path));  // read back: a resumed job sees the same numbers
    metadata_paths->push_back(path);
  }
  return tests;
}

// --- The calibration ----------------------------------------------------------------------------

// Per-condition outputs whose normalised sensitivities are reported.
const char* const kOutputKeys[] = {"peak_kPa", "strain_at_peak_pct", "modulus_MPa", "q_end_kPa",
                                   "second_end"};

class Calibration {
 public:
  Calibration(const CalibrationJob& job, const ConditionSimulator& simulate,
              const CalibrationOptions& options)
      : job_(job), simulate_(simulate), options_(options), out_(options.out_dir) {}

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
  json ConditionPayload(std::size_t c, const SimulatedCondition& sim,
                        const ConditionFit& fit) const;
  FitCurve MakeFitCurve(std::size_t c, const SimulatedCondition& sim,
                        const ConditionFit& fit) const;
  void WriteBestFitCache(const std::vector<double>& u, const std::vector<FitCurve>& curves) const;
  std::optional<std::vector<FitCurve>> ReadBestFitCache(const std::vector<double>& u) const;
  std::vector<FitCurve> BestCurves(const std::vector<double>& u);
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
  p["porosity_consolidated"] = Finite(r.porosity_consolidated);
  p["porosity_target"] = Finite(r.porosity_target > 0.0 ? r.porosity_target : kNaN);
  p["porosity_tolerance"] = Finite(r.porosity_tolerance > 0.0 ? r.porosity_tolerance : kNaN);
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
  const std::vector<SimulatedCondition> sims = SimulateOver(values, seeds);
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
  outcome.payload = {{"phase", phase_},
                     {"packing_seed", seed},
                     {"packing_seeds", seeds},
                     {"parameters", parameters},
                     {"conditions", conditions},
                     {"failures", failures}};
  const double previous_best = BestJournaledValue(/*with_differences=*/false);
  const int index = static_cast<int>(journal_->records().size());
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
  const double seconds = SecondsSince(start);
  computed_seconds_ += seconds;
  const EvaluationBudgetParts budget = SplitEvaluationBudget(job_);
  const int left = std::max(0, budget.Total() - (index + 1));
  std::string where = phase_ + "; search budget " + std::to_string(budget.search);
  if (budget.Added() > 0) where += ", up to " + std::to_string(budget.Added()) + " more after it";
  char elapsed[32];
  std::snprintf(elapsed, sizeof elapsed, "%.1f s", seconds);
  Log("evaluation " + std::to_string(index) + " (" + where + "): " +
      (failures.empty() ? "objective " + Short(outcome.value)
                        : "FAILED, penalty " + Short(outcome.value) + " (" +
                              failures[0].get<std::string>() + ")") +
      ", best " + (std::isfinite(best) ? Short(best) : std::string("-")) + "  " +
      ParameterText(values) + "  [" + elapsed + "; at most " +
      DurationText(left * computed_seconds_ / computed_) + " left]");
  // Journaled next (JournaledObjective), so told now: what a resume is told of this record.
  if (options_.on_record) options_.on_record(outcome.payload);
  return outcome;
}

std::vector<FitCurve> Calibration::BestCurves(const std::vector<double>& u) {
  if (std::optional<std::vector<FitCurve>> cached = ReadBestFitCache(u)) return *cached;
  // The cache belongs to another point (a job resumed after its cache was removed): simulate the
  // best point again; the kernel is deterministic, so these are the journaled curves.
  Log("re-simulating the best point for its curves (no matching " + std::string(kBestFitFile) +
      ")");
  const std::vector<double> values = job_.parameters.Values(u);
  const std::vector<SimulatedCondition> sims = SimulateOver(values, job_.packing_seeds);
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
  }
  WriteBestFitCache(u, curves);
  return curves;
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
    double up, down;
    if (spec.log_scale) {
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
  Log("identifiability: finite differences of " + std::to_string(p) + " parameters (step " +
      Short(100.0 * job_.identifiability.relative_step) + " %)");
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
    std::vector<double> x = u_star;
    x.push_back(static_cast<double>(seed));
    if (StopRequested()) throw CalibrationInterrupted();
    objective_->Evaluate(x);
    scatter_points.push_back(x);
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

  // 1. References.
  if (job_.reference == ReferenceKind::kSynthetic) {
    result.reference_tests =
        SyntheticReferences(job_, simulate_, out_, options_.log, &result.reference_metadata_paths);
  } else {
    for (const ConditionSpec& c : job_.conditions) {
      result.reference_tests.push_back(c.lab);
      result.reference_metadata_paths.push_back(c.lab_metadata_path);
      // A unit the magnitudes suggest (LabUnitWarnings): said when the run starts and kept in
      // calibration.json's notes, where the fit's result is read.
      for (const std::string& warning : c.lab.warnings) {
        Log("warning: condition '" + c.name + "': " + warning);
        result.notes.push_back("lab data of condition '" + c.name + "': " + warning);
      }
    }
  }
  for (std::size_t c = 0; c < job_.conditions.size(); ++c) {
    references_.push_back(MakeReferenceCurve(result.reference_tests[c],
                                             job_.conditions[c].axial_strain_end * 100.0,
                                             job_.objective, job_.conditions[c].name));
  }
  result.references = references_;

  // 2-4. The journaled search.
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
  objective_.emplace([this](const std::vector<double>& u) { return Evaluate(u); }, &*journal_);
  // The residuals come from the journal record (computed or replayed), so a resumed
  // Levenberg-Marquardt search sees the same numbers as the killed one.
  const ResidualObjective residual_objective = [this](const std::vector<double>& u) {
    ResidualValue v;
    v.value = objective_->Evaluate(u);
    if (const JournalRecord* record = journal_->Find(u)) v.residuals = RecordResiduals(*record);
    return v;
  };
  const std::size_t n = job_.parameters.dimension();
  if (n == 0) {
    // Every parameter fixed (a prediction): the one point, evaluated once.
    result.optimizer.best_x.clear();
    result.optimizer.best_value = residual_objective({}).value;
    result.optimizer.evaluations = 1;
    result.optimizer.status = OptimizerStatus::kConverged;
    result.optimizer.message = "no free parameter: the fixed point evaluated once";
  } else {
    result.optimizer =
        Minimize(residual_objective, job_.parameters.StartPoint(), std::vector<double>(n, 0.0),
                 std::vector<double>(n, 1.0), job_.optimizer, options_.stop_requested);
  }
  AdoptOptimizerBest(&result);
  // A reached stop value is the user's "good enough": no continuation then.
  if (result.best_record >= 0 && result.optimizer.status != OptimizerStatus::kStopped &&
      result.optimizer.status != OptimizerStatus::kStopValueReached &&
      job_.identifiability.enabled) {
    ContinueFromBetterNeighbours(&result, residual_objective);
  }
  // With the density searched, a condition off its porosity failed; with a fixed preparation
  // friction the porosity is whatever that friction gives, which the report says.
  const kernel::SampleOptions& sample = job_.simulation.base.sample;
  const JournalRecord* best = journal_->Find(result.best_point);
  if (best != nullptr && !sample.auto_generation_friction) {
    const json& conditions = best->payload["conditions"];
    std::string drift;
    for (std::size_t c = 0; c < conditions.size() && c < job_.conditions.size(); ++c) {
      const double target = ConditionPorosity(job_, c, result.best_values);
      const double reached = Number(conditions[c], "porosity_consolidated");
      if (std::isfinite(reached) && std::fabs(reached - target) > sample.porosity_tolerance) {
        drift += (drift.empty() ? "" : ", ") + job_.conditions[c].name + " " + Short(reached) +
                 " (target " + Short(target) + ")";
      }
    }
    if (!drift.empty()) {
      result.notes.push_back(
          "consolidated porosity more than simulation.sample.porosity_tolerance = " +
          Short(sample.porosity_tolerance) + " from its target at the best parameters: " + drift +
          "; the job fixes simulation.sample.generation_friction, so the packings are not made "
          "to the target porosity (\"auto\" searches for it)");
    }
  }
  const bool stopped = result.optimizer.status == OptimizerStatus::kStopped;
  if (result.best_record >= 0 && !stopped) {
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

// Folds one snapshot's contact forces into the bond activity of its test.
void AddSnapshot(const kernel::FieldSnapshot& snapshot, BondActivity* a) {
  for (const kernel::ContactField& c : snapshot.contacts) {
    a->max_normal_force_N = std::max(a->max_normal_force_N, c.normal_force);
    a->max_shear_force_N = std::max(a->max_shear_force_N, c.shear_force);
    if (c.bonded) {
      a->max_bond_tension_N = std::max(a->max_bond_tension_N, -c.normal_force);
      a->max_bond_shear_N = std::max(a->max_bond_shear_N, c.shear_force);
    }
  }
}

std::string PackingKey(const CalibrationJob& job, const kernel::TriaxialOptions& o,
                       std::size_t condition) {
  // Everything the shared start reads (MakeCompactionStart, and the reference preparation at
  // the approach contacts): the sample, engine, wall friction and servo settings of the
  // resolved job, the porosity, confining stress and seed. The contact section does not enter:
  // the start is made at the approach contacts, whatever the candidate's.
  json key = job.resolved["simulation"];
  key.erase("contact");
  key.erase("test");
  key["engine"].erase("threads");
  // Read only after preparation (kernel::TriaxialOptions); absent from older jobs' keys.
  key["engine"].erase("time_step_limit_fraction");
  EraseKeysOlderJobsLacked(o.sample, &key["sample"]);
  key["porosity_bits"] = Hex(o.sample.porosity);
  key["confining_bits"] = Hex(o.confining_stress);
  key["seed"] = o.sample.seed;
  key["preparation"] = "candidate_contacts_from_shared_start";
  return job.conditions[condition].name + "_seed" + std::to_string(o.sample.seed) + "_" +
         Fnv1a64Hex(key.dump()) + ".packing";
}

// The real-valued curve columns that interpolation and the mean over packings carry (the bond
// counts are integers: averaged apart and rounded).
using CurveColumn = double kernel::CurvePoint::*;
constexpr CurveColumn kAveragedColumns[] = {&kernel::CurvePoint::axial_stress,
                                            &kernel::CurvePoint::radial_stress,
                                            &kernel::CurvePoint::deviator,
                                            &kernel::CurvePoint::mean_effective,
                                            &kernel::CurvePoint::volumetric_strain,
                                            &kernel::CurvePoint::excess_pore_pressure,
                                            &kernel::CurvePoint::coordination_number,
                                            &kernel::CurvePoint::porosity,
                                            &kernel::CurvePoint::inertial_number,
                                            &kernel::CurvePoint::force_ratio,
                                            &kernel::CurvePoint::bond_max_tension,
                                            &kernel::CurvePoint::bond_max_shear};

// Linear interpolation of the curve's rows at axial strain e (within its range), every column.
kernel::CurvePoint CurveAt(const std::vector<kernel::CurvePoint>& curve, double e) {
  std::size_t hi = 1;
  while (hi + 1 < curve.size() && curve[hi].axial_strain < e) ++hi;
  const kernel::CurvePoint& a = curve[hi - 1];
  const kernel::CurvePoint& b = curve[hi];
  const double span = b.axial_strain - a.axial_strain;
  const double t = span > 0.0 ? std::min(std::max((e - a.axial_strain) / span, 0.0), 1.0) : 0.0;
  kernel::CurvePoint p = t < 0.5 ? a : b;
  p.axial_strain = e;
  for (const CurveColumn column : kAveragedColumns) {
    p.*column = a.*column + t * (b.*column - a.*column);
  }
  return p;
}

}  // namespace

std::vector<SimulatedCondition> AverageOverPackings(
    const std::vector<std::vector<SimulatedCondition>>& per_packing) {
  TRIAXCAL_CHECK(!per_packing.empty());
  if (per_packing.size() == 1) return per_packing.front();
  const std::size_t count = per_packing.front().size();
  const double n = static_cast<double>(per_packing.size());
  std::vector<SimulatedCondition> out(count);
  for (std::size_t c = 0; c < count; ++c) {
    // Every packing's, failed or not: what later candidates learn from.
    std::vector<PackingPreparation> preparations;
    for (const std::vector<SimulatedCondition>& packing : per_packing) {
      TRIAXCAL_CHECK(packing.size() == count);
      preparations.insert(preparations.end(), packing[c].preparations.begin(),
                          packing[c].preparations.end());
    }
    const SimulatedCondition* failed = nullptr;
    for (const std::vector<SimulatedCondition>& packing : per_packing) {
      TRIAXCAL_CHECK(packing.size() == count);
      const kernel::TriaxialResult& r = packing[c].result;
      if (r.status != kernel::TriaxialStatus::kCompleted || r.curve.size() < 2) {
        failed = &packing[c];
        break;
      }
    }
    if (failed != nullptr) {
      out[c] = *failed;
      out[c].preparations = preparations;
      continue;
    }
    const SimulatedCondition& first = per_packing.front()[c];
    SimulatedCondition& mean = out[c];
    mean = first;
    double end = std::numeric_limits<double>::infinity();
    for (const std::vector<SimulatedCondition>& packing : per_packing) {
      end = std::min(end, packing[c].result.curve.back().axial_strain);
    }
    // The mean row at strain e, given the first packing's row there.
    auto mean_row = [&](kernel::CurvePoint sum, double e) {
      double intact = static_cast<double>(sum.bonds_intact);
      double tensile = static_cast<double>(sum.bonds_broken_tensile);
      double shear = static_cast<double>(sum.bonds_broken_shear);
      for (std::size_t k = 1; k < per_packing.size(); ++k) {
        const kernel::CurvePoint p = CurveAt(per_packing[k][c].result.curve, e);
        for (const CurveColumn column : kAveragedColumns) sum.*column += p.*column;
        intact += static_cast<double>(p.bonds_intact);
        tensile += static_cast<double>(p.bonds_broken_tensile);
        shear += static_cast<double>(p.bonds_broken_shear);
      }
      for (const CurveColumn column : kAveragedColumns) sum.*column /= n;
      // Bond counts on the curve: the mean sample's, rounded.
      sum.bonds_intact = std::lround(intact / n);
      sum.bonds_broken_tensile = std::lround(tensile / n);
      sum.bonds_broken_shear = std::lround(shear / n);
      return sum;
    };
    mean.result.curve.clear();
    for (const kernel::CurvePoint& row : first.result.curve) {
      if (row.axial_strain > end) {
        // Every run stops at the first step at or past the end strain, so the curves end a
        // hair apart (8.00001 % and 8.00004 %): the last mean row is at the shortest end, not
        // dropped, or the mean would stop one output interval short of every run.
        if (mean.result.curve.back().axial_strain < end) {
          mean.result.curve.push_back(mean_row(CurveAt(first.result.curve, end), end));
        }
        break;
      }
      mean.result.curve.push_back(mean_row(row, row.axial_strain));
    }
    // Totals over the packings (the bond diagnosis counts every bond of every sample).
    mean.bonds = first.bonds;
    mean.result.porosity_consolidated = 0.0;
    double particles = 0.0;
    for (std::size_t k = 0; k < per_packing.size(); ++k) {
      const SimulatedCondition& s = per_packing[k][c];
      mean.result.porosity_consolidated += s.result.porosity_consolidated / n;
      particles += static_cast<double>(s.result.particles) / n;
      if (k == 0) continue;
      if (s.result.time_step_over_limit > mean.result.time_step_over_limit) {  // nearest its limit
        mean.result.time_step = s.result.time_step;
        mean.result.time_step_limit = s.result.time_step_limit;
        mean.result.time_step_over_limit = s.result.time_step_over_limit;
      }
      mean.bonds.bonds_installed += s.bonds.bonds_installed;
      mean.bonds.broken_tensile += s.bonds.broken_tensile;
      mean.bonds.broken_shear += s.bonds.broken_shear;
      mean.bonds.max_bond_tension_N =
          std::max(mean.bonds.max_bond_tension_N, s.bonds.max_bond_tension_N);
      mean.bonds.max_bond_shear_N = std::max(mean.bonds.max_bond_shear_N, s.bonds.max_bond_shear_N);
      mean.bonds.max_normal_force_N =
          std::max(mean.bonds.max_normal_force_N, s.bonds.max_normal_force_N);
      mean.bonds.max_shear_force_N =
          std::max(mean.bonds.max_shear_force_N, s.bonds.max_shear_force_N);
      mean.result.bonds_installed += s.result.bonds_installed;
      mean.result.shear_steps += s.result.shear_steps;
      mean.result.generation_steps += s.result.generation_steps;
      mean.result.consolidation_steps += s.result.consolidation_steps;
      mean.result.preparation_attempts.insert(mean.result.preparation_attempts.end(),
                                              s.result.preparation_attempts.begin(),
                                              s.result.preparation_attempts.end());
      mean.result.wall_time_s += s.result.wall_time_s;
      mean.result.preparation_wall_time_s += s.result.preparation_wall_time_s;
      mean.result.consolidation_wall_time_s += s.result.consolidation_wall_time_s;
      mean.result.shear_wall_time_s += s.result.shear_wall_time_s;
    }
    mean.result.particles = static_cast<decltype(mean.result.particles)>(std::lround(particles));
    mean.preparations = preparations;
  }
  return out;
}

DemSimulator::DemSimulator(const CalibrationJob& job, DemSimulatorOptions options)
    : job_(&job), options_(std::move(options)) {}

namespace {

// The contacts a condition's reference packing is prepared with: the approach stiffness, and
// the largest preparation friction as the consolidation friction, so that its porosity is the
// preparation model's (kernel::PreparationPorosityModel) at its own friction.
kernel::LinearContactParams ApproachContacts(const kernel::SampleOptions& sample) {
  kernel::LinearContactParams c;
  c.normal_stiffness = sample.approach_normal_stiffness;
  c.shear_stiffness = sample.approach_normal_stiffness / sample.approach_stiffness_ratio;
  c.friction = sample.max_generation_friction;
  return c;
}

std::string StartPath(const std::string& reference_path) { return reference_path + ".start"; }
// What the reference preparation learnt, kept beside the start: the model shift every
// candidate's search begins with, and the attempts it came from.
std::string ShiftPath(const std::string& reference_path) { return reference_path + ".shift.json"; }

}  // namespace

DemSimulator::StartOrFailure DemSimulator::PrepareStart(const std::string& name,
                                                        const std::string& path,
                                                        const kernel::TriaxialOptions& o,
                                                        int threads, const Logger& log) const {
  StartOrFailure entry;
  kernel::EngineOptions engine = o.engine;
  engine.threads = threads;
  const Clock::time_point start = Clock::now();
  const std::function<bool()> keep_going =
      options_.keep_going ? options_.keep_going : std::function<bool()>();
  long steps = 0;
  if (o.sample.method == kernel::PreparationMethod::kCompaction) {
    const kernel::PreparedSample made = kernel::MakeCompactionStart(
        o.sample, engine, o.wall_contact, o.confining_stress, o.servo, keep_going);
    entry.status = kernel::TriaxialStatusOf(made.status);
    if (made.status != kernel::PreparationStatus::kReady) {
      entry.message = "preparation: " + made.message;
      return entry;
    }
    steps += made.total_steps;
    entry.start.compaction_start = std::make_shared<const kernel::Packing>(made.packing);
  }
  const kernel::PreparedSample prepared =
      kernel::PrepareSample(o.sample, engine, ApproachContacts(o.sample), o.wall_contact,
                            o.confining_stress, o.servo, entry.start, keep_going);
  steps += prepared.total_steps;
  // Only the shift is wanted: an attempt that missed the target (or a target these contacts
  // cannot reach, where a candidate's may) measures it as well as one that met it.
  if (prepared.attempts.empty()) {
    entry.status = kernel::TriaxialStatusOf(prepared.status);
    if (entry.status == kernel::TriaxialStatus::kCompleted) {
      entry.status = kernel::TriaxialStatus::kUnreachablePorosity;
    }
    entry.message = "preparation: " + prepared.message;
    return entry;
  }
  const kernel::PreparationAttempt* closest = &prepared.attempts.front();
  json attempts = json::array();
  for (const kernel::PreparationAttempt& a : prepared.attempts) {
    if (std::fabs(a.porosity - o.sample.porosity) <
        std::fabs(closest->porosity - o.sample.porosity))
      closest = &a;
    attempts.push_back({{"friction", a.friction}, {"porosity_consolidated", a.porosity}});
  }
  const double mean_diameter = o.sample.radius_min + o.sample.radius_max;
  entry.start.porosity_shift =
      closest->porosity -
      kernel::PreparationPorosityModel(o.sample.method, closest->friction, o.confining_stress,
                                       o.sample.approach_normal_stiffness, mean_diameter);
  // The start first: a shift file on disk says both are there.
  if (entry.start.compaction_start) {
    kernel::SavePacking(StartPath(path), *entry.start.compaction_start);
  }
  WriteFilesAtomically(
      {{ShiftPath(path),
        json{{"porosity_shift", entry.start.porosity_shift},
             {"approach_kn_N_per_m", o.sample.approach_normal_stiffness},
             {"attempts", attempts},
             {"status",
              prepared.status == kernel::PreparationStatus::kReady ? "ready" : prepared.message}}
                .dump(1) +
            "\n"}});
  entry.status = kernel::TriaxialStatus::kCompleted;
  if (log) {
    const std::size_t spheres = entry.start.compaction_start
                                    ? entry.start.compaction_start->radii.size()
                                    : prepared.packing.radii.size();
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.1f s", SecondsSince(start));
    log("start " + name + ": " + std::to_string(spheres) +
        " spheres; at the approach contacts preparation friction " +
        ProgressValue(closest->friction) + " gave porosity " + ProgressValue(closest->porosity) +
        " (target " + ProgressValue(o.sample.porosity) + "), model shift " +
        ProgressValue(entry.start.porosity_shift) + "; " + std::to_string(steps) + " steps, " +
        seconds);
  }
  return entry;
}

void DemSimulator::PrepareMissingStarts(const std::vector<kernel::TriaxialOptions>& conditions) {
  std::vector<std::string> names, paths;
  std::vector<const kernel::TriaxialOptions*> options;
  for (std::size_t c = 0; c < conditions.size(); ++c) {
    const std::string name = PackingKey(*job_, conditions[c], c);
    const fs::path path = fs::path(options_.packing_folder) / name;
    // Conditions differing only in drainage share a start: prepare it once.
    if (starts_.count(name) != 0 || fs::exists(ShiftPath(path.string())) ||
        std::find(names.begin(), names.end(), name) != names.end()) {
      continue;
    }
    names.push_back(name);
    paths.push_back(path.string());
    options.push_back(&conditions[c]);
  }
  if (names.empty()) return;
  CreateFolder(options_.packing_folder);
  // The cores a candidate's batch would use, shared among the preparations at hand.
  const BatchSplit batch = ResolveBatchSplit(options_.batch, job_->conditions.size());
  const int workers = std::min<int>(batch.workers, static_cast<int>(names.size()));
  const int threads = std::max(1, batch.workers * batch.threads_per_run / workers);
  std::mutex log_lock;
  Logger log;
  if (options_.log) {
    log = [&](const std::string& line) {
      std::lock_guard<std::mutex> guard(log_lock);
      options_.log(line);
    };
  }
  std::vector<StartOrFailure> prepared(names.size());
  ForEachConcurrently(names.size(), workers, [&](std::size_t k) {
    prepared[k] = PrepareStart(names[k], paths[k], *options[k], threads, log);
  });
  for (std::size_t k = 0; k < names.size(); ++k) {
    // A stop is not a property of the start: it is prepared again on resume.
    if (prepared[k].status != kernel::TriaxialStatus::kStopped) starts_[names[k]] = prepared[k];
  }
}

DemSimulator::StartOrFailure DemSimulator::StartFor(std::size_t condition,
                                                    const kernel::TriaxialOptions& o) {
  const std::string name = PackingKey(*job_, o, condition);
  const auto found = starts_.find(name);
  if (found != starts_.end()) return found->second;
  StartOrFailure entry;
  const fs::path path = fs::path(options_.packing_folder) / name;
  if (!fs::exists(ShiftPath(path.string()))) {
    // Not prepared: the preparation was stopped.
    entry.status = kernel::TriaxialStatus::kStopped;
    entry.message = "preparation: stopped";
    return entry;
  }
  // Always the files' copies, so a fresh and a resumed job shear the very same bits.
  if (o.sample.method == kernel::PreparationMethod::kCompaction) {
    entry.start.compaction_start =
        std::make_shared<const kernel::Packing>(kernel::LoadPacking(StartPath(path.string())));
  }
  std::ifstream shift_in(ShiftPath(path.string()));
  entry.start.porosity_shift = json::parse(shift_in).at("porosity_shift").get<double>();
  starts_[name] = entry;
  return entry;
}

std::vector<SimulatedCondition> DemSimulator::operator()(const std::vector<double>& values,
                                                         double bond_shear_over_tensile,
                                                         std::uint64_t seed) {
  const CalibrationJob& job = *job_;
  const std::size_t count = job.conditions.size();
  std::vector<SimulatedCondition> out(count);
  std::vector<kernel::TriaxialOptions> conditions;
  for (std::size_t c = 0; c < count; ++c) {
    conditions.push_back(ConditionOptions(job, c, values, bond_shear_over_tensile, seed));
  }
  PrepareMissingStarts(conditions);
  std::vector<kernel::TriaxialOptions> runs;
  std::vector<std::size_t> run_condition;
  // Per run: the searched packing it starts from (null: it searches its own).
  std::vector<std::optional<SearchedPacking>> parents;
  long reprepared_steps = 0;
  for (std::size_t c = 0; c < count; ++c) {
    kernel::TriaxialOptions o = conditions[c];
    const StartOrFailure start = StartFor(c, o);
    if (start.status != kernel::TriaxialStatus::kCompleted) {
      out[c].result.status = start.status;
      out[c].result.message = start.message;
      continue;
    }
    // Without a near searched packing the run searches its own with this candidate's contacts
    // from the shared start, beginning where the nearest earlier search ended; with one, it
    // consolidates that packing with this candidate's contacts. Either way it refuses a
    // consolidated porosity outside the tolerance (kernel::RunTriaxialTest).
    o.preparation_start = start.start;
    if (const PackingPreparation* s = NearestLearnt(c, seed, o.contact.linear, true)) {
      o.preparation_start.earlier = s->preparation;
    }
    std::optional<SearchedPacking> parent;
    const PackingPreparation* nearest = NearestLearnt(c, seed, o.contact.linear, false);
    if (o.sample.auto_generation_friction && nearest != nullptr &&
        WithinReconsolidationReach(nearest->preparation.contact, o.contact.linear)) {
      parent = SearchedPackingOf(c, seed, o, nearest->preparation, &reprepared_steps);
      o.packing = parent->packing;
    }
    for (int k = 0; k < kForceSamples; ++k) {
      o.snapshot_strains.push_back(o.axial_strain_end * k / (kForceSamples - 1));
    }
    BondActivity* activity = &out[c].bonds;  // out is never resized below
    o.on_snapshot = [activity](const kernel::FieldSnapshot& s) { AddSnapshot(s, activity); };
    runs.push_back(std::move(o));
    run_condition.push_back(c);
    parents.push_back(parent);
  }
  // Longest first, as long as the previous candidate's runs took: the next candidate's are
  // about as long, and a batch of unequal runs started in condition order left a core idle.
  // Each searched packing is kept (slot k of `searched`) for the candidates that follow.
  std::vector<std::shared_ptr<const kernel::Packing>> searched(runs.size());
  auto run_batch = [&](const std::vector<std::size_t>& which) {
    std::vector<kernel::TriaxialOptions> batch;
    std::vector<double> expected_seconds;
    for (const std::size_t k : which) {
      batch.push_back(runs[k]);
      std::shared_ptr<const kernel::Packing>* slot = &searched[k];
      batch.back().on_prepared = [slot](const kernel::Packing& p) {
        *slot = std::make_shared<const kernel::Packing>(p);
      };
      const std::size_t c = run_condition[k];
      expected_seconds.push_back(c < last_run_seconds_.size() ? last_run_seconds_[c] : 0.0);
    }
    return RunTriaxialBatch(batch, options_.batch, nullptr, options_.keep_going,
                            LongestFirst(expected_seconds));
  };
  std::vector<std::size_t> all(runs.size());
  for (std::size_t k = 0; k < runs.size(); ++k) all[k] = k;
  std::vector<kernel::TriaxialResult> results = run_batch(all);
  // A packing consolidated with contacts other than its own settles to another porosity (softer
  // contacts, less friction: denser). Out of tolerance, the run searches its own packing after
  // all; the consolidation it tried counts in its preparation's cost.
  std::vector<std::size_t> again;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    if (parents[k] && results[k].status == kernel::TriaxialStatus::kUnreachablePorosity) {
      again.push_back(k);
      runs[k].packing = nullptr;
    }
  }
  if (!again.empty()) {
    const std::vector<kernel::TriaxialResult> searched_again = run_batch(again);
    for (std::size_t i = 0; i < again.size(); ++i) {
      const kernel::TriaxialResult& tried = results[again[i]];
      kernel::TriaxialResult r = searched_again[i];
      r.generation_steps += tried.consolidation_steps;
      r.preparation_wall_time_s += tried.wall_time_s;
      r.wall_time_s += tried.wall_time_s;
      results[again[i]] = std::move(r);
      parents[again[i]].reset();
    }
  }
  last_run_seconds_.resize(count, 0.0);
  for (std::size_t k = 0; k < results.size(); ++k) {
    const std::size_t c = run_condition[k];
    kernel::TriaxialResult& r = results[k];
    if (k == 0) r.generation_steps += reprepared_steps;  // the cost of remaking kept packings
    last_run_seconds_[c] = r.wall_time_s;
    SimulatedCondition& sim = out[c];
    sim.bonds.condition = job.conditions[c].name;
    sim.bonds.bonds_installed = r.bonds_installed;
    const bool held =
        r.porosity_tolerance > 0.0 &&
        std::fabs(r.porosity_consolidated - r.porosity_target) <= r.porosity_tolerance;
    const kernel::LinearContactParams& contact = runs[k].contact.linear;
    if (parents[k] && held) {
      sim.preparations.push_back({seed, contact, parents[k]->preparation, /*searched=*/false});
    } else if (held && searched[k]) {
      const kernel::EarlierPreparation e{contact, r.generation_friction, r.porosity_consolidated};
      sim.preparations.push_back({seed, contact, e, /*searched=*/true});
      KeepSearchedPacking(c, seed, e, searched[k]);
    }
    if (!r.curve.empty()) {
      sim.bonds.broken_tensile = r.curve.back().bonds_broken_tensile;
      sim.bonds.broken_shear = r.curve.back().bonds_broken_shear;
    }
    sim.result = std::move(r);
  }
  return out;
}

namespace {

// How far apart two contact parameters lie for the choice of an earlier packing: |ln(a / b)|,
// with values below 1e-3 taken as 1e-3 (a friction of 0 is as near 0.001 as it matters).
double ContactLogDistance(double a, double b) {
  return std::fabs(std::log(std::max(a, 1e-3) / std::max(b, 1e-3)));
}

// Per contact parameter a calibration varies, |ln ratio| between two contact sets: the normal
// and shear stiffness coefficients (kn and ks; Hertz-Mindlin's 4/3 E* and 8 G*), the sliding
// and the rolling friction.
std::array<double, 4> ContactLogDistances(const kernel::LinearContactParams& a,
                                          const kernel::LinearContactParams& b) {
  const kernel::StiffnessCoefficients ka = a.Coefficients(), kb = b.Coefficients();
  return {ContactLogDistance(ka.normal, kb.normal), ContactLogDistance(ka.shear, kb.shear),
          ContactLogDistance(a.friction, b.friction),
          ContactLogDistance(a.rolling_friction, b.rolling_friction)};
}

}  // namespace

bool WithinReconsolidationReach(const kernel::LinearContactParams& searched,
                                const kernel::LinearContactParams& candidate) {
  for (const double d : ContactLogDistances(searched, candidate)) {
    if (d > kReconsolidationReach) return false;
  }
  return true;
}

namespace {

// One contact set's keys of a preparation record, each name after `prefix`: kn, ks and
// friction, and each of the law's other parameters that differs from `law`'s (what ReadContact
// takes for a key left out).
void WriteContact(const std::string& prefix, const kernel::LinearContactParams& contact,
                  const kernel::LinearContactParams& law, json* record) {
  (*record)[prefix + "kn_N_per_m"] = contact.normal_stiffness;
  (*record)[prefix + "ks_N_per_m"] = contact.shear_stiffness;
  (*record)[prefix + "friction"] = contact.friction;
  if (contact.rolling_friction != law.rolling_friction) {
    (*record)[prefix + "rolling_friction"] = contact.rolling_friction;
  }
  if (contact.shear_modulus != law.shear_modulus) {
    (*record)[prefix + "shear_modulus_Pa"] = contact.shear_modulus;
  }
  if (contact.poisson_ratio != law.poisson_ratio) {
    (*record)[prefix + "poisson_ratio"] = contact.poisson_ratio;
  }
}

kernel::LinearContactParams ReadContact(const std::string& prefix, const json& record,
                                        const kernel::LinearContactParams& law) {
  kernel::LinearContactParams contact = law;
  contact.normal_stiffness = record.at(prefix + "kn_N_per_m").get<double>();
  contact.shear_stiffness = record.at(prefix + "ks_N_per_m").get<double>();
  contact.friction = record.at(prefix + "friction").get<double>();
  contact.rolling_friction = record.value(prefix + "rolling_friction", law.rolling_friction);
  contact.shear_modulus = record.value(prefix + "shear_modulus_Pa", law.shear_modulus);
  contact.poisson_ratio = record.value(prefix + "poisson_ratio", law.poisson_ratio);
  return contact;
}

}  // namespace

json PreparationRecord(const PackingPreparation& p, const kernel::LinearContactParams& law) {
  json record = {{"packing_seed", p.packing_seed},
                 {"searched", p.searched},
                 {"generation_friction", p.preparation.friction},
                 {"porosity_consolidated", p.preparation.porosity}};
  WriteContact("run_", p.contact, law, &record);
  WriteContact("", p.preparation.contact, law, &record);
  return record;
}

PackingPreparation PreparationFromRecord(const json& record,
                                         const kernel::LinearContactParams& law) {
  PackingPreparation p;
  p.packing_seed = record.at("packing_seed").get<std::uint64_t>();
  p.searched = record.at("searched").get<bool>();
  p.contact = ReadContact("run_", record, law);
  p.preparation.contact = ReadContact("", record, law);
  p.preparation.friction = record.at("generation_friction").get<double>();
  p.preparation.porosity = record.at("porosity_consolidated").get<double>();
  return p;
}

void DemSimulator::KeepSearchedPacking(std::size_t condition, std::uint64_t seed,
                                       const kernel::EarlierPreparation& preparation,
                                       std::shared_ptr<const kernel::Packing> packing) {
  std::deque<SearchedPacking>& kept = searched_packings_[{condition, seed}];
  kept.push_back({preparation, std::move(packing)});
  if (kept.size() > kKeptSearchedPackings) kept.pop_front();
}

const DemSimulator::SearchedPacking& DemSimulator::SearchedPackingOf(
    std::size_t condition, std::uint64_t seed, const kernel::TriaxialOptions& o,
    const kernel::EarlierPreparation& preparation, long* steps) {
  std::deque<SearchedPacking>& kept = searched_packings_[{condition, seed}];
  for (const SearchedPacking& k : kept) {
    if (kernel::SamePreparationContacts(k.preparation.contact, preparation.contact) &&
        k.preparation.friction == preparation.friction) {
      return k;
    }
  }
  // Not kept (a resumed job, or pushed out): made again, bit for bit, from the shared start
  // with the contacts and the friction its search ended with.
  kernel::SampleOptions sample = o.sample;
  sample.auto_generation_friction = false;
  sample.generation_friction = preparation.friction;
  kernel::PreparationStart start = o.preparation_start;
  start.earlier.reset();
  const kernel::PreparedSample made = kernel::PrepareSample(
      sample, o.engine, preparation.contact, o.wall_contact, o.confining_stress, o.servo, start,
      options_.keep_going ? options_.keep_going : std::function<bool()>());
  *steps += made.total_steps;
  KeepSearchedPacking(condition, seed, preparation,
                      std::make_shared<const kernel::Packing>(made.packing));
  return kept.back();
}

void DemSimulator::Learn(const json& payload) {
  const json conditions = payload.value("conditions", json::array());
  for (const json& condition : conditions) {
    const std::string name = condition.value("name", "");
    std::size_t c = 0;
    while (c < job_->conditions.size() && job_->conditions[c].name != name) ++c;
    if (c == job_->conditions.size()) continue;
    for (const json& k : condition.value("preparations", json::array())) {
      const PackingPreparation p = PreparationFromRecord(k, job_->simulation.base.contact.linear);
      learnt_[{c, p.packing_seed}].push_back(p);
    }
  }
}

const PackingPreparation* DemSimulator::NearestLearnt(std::size_t condition, std::uint64_t seed,
                                                      const kernel::LinearContactParams& contact,
                                                      bool searched_only) const {
  const auto found = learnt_.find({condition, seed});
  if (found == learnt_.end()) return nullptr;
  const PackingPreparation* nearest = nullptr;
  double nearest_distance = INFINITY;
  for (const PackingPreparation& p : found->second) {
    if (searched_only && !p.searched) continue;
    double distance = 0.0;
    for (const double d : ContactLogDistances(p.contact, contact)) distance += d * d;
    if (distance <= nearest_distance) {  // the latest of equals
      nearest_distance = distance;
      nearest = &p;
    }
  }
  return nearest;
}

ConditionSimulator AsConditionSimulator(DemSimulator* simulator) {
  return [simulator](const std::vector<double>& values, double ratio, std::uint64_t seed) {
    return (*simulator)(values, ratio, seed);
  };
}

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

std::string ProgressValue(double value) {
  char text[32];
  const double magnitude = std::fabs(value);
  if (value == 0.0 || !std::isfinite(value)) {
    std::snprintf(text, sizeof text, "%g", value);
  } else if (magnitude < 1e-3 || magnitude >= 1e7) {
    std::snprintf(text, sizeof text, "%.3e", value);
  } else {
    // Digits after the point for 4 significant ones; above 1000 the value rounded to them.
    const int exponent = static_cast<int>(std::floor(std::log10(magnitude)));
    if (exponent >= 3) {
      const double unit = std::pow(10.0, exponent - 3);
      std::snprintf(text, sizeof text, "%.0f", std::round(value / unit) * unit);
    } else {
      std::snprintf(text, sizeof text, "%.*f", 3 - exponent, value);
    }
  }
  return text;
}

std::string DurationText(double seconds) {
  char text[32];
  if (seconds < 120.0) {
    std::snprintf(text, sizeof text, "%.0f s", seconds);
  } else if (seconds < 7200.0) {
    std::snprintf(text, sizeof text, "%.0f min", seconds / 60.0);
  } else {
    std::snprintf(text, sizeof text, "%.1f h", seconds / 3600.0);
  }
  return text;
}

CalibrationResult RunCalibration(const CalibrationJob& job, const ConditionSimulator& simulate,
                                 const CalibrationOptions& options) {
  Calibration calibration(job, simulate, options);
  return calibration.Run();
}

}  // namespace triaxcal::calibrate
