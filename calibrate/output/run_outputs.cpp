#include "calibrate/output/run_outputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "calibrate/output/build_info.h"
#include "kernel/core/error.h"
#include "kernel/measure/stability.h"

namespace triaxcal::calibrate {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

// --- Output unit conversions (the writers' side; config.cpp is the readers'). -----------------
double ToKilopascals(double pa) { return pa / 1000.0; }
double ToPercent(double fraction) { return fraction * 100.0; }

// A number as CSV and tables show it: 10 significant digits, enough for every measured quantity
// (the kernel's stresses are not better than ~1e-6 relative) and short to read.
std::string Cell(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

std::string Cell(const std::optional<double>& value) { return value ? Cell(*value) : ""; }

ordered_json Nullable(const std::optional<double>& value) {
  return value && std::isfinite(*value) ? ordered_json(*value) : ordered_json();
}

// A kernel quantity that stays 0 until its stage is reached (porosity, stress): null before.
ordered_json UnlessZero(double value) {
  return value != 0.0 && std::isfinite(value) ? ordered_json(value) : ordered_json();
}

Drainage LabDrainage(kernel::Drainage drainage) {
  return drainage == kernel::Drainage::kDrained ? Drainage::kDrained : Drainage::kUndrained;
}

const char* DrainageKey(kernel::Drainage drainage) { return DrainageName(LabDrainage(drainage)); }

// Largest finite value of `get` over the curve, or empty; notes a non-finite one.
template <typename Get>
std::optional<double> MaxOf(const std::vector<kernel::CurvePoint>& curve, Get get,
                            const std::string& what, std::vector<std::string>* notes) {
  std::optional<double> best;
  bool non_finite = false;
  for (const kernel::CurvePoint& c : curve) {
    const double v = get(c);
    if (!std::isfinite(v)) {
      non_finite = true;
      continue;
    }
    if (!best || v > *best) best = v;
  }
  if (non_finite) notes->push_back(what + ": non-finite rows ignored");
  return best;
}

// The definitions summary.json carries, so the file documents itself.
ordered_json SummaryDefinitions() {
  return ordered_json{
      {kBuildInfoKey,
       "the build that wrote the file: version, compiler, build_type, march_native (built with "
       "-march=native), sanitizers, simd_path (the kernel loops' path)"},
      {"axial_strain", "from the start of shearing, (H0 - H) / H0, %; compression positive"},
      {"peak_deviator_kPa",
       "largest deviator q = sigma_a' - sigma_r' of the curve (first row "
       "reaching it); axial_strain_at_peak_pct is its strain"},
      {"residual_deviator_kPa", "mean deviator over the rows within the last " +
                                    Cell(kResidualStrainWindowPct) +
                                    " % of axial strain (the whole curve if it spans less)"},
      {"E50_MPa",
       "secant modulus at half the peak: (q_peak / 2) / (eps_50 - eps_0), eps_50 where "
       "q first reaches q_peak / 2 (interpolated), eps_0 the first row's strain"},
      {"initial_modulus_MPa",
       "chord of q over the first " + Cell(kInitialTangentStrainRangePct) +
           " % of axial strain: (q(eps_0 + d) - q(eps_0)) / d, q interpolated"},
      {"max_contraction_pct", "largest volumetric strain of the curve (compression positive)"},
      {"final_volumetric_strain_pct", "volumetric strain of the last row"},
      {"peak_excess_pore_pressure_kPa",
       "largest excess pore pressure (undrained: consolidated confining stress minus effective "
       "radial stress; 0 when drained)"},
      {"coordination",
       "2 Nc / Nb in the measurement sphere at the sample centre (eq. 2); "
       "_initial first row, _max largest, _final last row"},
      {"max_inertial_number", "largest I = strain_rate d_mean / sqrt(p' / rho) of the rows"},
      {"stability_limit_s",
       "largest stable time step of the contact network: 2 / omega_max (all touching or bonded "
       "contacts and walls as linear springs, rotation included; Lanczos), lowered for local "
       "and viscous damping; the smallest over the shear checks (first step, every " +
           Cell(100.0 * kernel::kStabilityCheckStrain) +
           " % of axial strain, last); time_step_over_stability_limit is time_step_s over it"},
      {"time_step_limit_s",
       "largest time step the run accepts: the smaller of the one-contact critical step "
       "(rotation included) and " +
           Cell(kernel::kStabilityMargin) +
           " x stability_limit_s (a margin for the network stiffening between checks and for "
           "the damping estimate); a check that finds the step above it ends the run as "
           "unstable. time_step_over_limit is time_step_s over it: at most 1 in a completed run"},
      {"porosity_consolidated",
       "1 - the space the solid takes between the walls / that space's volume: the spheres' "
       "volume less their overlaps with each other (lenses) and with the walls (caps)"},
      {"porosity_error",
       "porosity_consolidated - porosity_target: how far the consolidated sample is from the "
       "porosity it was prepared for (distribute's target is nominal)"},
      {"porosity_tolerance",
       "the largest |porosity_error| the run accepted (sample.porosity_tolerance): the density "
       "search's goal, and the test refuses a consolidated sample outside it; null when the "
       "porosity is not held (a packing from a file, a fixed preparation friction)"},
      {"consolidated_structure",
       "the sample after consolidation, before shearing: porosity_core in the core farther "
       "than core_margin_mm (4 mean diameters) from every wall; radial_porosity_profile in "
       "0.5 mm shells from the lateral wall inwards over the middle 60 % of the height; "
       "coordination_whole_sample 2 x particle contacts / particles; "
       "coordination_without_rattlers Thornton's (2C - N1) / (N - N0 - N1), rattlers having "
       "fewer than 2 particle contacts; fabric_tensor <n n> over particle contacts; "
       "fabric_deviator_axial its phi_zz - (phi_xx + phi_yy) / 2 (> 0: contacts lean "
       "vertical)"},
      {"particle_steps_per_s",
       "particles x (generation + consolidation + shear steps) / wall_time_s (the whole run)"},
      {"status",
       "completed, stopped (Ctrl-C: the curve so far), unreachable_porosity, "
       "servo_did_not_converge or unstable; complete is true only for completed"}};
}

// The density search's attempts: the preparation friction and the porosity it gave.
ordered_json AttemptsJson(const std::vector<kernel::PreparationAttempt>& attempts) {
  ordered_json out = ordered_json::array();
  for (const kernel::PreparationAttempt& a : attempts) {
    out.push_back({{"friction", a.friction}, {"porosity_consolidated", a.porosity}});
  }
  return out;
}

// The consolidated sample's homogeneity and fabric (kernel/measure/packing_structure.h); null
// before consolidation ended.
ordered_json StructureJson(const kernel::PackingStructure& s) {
  if (s.contacts == 0 && s.radial_profile.empty()) return ordered_json();
  ordered_json profile = ordered_json::array();
  for (const kernel::PorosityShell& shell : s.radial_profile) {
    profile.push_back({{"distance_from_wall_min_mm", shell.distance_from_wall_min * 1e3},
                       {"distance_from_wall_max_mm", shell.distance_from_wall_max * 1e3},
                       {"porosity", shell.porosity}});
  }
  ordered_json fabric = ordered_json::array();
  for (int a = 0; a < 3; ++a) {
    fabric.push_back({s.fabric[3 * a], s.fabric[3 * a + 1], s.fabric[3 * a + 2]});
  }
  return ordered_json{{"porosity_core", UnlessZero(s.porosity_core)},
                      {"porosity_core_minus_whole", UnlessZero(s.porosity_core - s.porosity)},
                      {"core_margin_mm", s.core_margin * 1e3},
                      {"radial_porosity_profile", profile},
                      {"coordination_whole_sample", s.coordination_whole_sample},
                      {"coordination_without_rattlers", s.coordination_without_rattlers},
                      {"rattlers", s.rattlers},
                      {"fabric_tensor", fabric},
                      {"fabric_deviator_axial", s.fabric_deviator_axial},
                      {"fabric_deviator_axial_core", s.fabric_deviator_axial_core}};
}

ordered_json FitJson(const MohrCoulombFit& fit, const ordered_json& points) {
  auto when_fitted = [&](double v) { return fit.fitted ? ordered_json(v) : ordered_json(); };
  return ordered_json{{"points", points},
                      {"fitted", fit.fitted},
                      {"cohesion_kPa", when_fitted(fit.cohesion_kPa)},
                      {"friction_angle_deg", when_fitted(fit.friction_angle_deg)},
                      {"r_squared", when_fitted(fit.r_squared)},
                      {"N", when_fitted(fit.slope_N)},
                      {"intercept_kPa", when_fitted(fit.intercept_kPa)},
                      {"note", fit.note}};
}

}  // namespace

LabTest CurveAsLabTest(const std::vector<kernel::CurvePoint>& curve, kernel::Drainage drainage,
                       double confining_stress, const std::string& name) {
  LabTest test;
  test.test_id = name;
  test.data_set = "simulated";
  test.test_type = "triaxial_compression";
  test.drainage = LabDrainage(drainage);
  test.confining_kPa = ToKilopascals(confining_stress);
  for (const kernel::CurvePoint& c : curve) {
    test.axial_strain_pct.push_back(ToPercent(c.axial_strain));
    test.deviator_kPa.push_back(ToKilopascals(c.deviator));
    test.volumetric_strain_pct.push_back(ToPercent(c.volumetric_strain));
    test.excess_pore_pressure_kPa.push_back(ToKilopascals(c.excess_pore_pressure));
    test.mean_effective_kPa.push_back(ToKilopascals(c.mean_effective));
  }
  if (!curve.empty()) test.mean_effective_initial_kPa = test.mean_effective_kPa.front();
  return test;
}

CurveMetrics ComputeCurveMetrics(const std::vector<kernel::CurvePoint>& curve,
                                 kernel::Drainage drainage, double confining_stress,
                                 const std::string& name) {
  CurveMetrics m;
  if (curve.empty()) {
    m.notes.push_back(name + ": the curve has no rows (shearing was not reached): no metrics");
    return m;
  }
  const kernel::CurvePoint& first = curve.front();
  const kernel::CurvePoint& last = curve.back();
  m.final_volumetric_strain_pct = ToPercent(last.volumetric_strain);
  m.coordination_initial = first.coordination_number;
  m.coordination_final = last.coordination_number;
  m.coordination_max = MaxOf(
      curve, [](const kernel::CurvePoint& c) { return c.coordination_number; },
      name + ": coordination_max", &m.notes);
  m.max_contraction_pct = MaxOf(
      curve, [](const kernel::CurvePoint& c) { return ToPercent(c.volumetric_strain); },
      name + ": max_contraction_pct", &m.notes);
  m.peak_excess_pore_pressure_kPa = MaxOf(
      curve, [](const kernel::CurvePoint& c) { return ToKilopascals(c.excess_pore_pressure); },
      name + ": peak_excess_pore_pressure_kPa", &m.notes);
  m.max_inertial_number = MaxOf(
      curve, [](const kernel::CurvePoint& c) { return c.inertial_number; },
      name + ": max_inertial_number", &m.notes);

  // The strength and stiffness metrics need a well-formed curve: lab_data's helpers check its
  // shape (at least 2 rows) as an invariant, so it is checked here first.
  if (curve.size() < 2) {
    m.notes.push_back(name + ": the curve has 1 row: no peak, residual or moduli");
    return m;
  }
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const bool finite = std::isfinite(curve[i].axial_strain) && std::isfinite(curve[i].deviator);
    if (!finite || (i > 0 && curve[i].axial_strain < curve[i - 1].axial_strain)) {
      m.notes.push_back(name + ": row " + std::to_string(i) +
                        " has a non-finite or decreasing strain or deviator: no peak, residual "
                        "or moduli");
      return m;
    }
  }
  const LabTest test = CurveAsLabTest(curve, drainage, confining_stress, name);
  const PeakDeviator peak = FindPeakDeviator(test);
  m.peak_deviator_kPa = peak.deviator_kPa;
  m.axial_strain_at_peak_pct = peak.axial_strain_pct;
  m.radial_stress_at_peak_kPa = ToKilopascals(curve[peak.index].radial_stress);
  try {
    m.E50_MPa = SecantModulusE50MPa(test);
  } catch (const ConfigError& error) {
    m.notes.push_back(std::string("E50_MPa: ") + error.what());
  }
  try {
    m.initial_modulus_MPa = InitialTangentModulusMPa(test);
  } catch (const ConfigError& error) {
    m.notes.push_back(std::string("initial_modulus_MPa: ") + error.what());
  }
  const double window_start = test.axial_strain_pct.back() - kResidualStrainWindowPct;
  double sum = 0.0;
  int rows = 0;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    if (test.axial_strain_pct[i] < window_start) continue;
    sum += test.deviator_kPa[i];
    ++rows;
  }
  m.residual_deviator_kPa = sum / rows;  // rows >= 1: the last row is always in the window
  return m;
}

std::string CurveCsv(const std::vector<kernel::CurvePoint>& curve) {
  std::string out =
      "step,axial_strain_pct,deviator_kPa,axial_stress_kPa,radial_stress_kPa,mean_effective_kPa,"
      "volumetric_strain_pct,excess_pore_pressure_kPa,coordination_number,porosity,bonds_intact,"
      "bonds_broken_tensile,bonds_broken_shear,inertial_number,unbalanced_force_ratio,"
      "bond_max_tension_N,bond_max_shear_N\n";
  for (const kernel::CurvePoint& c : curve) {
    const std::string cells[] = {std::to_string(c.step),
                                 Cell(ToPercent(c.axial_strain)),
                                 Cell(ToKilopascals(c.deviator)),
                                 Cell(ToKilopascals(c.axial_stress)),
                                 Cell(ToKilopascals(c.radial_stress)),
                                 Cell(ToKilopascals(c.mean_effective)),
                                 Cell(ToPercent(c.volumetric_strain)),
                                 Cell(ToKilopascals(c.excess_pore_pressure)),
                                 Cell(c.coordination_number),
                                 Cell(c.porosity),
                                 std::to_string(c.bonds_intact),
                                 std::to_string(c.bonds_broken_tensile),
                                 std::to_string(c.bonds_broken_shear),
                                 Cell(c.inertial_number),
                                 Cell(c.force_ratio),
                                 Cell(c.bond_max_tension),
                                 Cell(c.bond_max_shear)};
    bool first = true;
    for (const std::string& cell : cells) {
      if (!first) out += ',';
      out += cell;
      first = false;
    }
    out += '\n';
  }
  return out;
}

ordered_json SummaryJson(const kernel::TriaxialResult& result, kernel::Drainage drainage,
                         double confining_stress) {
  const std::string name = "run at " + Cell(ToKilopascals(confining_stress)) + " kPa";
  const CurveMetrics m = ComputeCurveMetrics(result.curve, drainage, confining_stress, name);
  const bool complete = result.status == kernel::TriaxialStatus::kCompleted;
  const ordered_json step_over_limit = result.stability_limit > 0.0
                                           ? ordered_json(result.time_step / result.stability_limit)
                                           : ordered_json();
  return ordered_json{
      {"format", kRunSummaryFormat},
      {kBuildInfoKey, BuildInfoJson()},
      {"status", kernel::TriaxialStatusName(result.status)},
      {"complete", complete},
      {"message", result.message},
      {"drainage", DrainageKey(drainage)},
      {"confining_kPa", ToKilopascals(confining_stress)},
      {"particles", result.particles},
      {"porosity_generated", UnlessZero(result.porosity_generated)},
      {"porosity_consolidated", UnlessZero(result.porosity_consolidated)},
      {"porosity_target", UnlessZero(result.porosity_target)},
      {"porosity_error", result.porosity_target > 0.0 && result.porosity_consolidated > 0.0
                             ? ordered_json(result.porosity_consolidated - result.porosity_target)
                             : ordered_json()},
      {"porosity_tolerance", UnlessZero(result.porosity_tolerance)},
      {"preparation_method", result.preparation_method},
      {"generation_friction", result.generation_friction},
      {"preparation_attempts", AttemptsJson(result.preparation_attempts)},
      {"generation_steps", result.generation_steps},
      {"consolidation_steps", result.consolidation_steps},
      {"shear_steps", result.shear_steps},
      {"bonds_installed", result.bonds_installed},
      {"time_step_s", UnlessZero(result.time_step)},
      {"stability_limit_s", UnlessZero(result.stability_limit)},
      {"time_step_over_stability_limit", step_over_limit},
      {"time_step_limit_s", UnlessZero(result.time_step_limit)},
      {"time_step_over_limit", UnlessZero(result.time_step_over_limit)},
      {"stability_checks", result.stability_checks},
      {"axial_strain_rate_per_s", UnlessZero(result.axial_strain_rate)},
      {"confining_consolidated_kPa",
       UnlessZero(ToKilopascals(result.confining_stress_consolidated))},
      {"consolidated_structure", StructureJson(result.structure)},
      {"curve_rows", result.curve.size()},
      {"peak_deviator_kPa", Nullable(m.peak_deviator_kPa)},
      {"axial_strain_at_peak_pct", Nullable(m.axial_strain_at_peak_pct)},
      {"residual_deviator_kPa", Nullable(m.residual_deviator_kPa)},
      {"E50_MPa", Nullable(m.E50_MPa)},
      {"initial_modulus_MPa", Nullable(m.initial_modulus_MPa)},
      {"max_contraction_pct", Nullable(m.max_contraction_pct)},
      {"final_volumetric_strain_pct", Nullable(m.final_volumetric_strain_pct)},
      {"peak_excess_pore_pressure_kPa", Nullable(m.peak_excess_pore_pressure_kPa)},
      {"coordination_initial", Nullable(m.coordination_initial)},
      {"coordination_max", Nullable(m.coordination_max)},
      {"coordination_final", Nullable(m.coordination_final)},
      {"max_inertial_number", Nullable(m.max_inertial_number)},
      {"wall_time_s", result.wall_time_s},
      {"preparation_wall_time_s", result.preparation_wall_time_s},
      {"consolidation_wall_time_s", result.consolidation_wall_time_s},
      {"shear_wall_time_s", result.shear_wall_time_s},
      {"particle_steps_per_s", result.particle_steps_per_s},
      {"warnings", result.warnings},
      {"definitions", SummaryDefinitions()},
      {"notes", m.notes}};
}

MohrCoulombFit FitMohrCoulomb(const std::vector<double>& sigma3_kPa,
                              const std::vector<double>& sigma1_kPa) {
  TRIAXCAL_CHECK(sigma3_kPa.size() == sigma1_kPa.size());
  MohrCoulombFit fit;
  const std::size_t n = sigma3_kPa.size();
  fit.points = n;
  if (n < 2) {
    fit.note = "fewer than 2 peaks: no Mohr-Coulomb fit";
    return fit;
  }
  double x_mean = 0.0, y_mean = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    x_mean += sigma3_kPa[i];
    y_mean += sigma1_kPa[i];
  }
  x_mean /= n;
  y_mean /= n;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = sigma3_kPa[i] - x_mean, dy = sigma1_kPa[i] - y_mean;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  }
  if (!(sxx > 0.0)) {
    fit.note = "all peaks share one sigma3: no Mohr-Coulomb fit";
    return fit;
  }
  fit.slope_N = sxy / sxx;
  fit.intercept_kPa = y_mean - fit.slope_N * x_mean;
  if (!(fit.slope_N > 0.0)) {
    fit.note = "slope N = " + Cell(fit.slope_N) +
               " <= 0: sigma1 does not rise with sigma3, no "
               "Mohr-Coulomb envelope";
    return fit;
  }
  fit.fitted = true;
  fit.friction_angle_deg =
      std::asin((fit.slope_N - 1.0) / (fit.slope_N + 1.0)) * 180.0 / 3.14159265358979323846;
  fit.cohesion_kPa = fit.intercept_kPa / (2.0 * std::sqrt(fit.slope_N));
  if (n == 2) {
    fit.r_squared = 1.0;
    fit.note = "2 peaks: the line passes through both, R^2 = 1 by construction";
  } else {
    double ss_res = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = sigma1_kPa[i] - (fit.intercept_kPa + fit.slope_N * sigma3_kPa[i]);
      ss_res += r * r;
    }
    fit.r_squared = syy > 0.0 ? 1.0 - ss_res / syy : 1.0;
    fit.note = "least squares of sigma1 on sigma3 over " + std::to_string(n) + " peaks";
  }
  if (fit.slope_N < 1.0) fit.note += "; N < 1 gives a negative friction angle";
  return fit;
}

PeakRow MakePeakRow(const kernel::TriaxialResult& result, kernel::Drainage drainage,
                    double confining_stress) {
  PeakRow row;
  row.confining_kPa = ToKilopascals(confining_stress);
  row.status = kernel::TriaxialStatusName(result.status);
  row.metrics = ComputeCurveMetrics(result.curve, drainage, confining_stress,
                                    "run at " + Cell(row.confining_kPa) + " kPa");
  return row;
}

std::string PeaksCsv(const std::vector<PeakRow>& rows) {
  std::string out =
      "confining_kPa,status,peak_deviator_kPa,axial_strain_at_peak_pct,sigma1_at_peak_kPa,"
      "radial_stress_at_peak_kPa,E50_MPa,residual_deviator_kPa,peak_excess_pore_pressure_kPa\n";
  for (const PeakRow& row : rows) {
    const CurveMetrics& m = row.metrics;
    std::optional<double> sigma1;
    if (m.peak_deviator_kPa) sigma1 = row.confining_kPa + *m.peak_deviator_kPa;
    out += Cell(row.confining_kPa) + "," + row.status + "," + Cell(m.peak_deviator_kPa) + "," +
           Cell(m.axial_strain_at_peak_pct) + "," + Cell(sigma1) + "," +
           Cell(m.radial_stress_at_peak_kPa) + "," + Cell(m.E50_MPa) + "," +
           Cell(m.residual_deviator_kPa) + "," + Cell(m.peak_excess_pore_pressure_kPa) + "\n";
  }
  return out;
}

ordered_json MohrCoulombJson(const std::vector<PeakRow>& rows, std::size_t planned_runs) {
  std::vector<double> s3, s1, s3_eff, s1_eff;
  ordered_json points = ordered_json::array(), points_eff = ordered_json::array();
  for (const PeakRow& row : rows) {
    const CurveMetrics& m = row.metrics;
    if (row.status != "completed" || !m.peak_deviator_kPa || !m.radial_stress_at_peak_kPa) {
      continue;
    }
    s3.push_back(row.confining_kPa);
    s1.push_back(row.confining_kPa + *m.peak_deviator_kPa);
    points.push_back({{"confining_kPa", row.confining_kPa},
                      {"sigma3_kPa", s3.back()},
                      {"sigma1_kPa", s1.back()}});
    s3_eff.push_back(*m.radial_stress_at_peak_kPa);
    s1_eff.push_back(*m.radial_stress_at_peak_kPa + *m.peak_deviator_kPa);
    points_eff.push_back({{"confining_kPa", row.confining_kPa},
                          {"sigma3_kPa", s3_eff.back()},
                          {"sigma1_kPa", s1_eff.back()}});
  }
  ordered_json out = {{"format", kMohrCoulombFormat}};
  out.update(FitJson(FitMohrCoulomb(s3, s1), points));
  out["definition"] =
      "sigma1 = N sigma3 + 2 c sqrt(N), N = (1 + sin phi) / (1 - sin phi); least squares of "
      "sigma1 on sigma3 over the peaks of the completed runs. Here sigma3 = the confining "
      "pressure and sigma1 = sigma3 + q_peak (the paper's Figure 7; for undrained tests the "
      "total-stress envelope); effective_stress uses sigma3' = the effective radial stress in "
      "the peak row and sigma1' = sigma3' + q_peak.";
  out["planned_runs"] = planned_runs;
  out["completed_runs"] = s3.size();
  out["complete"] = s3.size() == planned_runs && rows.size() == planned_runs;
  out["effective_stress"] = FitJson(FitMohrCoulomb(s3_eff, s1_eff), points_eff);
  return out;
}

std::string ConfiningFolderName(double confining_stress) {
  char text[64];
  std::snprintf(text, sizeof text, "confining_%.12gkPa", ToKilopascals(confining_stress));
  return text;
}

void WriteRunFiles(const std::string& dir, const kernel::TriaxialResult& result,
                   kernel::Drainage drainage, double confining_stress) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw std::runtime_error("cannot create " + dir + ": " + error.message());
  const std::filesystem::path folder(dir);
  WriteFilesAtomically({{(folder / "curve.csv").string(), CurveCsv(result.curve)},
                        {(folder / "summary.json").string(),
                         SummaryJson(result, drainage, confining_stress).dump(2) + "\n"}});
}

void WriteSeriesFiles(const std::string& dir, const std::vector<PeakRow>& rows,
                      std::size_t planned_runs) {
  const std::filesystem::path folder(dir);
  WriteFilesAtomically({{(folder / "peaks.csv").string(), PeaksCsv(rows)},
                        {(folder / "mohr_coulomb.json").string(),
                         MohrCoulombJson(rows, planned_runs).dump(2) + "\n"}});
}

}  // namespace triaxcal::calibrate
