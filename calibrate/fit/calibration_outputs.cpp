#include "calibrate/fit/calibration_outputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <system_error>

#include "calibrate/output/build_info.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// 10 significant digits, as run_outputs' CSVs; empty for NaN, "inf" for infinity.
std::string Cell(double value) {
  if (std::isnan(value)) return "";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char text[40];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

// A CSV text cell: quoted when it holds a comma, quote or newline.
std::string Text(const std::string& value) {
  if (value.find_first_of(",\"\n") == std::string::npos) return value;
  std::string out = "\"";
  for (const char c : value)
    out += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return out + "\"";
}

double Number(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number()) return kNaN;
  return it->get<double>();
}

ordered_json Nullable(double value) {
  return std::isfinite(value) ? ordered_json(value) : ordered_json();
}

ordered_json Nullable(const std::optional<double>& value) {
  return value ? Nullable(*value) : ordered_json();
}

const char* DrainageText(kernel::Drainage drainage) {
  return drainage == kernel::Drainage::kDrained ? "drained" : "undrained";
}

std::string Join(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) out += line;
  return out;
}

const JournalRecord* BestRecord(const CalibrationResult& result) {
  for (const JournalRecord& r : result.records) {
    if (r.index == result.best_record) return &r;
  }
  return nullptr;
}

std::string EvaluationsCsv(const CalibrationJob& job, const std::vector<JournalRecord>& records) {
  std::vector<std::string> lines = {
      "evaluation,phase,status,penalised_objective,wall_time_s,condition,condition_status,"
      "peak_deviator_kPa,axial_strain_at_peak_pct,modulus_MPa,deviator_rmse_kPa,deviator_nrmse,"
      "peak_error_pct,modulus_error_pct,second_rmse,second_nrmse,condition_objective,"
      "particles,bonds_installed,bonds_broken_tensile,bonds_broken_shear,max_normal_force_N,"
      "max_shear_force_N,max_bond_tension_N,max_bond_shear_N,condition_wall_time_s,failure\n"};
  (void)job;
  for (const JournalRecord& r : records) {
    const json& conditions = r.payload.value("conditions", json::array());
    for (const json& c : conditions) {
      std::string line =
          std::to_string(r.index) + "," + r.payload.value("phase", "") + "," + r.status + "," +
          Cell(r.value) + "," + Cell(r.wall_time_s) + "," + Text(c.value("name", "")) + "," +
          c.value("status", "") + "," + Cell(Number(c, "peak_kPa")) + "," +
          Cell(Number(c, "strain_at_peak_pct")) + "," + Cell(Number(c, "modulus_MPa")) + "," +
          Cell(Number(c, "deviator_rmse_kPa")) + "," + Cell(Number(c, "deviator_nrmse")) + "," +
          Cell(100.0 * Number(c, "peak_relative_error")) + "," +
          Cell(100.0 * Number(c, "modulus_relative_error")) + "," + Cell(Number(c, "second_rmse")) +
          "," + Cell(Number(c, "second_nrmse")) + "," + Cell(Number(c, "objective")) + "," +
          Cell(Number(c, "particles")) + "," + Cell(Number(c, "bonds_installed")) + "," +
          Cell(Number(c, "bonds_broken_tensile")) + "," + Cell(Number(c, "bonds_broken_shear")) +
          "," + Cell(Number(c, "max_normal_force_N")) + "," + Cell(Number(c, "max_shear_force_N")) +
          "," + Cell(Number(c, "max_bond_tension_N")) + "," + Cell(Number(c, "max_bond_shear_N")) +
          "," + Cell(Number(c, "wall_time_s")) + ",";
      const std::string failure = c.value("fit_ok", false) ? "" : c.value("failure", "");
      lines.push_back(line + Text(failure) + "\n");
    }
  }
  return Join(lines);
}

std::string RelativePath(const std::string& path, const std::string& out_dir) {
  std::error_code error;
  const fs::path absolute = fs::weakly_canonical(fs::absolute(path), error);
  const fs::path base = fs::weakly_canonical(fs::absolute(out_dir), error);
  if (error) return path;
  const fs::path relative = absolute.lexically_relative(base);
  return relative.empty() ? absolute.string() : relative.string();
}

std::string ConditionsCsv(const CalibrationJob& job, const CalibrationResult& result,
                          const std::string& out_dir) {
  std::string out =
      "condition,lab_metadata,confining_kPa,drainage,density,porosity,reference,"
      "axial_strain_end_pct\n";
  const std::vector<double> values = result.best_values.empty()
                                         ? job.parameters.Values(job.parameters.StartPoint())
                                         : result.best_values;
  for (std::size_t c = 0; c < job.conditions.size(); ++c) {
    const ConditionSpec& condition = job.conditions[c];
    const std::string metadata = c < result.reference_metadata_paths.size()
                                     ? RelativePath(result.reference_metadata_paths[c], out_dir)
                                     : "";
    out += Text(condition.name) + "," + Text(metadata) + "," +
           Cell(condition.confining_stress / 1000.0) + "," + DrainageText(condition.drainage) +
           "," + Text(job.densities[condition.density].name) + "," +
           Cell(ConditionPorosity(job, c, values)) + "," +
           (job.reference == ReferenceKind::kLab ? "lab" : "synthetic") + "," +
           Cell(condition.axial_strain_end * 100.0) + "\n";
  }
  return out;
}

std::string FitTableCsv(const CalibrationJob& job, const CalibrationResult& result) {
  std::string out =
      "condition,reference,drainage,confining_kPa,status,porosity_target,porosity_consolidated,"
      "ref_peak_deviator_kPa,"
      "sim_peak_deviator_kPa,peak_error_pct,ref_axial_strain_at_peak_pct,"
      "sim_axial_strain_at_peak_pct,modulus,ref_modulus_MPa,sim_modulus_MPa,modulus_error_pct,"
      "deviator_rmse_kPa,deviator_nrmse,volumetric_strain_rmse_pct,pore_pressure_rmse_kPa,"
      "condition_objective,objective_share_pct,failure\n";
  const JournalRecord* best = BestRecord(result);
  double total = 0.0;
  if (best != nullptr) {
    for (const json& c : best->payload["conditions"]) {
      const double f = Number(c, "objective");
      if (std::isfinite(f)) total += f;
    }
  }
  for (std::size_t c = 0; c < job.conditions.size(); ++c) {
    const ConditionSpec& condition = job.conditions[c];
    const ReferenceCurve& ref = result.references[c];
    json sim = json::object();
    if (best != nullptr && c < best->payload["conditions"].size()) {
      sim = best->payload["conditions"][c];
    }
    const bool drained = condition.drainage == kernel::Drainage::kDrained;
    const double second_rmse = Number(sim, "second_rmse");
    const double objective = Number(sim, "objective");
    out += Text(condition.name) + "," +
           (job.reference == ReferenceKind::kLab ? "lab" : "synthetic") + "," +
           DrainageText(condition.drainage) + "," + Cell(condition.confining_stress / 1000.0) +
           "," + sim.value("status", "not_run") + "," + Cell(Number(sim, "porosity_target")) + "," +
           Cell(Number(sim, "porosity_consolidated")) + "," + Cell(ref.peak_kPa) + "," +
           Cell(Number(sim, "peak_kPa")) + "," + Cell(100.0 * Number(sim, "peak_relative_error")) +
           "," + Cell(ref.strain_at_peak_pct) + "," + Cell(Number(sim, "strain_at_peak_pct")) +
           "," + ModulusKindName(job.objective.modulus) + "," + Cell(ref.modulus_MPa) + "," +
           Cell(Number(sim, "modulus_MPa")) + "," +
           Cell(100.0 * Number(sim, "modulus_relative_error")) + "," +
           Cell(Number(sim, "deviator_rmse_kPa")) + "," + Cell(Number(sim, "deviator_nrmse")) +
           "," + Cell(drained ? second_rmse : kNaN) + "," + Cell(drained ? kNaN : second_rmse) +
           "," + Cell(objective) + "," + Cell(total > 0.0 ? 100.0 * objective / total : kNaN) +
           "," + Text(sim.value("fit_ok", false) ? "" : sim.value("failure", "")) + "\n";
  }
  return out;
}

std::string ComparisonCsv(const ConditionSpec& condition, const ReferenceCurve& ref,
                          const FitCurve& fit) {
  const bool drained = condition.drainage == kernel::Drainage::kDrained;
  const std::string second = drained ? "volumetric_strain_pct" : "excess_pore_pressure_kPa";
  std::string out =
      "axial_strain_pct,ref_deviator_kPa,sim_deviator_kPa,ref_" + second + ",sim_" + second + "\n";
  for (std::size_t i = 0; i < ref.grid_pct.size(); ++i) {
    auto at = [i](const std::vector<double>& v) { return i < v.size() ? v[i] : kNaN; };
    out += Cell(ref.grid_pct[i]) + "," + Cell(at(ref.deviator_kPa)) + "," +
           Cell(at(fit.deviator_kPa)) + "," + Cell(at(ref.second)) + "," + Cell(at(fit.second)) +
           "\n";
  }
  return out;
}

std::string Matrix(const std::vector<std::string>& rows, const std::vector<std::string>& columns,
                   const std::vector<std::vector<double>>& values, const std::string& corner) {
  std::string out = corner;
  for (const std::string& c : columns) out += "," + Text(c);
  out += "\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    out += Text(rows[i]);
    for (std::size_t j = 0; j < columns.size(); ++j) out += "," + Cell(values[i][j]);
    out += "\n";
  }
  return out;
}

ordered_json MatrixJson(const std::vector<std::vector<double>>& values) {
  ordered_json out = ordered_json::array();
  for (const auto& row : values) {
    ordered_json r = ordered_json::array();
    for (double v : row) r.push_back(Nullable(v));
    out.push_back(r);
  }
  return out;
}

ordered_json IdentifiabilityJson(const CalibrationResult& result) {
  const IdentifiabilityResult& id = *result.identifiability;
  ordered_json parameters = ordered_json::array();
  std::vector<std::string> names;
  for (const ParameterIdentifiability& p : id.parameters) {
    names.push_back(p.name);
    ordered_json flags = ordered_json::array();
    for (std::size_t k = 0; k < p.flags.size(); ++k) {
      flags.push_back({{"flag", p.flags[k]}, {"reason", p.reasons[k]}});
    }
    parameters.push_back(
        {{"name", p.name},
         {"value", p.value},
         {"identifiable", p.identifiable},
         {"standard_error", Nullable(p.standard_error)},
         {"relative_standard_error", Nullable(p.relative_standard_error)},
         {"scatter_standard_error", Nullable(p.scatter_standard_error)},
         {"relative_scatter_standard_error", Nullable(p.relative_scatter_standard_error)},
         {"scatter_standard_error_upper90", Nullable(p.scatter_standard_error_upper90)},
         {"scatter_shifts", p.scatter_shifts},
         {"sensitivity_norm", p.sensitivity_norm},
         {"largest_output_sensitivity", p.largest_output_sensitivity},
         {"most_sensitive_output", p.most_sensitive_output},
         {"flags", flags}});
  }
  return ordered_json{
      {"format", "triaxcal-identifiability/1"},
      {"parameters", parameters},
      {"parameter_names", names},
      {"parameter_correlation", MatrixJson(id.parameter_correlation)},
      {"sensitivity_correlation", MatrixJson(id.sensitivity_correlation)},
      {"residual_variance", id.residual_variance},
      {"residuals", id.residuals},
      {"condition_number", Nullable(id.condition_number)},
      {"scatter_averaging",
       {{"calibration_packings", id.calibration_packings},
        {"reference_samples", id.reference_samples},
        {"factor", id.scatter_averaging_factor}}},
      {"note", id.note},
      {"definitions",
       {{"sensitivity",
         "normalised finite-difference sensitivity S = (dy / dtheta) theta / |y_ref|: the relative "
         "change of output y (as a fraction of the reference's value) per relative change of the "
         "parameter (sensitivity.csv)"},
        {"standard_error",
         "Gauss-Newton: sqrt of the diagonal of sigma^2 (J^T J)^-1, J the Jacobian of the "
         "normalised residuals in theta / theta*, sigma^2 = sum r^2 / (m - p); local and "
         "optimistic "
         "(residuals along a curve are correlated)"},
        {"scatter_standard_error",
         "sample scatter: the optimum simulated with other packing seeds shifts the residuals by "
         "dr_k; the fit would move by -(J^T J)^-1 J^T dr_k (linearised); the RMS of those shifts "
         "over the seeds (scatter_shifts, physical units), times sqrt((1/Nr + 1/Nc) / (1 + 1/Nc)) "
         "for curves averaged over Nc packings (objective.packing_seeds) against references of Nr "
         "samples (a twin's synthetic_reference seeds; 1 for lab data): 1 unless Nr > 1. "
         "Linearised at the optimum, so it can understate a parameter whose valley flattens "
         "beyond the finite differences (the paper-size breaking-bond twin's kn/ks lay 9 of "
         "these from its truth; experiments/README.md)"},
        {"scatter_standard_error_upper90",
         "one-sided 90 % upper confidence bound on the scatter standard error given the number of "
         "seeds: RMS sqrt(k / chi2_k(0.10)) for k seeds (3.1 x the RMS for 2 seeds)"},
        {"parameter_correlation", "Cov_jk / sqrt(Cov_jj Cov_kk) of that covariance"},
        {"sensitivity_correlation", "cosine similarity of the columns of J"},
        {"flags",
         "insensitive, trade_off, uncertain, singular, unavailable, bond_never_breaks, "
         "at_bound, not_at_minimum (calibrate/fit/identifiability.h, "
         "calibrate/fit/calibration.cpp)"}}}};
}

}  // namespace

std::string HistoryCsv(const CalibrationJob& job, const std::vector<JournalRecord>& records) {
  std::string out = "evaluation,objective,best_objective";
  std::vector<std::string> names;
  for (std::size_t i : job.parameters.free()) {
    names.push_back(job.parameters.parameters()[i].name);
    out += "," + names.back();
  }
  out += ",phase,status\n";
  double best = std::numeric_limits<double>::infinity();
  for (const JournalRecord& r : records) {
    const double objective = r.status == "ok" ? r.value : std::numeric_limits<double>::infinity();
    // The best of the search: finite-difference and scatter points are other questions.
    if (r.payload.value("phase", "") == "optimisation") best = std::min(best, objective);
    out += std::to_string(r.index) + "," + Cell(objective) + "," + Cell(best);
    const json& parameters = r.payload.value("parameters", json::object());
    for (const std::string& name : names) out += "," + Cell(Number(parameters, name.c_str()));
    out += "," + r.payload.value("phase", "") + "," + r.status + "\n";
  }
  return out;
}

ordered_json CalibrationSummaryJson(const CalibrationJob& job, const CalibrationResult& result,
                                    bool complete) {
  int optimisation = 0, identifiability = 0, truth = 0, failed = 0;
  double evaluation_time = 0.0;  // over every resume: what the whole calibration cost
  // Where the runs' steps and time went, summed over every journaled run: preparation (the
  // density search from the shared start), consolidation with the model's contacts, shearing.
  long preparation_steps = 0, consolidation_steps = 0, shear_steps = 0, attempts = 0, runs = 0;
  // Runs an evaluation took from an earlier one instead of running them (kRepeatsRunsOfKey).
  long runs_repeated = 0;
  // Packings held to their porosity: searched, or consolidated from a near candidate's.
  long searched = 0, reconsolidated = 0;
  double preparation_s = 0.0, consolidation_s = 0.0, shear_s = 0.0;
  for (const JournalRecord& r : result.records) {
    evaluation_time += r.wall_time_s;
    const json& conditions = r.payload.value("conditions", json::array());
    const bool repeated = r.payload.contains(kRepeatsRunsOfKey);
    if (repeated) runs_repeated += static_cast<long>(conditions.size());
    static const json kNone = json::array();
    for (const json& c : repeated ? kNone : conditions) {
      ++runs;
      preparation_steps += c.value("preparation_steps", 0L);
      consolidation_steps += c.value("consolidation_steps", 0L);
      shear_steps += c.value("shear_steps", 0L);
      attempts += c.value("preparation_attempts", 0L);
      for (const json& k : c.value("preparations", json::array())) {
        (k.value("searched", true) ? searched : reconsolidated) += 1;
      }
      preparation_s += c.value("preparation_wall_time_s", 0.0);
      consolidation_s += c.value("consolidation_wall_time_s", 0.0);
      shear_s += c.value("shear_wall_time_s", 0.0);
    }
    const std::string phase = r.payload.value("phase", "");
    // identifiability: the finite differences and the scatter packings.
    (phase == "optimisation" ? optimisation : phase == "truth" ? truth : identifiability) += 1;
    failed += r.status == "ok" ? 0 : 1;
  }
  ordered_json parameters = ordered_json::object();
  const std::vector<ParameterSpec>& specs = job.parameters.parameters();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const ParameterSpec& s = specs[i];
    ordered_json p = {{"value", result.best_values.empty() ? s.value : result.best_values[i]},
                      {"fixed", s.fixed}};
    if (!s.fixed) {
      p["initial"] = s.value;
      p["lower"] = s.lower;
      p["upper"] = s.upper;
      p["log"] = s.log_scale;
      if (result.identifiability) {
        for (const ParameterIdentifiability& id : result.identifiability->parameters) {
          if (id.name != s.name) continue;
          p["standard_error"] = Nullable(id.standard_error);
          p["relative_standard_error"] = Nullable(id.relative_standard_error);
          p["scatter_standard_error"] = Nullable(id.scatter_standard_error);
          p["relative_scatter_standard_error"] = Nullable(id.relative_scatter_standard_error);
          p["scatter_standard_error_upper90"] = Nullable(id.scatter_standard_error_upper90);
          p["identifiable"] = id.identifiable;
          p["flags"] = id.flags;
          p["reasons"] = id.reasons;
        }
      }
    }
    if (job.reference == ReferenceKind::kSynthetic && !result.best_values.empty() && !s.fixed) {
      const double truth = job.synthetic.values[i];
      p["synthetic_true_value"] = truth;
      p["recovery_error_pct"] =
          truth != 0.0 ? Nullable(100.0 * (result.best_values[i] - truth) / truth) : ordered_json();
      // The distance from the truth in the report's standard errors (StandardErrorsFrom).
      p["truth_distance_standard_errors"] = ordered_json();
      if (result.identifiability) {
        for (const ParameterIdentifiability& id : result.identifiability->parameters) {
          if (id.name != s.name) continue;
          if (const std::optional<double> z = StandardErrorsFrom(id, truth)) {
            p["truth_distance_standard_errors"] = *z;
          }
        }
      }
    }
    parameters[s.name] = p;
  }
  parameters["bond_shear_over_tensile"] = {{"value", job.bond_shear_over_tensile}, {"fixed", true}};
  ordered_json phases = ordered_json::array();
  for (const OptimizerPhaseSummary& phase : result.optimizer.phases) {
    phases.push_back({{"algorithm", OptimizerAlgorithmName(phase.algorithm)},
                      {"status", OptimizerStatusName(phase.status)},
                      {"evaluations", phase.evaluations},
                      {"best_value", Nullable(phase.best_value)},
                      {"message", phase.message}});
  }
  ordered_json out = {{"format", kCalibrationSummaryFormat},
                      {kBuildInfoKey, BuildInfoJson()},
                      {"complete", complete},
                      {"status", OptimizerStatusName(result.optimizer.status)},
                      {"message", result.optimizer.message},
                      {"reference", job.reference == ReferenceKind::kLab ? "lab" : "synthetic"},
                      {"fingerprint", job.fingerprint},
                      {"best_evaluation", result.best_record},
                      {"best_objective", Nullable(result.best_objective)},
                      {"parameters", parameters},
                      {"evaluations",
                       {{"journaled", result.records.size()},
                        {"optimisation", optimisation},
                        {"identifiability", identifiability},
                        {"truth", truth},
                        {"failed", failed},
                        {"computed_this_run", result.computed_evaluations},
                        {"replayed_from_journal", result.replayed_evaluations},
                        {"optimiser_calls", result.optimizer.evaluations}}},
                      {"optimizer_phases", phases},
                      {"wall_time_s", result.wall_time_s},
                      {"evaluations_wall_time_s", evaluation_time},
                      {"run_cost",
                       {{"runs", runs},
                        {"runs_repeated", runs_repeated},
                        {"preparation_attempts", attempts},
                        {"packings_searched", searched},
                        {"packings_reconsolidated", reconsolidated},
                        {"preparation_steps", preparation_steps},
                        {"consolidation_steps", consolidation_steps},
                        {"shear_steps", shear_steps},
                        {"preparation_wall_time_s", preparation_s},
                        {"consolidation_wall_time_s", consolidation_s},
                        {"shear_wall_time_s", shear_s}}},
                      {"notes", result.notes}};
  if (result.truth_record >= 0) {
    out["synthetic_truth"] = {
        {"evaluation", result.truth_record},
        {"objective",
         result.truth_objective ? ordered_json(*result.truth_objective) : ordered_json()},
        {"fit_objective", Nullable(result.best_objective)},
        {"fit_is_better", result.truth_objective
                              ? ordered_json(result.best_objective <= *result.truth_objective)
                              : ordered_json()}};
  }
  if (job.reference == ReferenceKind::kSynthetic) {
    out["synthetic_note"] =
        "SYNTHETIC twin experiment: the reference curves were simulated by triaxcal at "
        "synthetic_true_value with packing " +
        SeedsDescription(job.synthetic) + "; no laboratory data is involved";
  }
  return out;
}

void WriteCalibrationOutputs(const CalibrationJob& job, const CalibrationResult& result,
                             const std::string& out_dir, bool complete) {
  const fs::path out(out_dir);
  std::vector<OutputFile> files = {
      {(out / "history.csv").string(), HistoryCsv(job, result.records)},
      {(out / "evaluations.csv").string(), EvaluationsCsv(job, result.records)},
      {(out / "conditions.csv").string(), ConditionsCsv(job, result, out_dir)},
      {(out / "calibration.json").string(),
       CalibrationSummaryJson(job, result, complete).dump(2) + "\n"}};
  if (complete && !result.references.empty()) {
    files.push_back({(out / "fit_table.csv").string(), FitTableCsv(job, result)});
    for (std::size_t c = 0; c < job.conditions.size() && c < result.best_curves.size(); ++c) {
      const fs::path folder = out / "fit" / job.conditions[c].name;
      std::error_code error;
      fs::create_directories(folder, error);
      if (error)
        throw std::runtime_error("cannot create " + folder.string() + ": " + error.message());
      files.push_back({(folder / "curve.csv").string(), result.best_curves[c].curve_csv});
      files.push_back(
          {(folder / "summary.json").string(), result.best_curves[c].summary.dump(2) + "\n"});
      files.push_back(
          {(folder / "comparison.csv").string(),
           ComparisonCsv(job.conditions[c], result.references[c], result.best_curves[c])});
    }
    if (result.identifiability) {
      std::vector<std::string> names;
      for (const ParameterIdentifiability& p : result.identifiability->parameters) {
        names.push_back(p.name);
      }
      files.push_back(
          {(out / "identifiability.json").string(), IdentifiabilityJson(result).dump(2) + "\n"});
      files.push_back({(out / "sensitivity.csv").string(),
                       Matrix(result.outputs, names, result.output_sensitivity, "output")});
      files.push_back(
          {(out / "correlation.csv").string(),
           Matrix(names, names, result.identifiability->parameter_correlation, "parameter")});
    }
  }
  WriteFilesAtomically(files);
}

}  // namespace triaxcal::calibrate
