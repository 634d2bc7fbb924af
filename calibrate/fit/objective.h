// The misfit between a simulated triaxial test and its reference (a lab test or a synthetic
// reference made by triaxcal), one condition at a time, and how the conditions add up.
//
// Per condition c, on a common strain grid eps_1..eps_N (N = grid_points, evenly spaced from the
// later of the two curves' first strains to the earlier of their last strains, both included):
//   NRMSE_q   = sqrt(mean_i (q_sim(eps_i) - q_ref(eps_i))^2) / q_ref_peak
//   e_peak    = (q_sim_peak - q_ref_peak) / q_ref_peak
//   e_mod     = (E_sim - E_ref) / E_ref,    E = E50 or the initial tangent (selectable)
//   NRMSE_2   = sqrt(mean_i (y_sim(eps_i) - y_ref(eps_i))^2) / y_scale,   with
//               y = volumetric strain (drained) or excess pore pressure (undrained)
//   F_c = w_q NRMSE_q^2 + w_peak e_peak^2 + w_mod e_mod^2 + w_2 NRMSE_2^2
// and the objective over C conditions is F = (1/C) sum_c F_c. Squares rather than absolute
// values keep F smooth at its minimum (what BOBYQA's quadratic model assumes) and make F a sum of
// squared residuals r_k, the form whose Jacobian gives the Gauss-Newton uncertainty
// (calibrate/fit/identifiability.h). Peaks and moduli are taken on both curves cut at the grid's
// last strain, with calibrate/lab_data's FindPeakDeviator, SecantModulusE50MPa and
// InitialTangentModulusMPa (one definition for lab and simulation).
//
// A simulation that failed (or whose curve cannot give a metric) makes the whole candidate's
// objective `failure_penalty`; the reason is kept (an outcome, not an exception:
// kernel/core/error.h).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "calibrate/lab/lab_data.h"

namespace triaxcal::calibrate {

enum class ModulusKind { kE50, kInitialTangent };

// "E50" or "initial_tangent", as in the job file.
std::string ModulusKindName(ModulusKind kind);

// The volumetric-strain errors are normalised by the reference's largest |eps_v| on the grid, but
// not by less than this, %: DEM samples of a few hundred to a few thousand spheres scatter by
// ~0.1-0.3 % in eps_v, and a reference that barely changes volume would otherwise turn that
// scatter into a large error.
inline constexpr double kVolumetricScaleFloorPct = 0.5;
// Likewise for excess pore pressure: at least this fraction of the confining pressure.
inline constexpr double kPorePressureScaleFloorFraction = 0.05;

struct ObjectiveOptions {
  // Points of the common strain grid (both ends included). 50 resolves a peak at 2 % strain on a
  // 15 % curve with 0.3 % spacing; the lab curves of data/lab have 30-300 rows.
  int grid_points = 50;
  // Weights w of the squared errors above (each >= 0, at least one > 0).
  double deviator_weight = 1.0;
  double peak_weight = 1.0;
  double modulus_weight = 1.0;
  // Applied to drained conditions only.
  double volumetric_weight = 0.0;
  // Applied to undrained conditions only.
  double pore_pressure_weight = 0.0;
  ModulusKind modulus = ModulusKind::kE50;
  // Chord length of the initial tangent modulus, % axial strain (lab_data.h explains the default).
  double initial_tangent_strain_pct = kInitialTangentStrainRangePct;
  // Objective of a candidate with a failed simulation. 10 is above any candidate whose curves
  // are within a factor of ~2 of the reference (each term is then at most ~1), without the cliff
  // a huge value makes in BOBYQA's quadratic model.
  double failure_penalty = 10.0;

  // Throws ConfigError naming the job-file key ("objective.grid_points", ...), value and rule.
  void Validate() const;
};

// N evenly spaced strains from start_pct to end_pct, both included. ConfigError unless
// start_pct < end_pct (both finite) and points >= 2.
std::vector<double> CommonStrainGrid(double start_pct, double end_pct, int points);

// The rows of `test` up to axial strain end_pct, with a last row interpolated at end_pct when the
// curve passes it between two rows. Every curve the test has is cut alike. end_pct must lie in
// the curve's strain range (checked).
LabTest TruncateCurve(const LabTest& test, double end_pct);

// The reference side of one condition, computed once: its curves on the grid and its metrics.
struct ReferenceCurve {
  std::string name;  // the condition
  Drainage drainage = Drainage::kDrained;
  double confining_kPa = 0.0;
  std::vector<double> grid_pct;
  std::vector<double> deviator_kPa;  // on the grid
  // Volumetric strain % (drained) or excess pore pressure kPa (undrained) on the grid, whatever
  // its weight (reported always; in the objective only with a weight > 0).
  std::vector<double> second;
  double second_scale = 1.0;  // y_scale above, % or kPa
  double peak_kPa = 0.0;
  double strain_at_peak_pct = 0.0;
  double modulus_MPa = 0.0;
};

// Builds the reference of condition `name` on a grid from its first strain (or 0, if later) to
// min(its last strain, simulated_end_pct). ConfigError naming the condition if the reference
// cannot serve: peak <= 0, no modulus, or a strain range too short.
ReferenceCurve MakeReferenceCurve(const LabTest& reference, double simulated_end_pct,
                                  const ObjectiveOptions& options, const std::string& name);

// The misfit of one simulated curve against its reference.
struct ConditionFit {
  bool ok = false;
  std::string failure = "CompareWithReference was not called.";
  double peak_kPa = 0.0;
  double strain_at_peak_pct = 0.0;
  double modulus_MPa = 0.0;
  double deviator_rmse_kPa = 0.0;
  double deviator_nrmse = 0.0;
  double peak_relative_error = 0.0;
  double modulus_relative_error = 0.0;
  // RMSE of the second curve (% or kPa) and its NRMSE, whatever its weight.
  double second_rmse = std::numeric_limits<double>::quiet_NaN();
  double second_nrmse = std::numeric_limits<double>::quiet_NaN();
  // The simulated curves on the reference grid.
  std::vector<double> deviator_kPa;
  std::vector<double> second;
  // Weighted, normalised residuals: N deviator points, the peak, the modulus, then N points of
  // the second curve if its weight is > 0. sum r^2 = objective.
  std::vector<double> residuals;
  double objective = 0.0;  // F_c
};

// `simulated` is a curve in LabTest form (run_outputs.h CurveAsLabTest). Never throws for a bad
// simulated curve: ok = false and `failure` says why (too short, no peak, no modulus).
ConditionFit CompareWithReference(const ReferenceCurve& reference, const LabTest& simulated,
                                  const ObjectiveOptions& options);

// The residual names of CompareWithReference, in order ("q@1.5%", "peak", "modulus", ...).
std::vector<std::string> ResidualNames(const ReferenceCurve& reference,
                                       const ObjectiveOptions& options);

// F = (1/C) sum_c F_c, or failure_penalty if any fit is not ok.
double CombineObjective(const std::vector<ConditionFit>& fits, const ObjectiveOptions& options);

}  // namespace triaxcal::calibrate
