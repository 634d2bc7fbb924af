#include "calibrate/fit/objective.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

double Modulus(const LabTest& test, const ObjectiveOptions& options) {
  return options.modulus == ModulusKind::kE50
             ? SecantModulusE50MPa(test)
             : InitialTangentModulusMPa(test, options.initial_tangent_strain_pct);
}

bool SecondWeighted(Drainage drainage, const ObjectiveOptions& options) {
  return drainage == Drainage::kDrained ? options.volumetric_weight > 0.0
                                        : options.pore_pressure_weight > 0.0;
}

double SecondWeight(Drainage drainage, const ObjectiveOptions& options) {
  return drainage == Drainage::kDrained ? options.volumetric_weight : options.pore_pressure_weight;
}

const std::vector<double>& SecondCurve(const LabTest& test) {
  return test.drainage == Drainage::kDrained ? test.volumetric_strain_pct
                                             : test.excess_pore_pressure_kPa;
}

double Rms(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

std::string Percent(double strain_pct) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g%%", strain_pct);
  return text;
}

}  // namespace

std::string ModulusKindName(ModulusKind kind) {
  return kind == ModulusKind::kE50 ? "E50" : "initial_tangent";
}

void ObjectiveOptions::Validate() const {
  if (grid_points < 5 || grid_points > 10000) {
    throw ConfigError("objective.grid_points = " + std::to_string(grid_points) +
                      ": must be an integer in [5, 10000]");
  }
  RequireNonNegative("objective.weights.deviator_nrmse", deviator_weight);
  RequireNonNegative("objective.weights.peak", peak_weight);
  RequireNonNegative("objective.weights.modulus", modulus_weight);
  RequireNonNegative("objective.weights.volumetric", volumetric_weight);
  RequireNonNegative("objective.weights.pore_pressure", pore_pressure_weight);
  if (!(deviator_weight + peak_weight + modulus_weight + volumetric_weight + pore_pressure_weight >
        0.0)) {
    throw ConfigError("objective.weights: all weights are 0: at least one must be > 0");
  }
  RequireInRange("objective.initial_tangent_strain_pct", initial_tangent_strain_pct, 1e-4, 10.0);
  RequirePositive("objective.failure_penalty", failure_penalty);
  if (!std::isfinite(failure_penalty)) {
    throw ConfigError("objective.failure_penalty = " + FormatValue(failure_penalty) +
                      ": must be finite");
  }
}

std::vector<double> CommonStrainGrid(double start_pct, double end_pct, int points) {
  if (!(std::isfinite(start_pct) && std::isfinite(end_pct) && start_pct < end_pct)) {
    throw ConfigError("strain grid [" + FormatValue(start_pct) + ", " + FormatValue(end_pct) +
                      "] %: must have start < end");
  }
  if (points < 2) {
    throw ConfigError("strain grid points = " + std::to_string(points) + ": must be >= 2");
  }
  std::vector<double> grid(static_cast<std::size_t>(points));
  const double step = (end_pct - start_pct) / (points - 1);
  for (int i = 0; i < points; ++i) grid[i] = start_pct + i * step;
  grid.back() = end_pct;  // exactly, whatever the round-off of i * step
  return grid;
}

LabTest TruncateCurve(const LabTest& test, double end_pct) {
  const std::vector<double>& strain = test.axial_strain_pct;
  TRIAXCAL_CHECK(strain.size() >= 2);
  TRIAXCAL_CHECK(end_pct >= strain.front() && end_pct <= strain.back());
  std::size_t keep = 0;
  while (keep < strain.size() && strain[keep] <= end_pct) ++keep;
  std::vector<double> grid(strain.begin(), strain.begin() + keep);
  if (grid.back() < end_pct) grid.push_back(end_pct);
  // InterpolateOnto on the kept strains reproduces those rows exactly (a grid point equal to a
  // sample takes that sample) and interpolates the added last one.
  return InterpolateOnto(test, grid);
}

ReferenceCurve MakeReferenceCurve(const LabTest& reference, double simulated_end_pct,
                                  const ObjectiveOptions& options, const std::string& name) {
  const std::string where = "condition '" + name + "' (" + reference.metadata_path + ")";
  const std::vector<double>& strain = reference.axial_strain_pct;
  const double start = std::max(strain.front(), 0.0);
  const double end = std::min(strain.back(), simulated_end_pct);
  if (!(end > start)) {
    throw ConfigError(where + ": the reference's strain range [" + FormatValue(strain.front()) +
                      ", " + FormatValue(strain.back()) + "] % and the simulated 0-" +
                      FormatValue(simulated_end_pct) + " % do not overlap");
  }
  ReferenceCurve ref;
  ref.name = name;
  ref.drainage = reference.drainage;
  ref.confining_kPa = reference.confining_kPa;
  ref.grid_pct = CommonStrainGrid(start, end, options.grid_points);
  const LabTest on_grid = InterpolateOnto(reference, ref.grid_pct);
  ref.deviator_kPa = on_grid.deviator_kPa;
  const LabTest cut = TruncateCurve(reference, end);
  const PeakDeviator peak = FindPeakDeviator(cut);
  if (!(peak.deviator_kPa > 0.0)) {
    throw ConfigError(where + ": peak deviator " + FormatValue(peak.deviator_kPa) + " kPa up to " +
                      FormatValue(end) + " %: must be > 0");
  }
  ref.peak_kPa = peak.deviator_kPa;
  ref.strain_at_peak_pct = peak.axial_strain_pct;
  try {
    ref.modulus_MPa = Modulus(cut, options);
  } catch (const ConfigError& error) {
    throw ConfigError(where + ": " + ModulusKindName(options.modulus) +
                      " modulus undefined: " + error.what());
  }
  if (!(ref.modulus_MPa > 0.0)) {
    throw ConfigError(where + ": " + ModulusKindName(options.modulus) + " modulus " +
                      FormatValue(ref.modulus_MPa) + " MPa: must be > 0");
  }
  {
    ref.second = SecondCurve(on_grid);
    double largest = 0.0;
    for (double y : ref.second) largest = std::max(largest, std::fabs(y));
    const double floor = ref.drainage == Drainage::kDrained
                             ? kVolumetricScaleFloorPct
                             : kPorePressureScaleFloorFraction * ref.confining_kPa;
    ref.second_scale = std::max(largest, floor);
  }
  return ref;
}

std::vector<std::string> ResidualNames(const ReferenceCurve& reference,
                                       const ObjectiveOptions& options) {
  std::vector<std::string> names;
  for (double e : reference.grid_pct) names.push_back("q@" + Percent(e));
  names.push_back("peak");
  names.push_back("modulus");
  if (SecondWeighted(reference.drainage, options)) {
    const char* what = reference.drainage == Drainage::kDrained ? "eps_v@" : "u@";
    for (double e : reference.grid_pct) names.push_back(what + Percent(e));
  }
  return names;
}

ConditionFit CompareWithReference(const ReferenceCurve& ref, const LabTest& simulated,
                                  const ObjectiveOptions& options) {
  ConditionFit fit;
  const std::vector<double>& strain = simulated.axial_strain_pct;
  if (strain.size() < 2) {
    fit.failure = "simulated curve has " + std::to_string(strain.size()) + " rows";
    return fit;
  }
  for (std::size_t i = 0; i < strain.size(); ++i) {
    if (!std::isfinite(strain[i]) || !std::isfinite(simulated.deviator_kPa[i]) ||
        (i > 0 && strain[i] < strain[i - 1])) {
      fit.failure = "simulated curve row " + std::to_string(i) +
                    " has a non-finite or decreasing strain or deviator";
      return fit;
    }
  }
  const double end = ref.grid_pct.back();
  if (strain.front() > ref.grid_pct.front() || strain.back() < end) {
    fit.failure = "simulated curve spans " + FormatValue(strain.front()) + "-" +
                  FormatValue(strain.back()) + " %, the comparison needs " +
                  FormatValue(ref.grid_pct.front()) + "-" + FormatValue(end) + " %";
    return fit;
  }
  const LabTest on_grid = InterpolateOnto(simulated, ref.grid_pct);
  const LabTest cut = TruncateCurve(simulated, end);
  const PeakDeviator peak = FindPeakDeviator(cut);
  fit.peak_kPa = peak.deviator_kPa;
  fit.strain_at_peak_pct = peak.axial_strain_pct;
  try {
    fit.modulus_MPa = Modulus(cut, options);
  } catch (const ConfigError& error) {
    fit.failure =
        ModulusKindName(options.modulus) + " modulus of the simulated curve: " + error.what();
    return fit;
  }
  fit.deviator_kPa = on_grid.deviator_kPa;
  fit.deviator_rmse_kPa = Rms(fit.deviator_kPa, ref.deviator_kPa);
  fit.deviator_nrmse = fit.deviator_rmse_kPa / ref.peak_kPa;
  fit.peak_relative_error = (fit.peak_kPa - ref.peak_kPa) / ref.peak_kPa;
  fit.modulus_relative_error = (fit.modulus_MPa - ref.modulus_MPa) / ref.modulus_MPa;

  // r_i = sqrt(w / N) (y_sim - y_ref) / scale, so that sum_i r_i^2 = w NRMSE^2.
  const double n = static_cast<double>(ref.grid_pct.size());
  const double q_factor = std::sqrt(options.deviator_weight / n) / ref.peak_kPa;
  for (std::size_t i = 0; i < fit.deviator_kPa.size(); ++i) {
    fit.residuals.push_back(q_factor * (fit.deviator_kPa[i] - ref.deviator_kPa[i]));
  }
  fit.residuals.push_back(std::sqrt(options.peak_weight) * fit.peak_relative_error);
  fit.residuals.push_back(std::sqrt(options.modulus_weight) * fit.modulus_relative_error);
  const std::vector<double>& second = SecondCurve(on_grid);
  if (second.size() != ref.grid_pct.size() || ref.second.size() != ref.grid_pct.size()) {
    fit.failure =
        std::string("simulated or reference curve has no ") +
        (ref.drainage == Drainage::kDrained ? "volumetric strain" : "excess pore pressure");
    fit.residuals.clear();
    return fit;
  }
  fit.second = second;
  fit.second_rmse = Rms(fit.second, ref.second);
  fit.second_nrmse = fit.second_rmse / ref.second_scale;
  if (SecondWeighted(ref.drainage, options)) {
    const double factor = std::sqrt(SecondWeight(ref.drainage, options) / n) / ref.second_scale;
    for (std::size_t i = 0; i < fit.second.size(); ++i) {
      fit.residuals.push_back(factor * (fit.second[i] - ref.second[i]));
    }
  }
  fit.objective = 0.0;
  for (double r : fit.residuals) fit.objective += r * r;
  if (!std::isfinite(fit.objective)) {
    fit.failure = "non-finite misfit";
    return fit;
  }
  fit.ok = true;
  fit.failure.clear();
  return fit;
}

double CombineObjective(const std::vector<ConditionFit>& fits, const ObjectiveOptions& options) {
  TRIAXCAL_CHECK(!fits.empty());
  double sum = 0.0;
  for (const ConditionFit& fit : fits) {
    if (!fit.ok) return options.failure_penalty;
    sum += fit.objective;
  }
  return sum / static_cast<double>(fits.size());
}

}  // namespace triaxcal::calibrate
