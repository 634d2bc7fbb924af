#include "calibrate/fit/identifiability.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// An eigenvalue of the scaled J^T J below this fraction of the largest counts as zero: the
// direction is then determined only at the level of round-off in the residuals (~1e-16 relative)
// amplified by 1e6 at most, well below any DEM noise.
constexpr double kSingularEigenvalueFraction = 1e-12;
// A parameter takes part in a null direction when its share of the eigenvector is at least this.
constexpr double kNullDirectionShare = 0.3;

using Matrix = std::vector<std::vector<double>>;

// Column j of an m x p matrix, and dot products of columns.
double ColumnDot(const Matrix& a, std::size_t j, std::size_t k) {
  double sum = 0.0;
  for (const std::vector<double>& row : a) sum += row[j] * row[k];
  return sum;
}

// Eigen-decomposition of a small symmetric matrix by cyclic Jacobi rotations (Golub & Van Loan,
// "Matrix Computations", 4th ed., sec. 8.5): a = V diag(lambda) V^T, eigenvalues ascending,
// eigenvectors in the columns of V. Quadratic convergence; the matrices here are p x p with p the
// number of calibrated parameters (a handful).
void SymmetricEigen(Matrix a, std::vector<double>* lambda, Matrix* vectors) {
  const std::size_t n = a.size();
  Matrix v(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i) v[i][i] = 1.0;
  constexpr int kMaxSweeps = 100;  // converges in < 10 for n <= 10
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    double off = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) (i == j ? scale : off) += a[i][j] * a[i][j];
    }
    if (off <= 1e-30 * scale || off == 0.0) break;
    for (std::size_t p = 0; p + 1 < n; ++p) {
      for (std::size_t q = p + 1; q < n; ++q) {
        if (a[p][q] == 0.0) continue;
        // Rotation that zeroes a[p][q] (G&VL Algorithm 8.5.1, sym.schur2).
        const double tau = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (tau >= 0.0 ? 1.0 : -1.0) / (std::fabs(tau) + std::sqrt(1.0 + tau * tau));
        const double c = 1.0 / std::sqrt(1.0 + t * t), s = t * c;
        for (std::size_t k = 0; k < n; ++k) {  // a = a J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (std::size_t k = 0; k < n; ++k) {  // a = J^T a
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (std::size_t k = 0; k < n; ++k) {  // V = V J
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
    }
  }
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t x, std::size_t y) { return a[x][x] < a[y][y]; });
  lambda->assign(n, 0.0);
  vectors->assign(n, std::vector<double>(n, 0.0));
  for (std::size_t e = 0; e < n; ++e) {
    (*lambda)[e] = a[order[e]][order[e]];
    for (std::size_t k = 0; k < n; ++k) (*vectors)[k][e] = v[k][order[e]];
  }
}

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

// Six digits: objectives near a minimum differ in the third.
std::string Precise(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

// Regularised lower incomplete gamma function P(a, x) by its power series (Abramowitz & Stegun
// 6.5.29), which converges for every x; the quantiles used here lie near or below the mean, where
// it needs few terms.
double LowerRegularisedGamma(double a, double x) {
  if (x <= 0.0) return 0.0;
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < 100000 && term > sum * 1e-17; ++n) {
    term *= x / (a + n);
    sum += term;
  }
  return std::min(1.0, sum * std::exp(-x + a * std::log(x) - std::lgamma(a)));
}

}  // namespace

void IdentifiabilityOptions::Validate() const {
  if (!(relative_step > 0.0 && relative_step <= 0.5)) {
    throw ConfigError("identifiability.relative_step = " + FormatValue(relative_step) +
                      ": must be in (0, 0.5]");
  }
  for (std::size_t i = 0; i < scatter_seeds.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (scatter_seeds[j] == scatter_seeds[i]) {
        throw ConfigError("identifiability.scatter_seeds[" + std::to_string(i) +
                          "] = " + std::to_string(scatter_seeds[i]) + ": repeats scatter_seeds[" +
                          std::to_string(j) + "]");
      }
    }
  }
  if (!(correlation_threshold > 0.0 && correlation_threshold < 1.0)) {
    throw ConfigError("identifiability.correlation_threshold = " +
                      FormatValue(correlation_threshold) + ": must be in (0, 1)");
  }
  RequireNonNegative("identifiability.min_output_sensitivity", min_output_sensitivity);
  RequirePositive("identifiability.max_relative_uncertainty", max_relative_uncertainty);
  if (better_neighbour_continuations < 0 || better_neighbour_continuations > 20) {
    throw ConfigError("identifiability.better_neighbour_continuations = " +
                      std::to_string(better_neighbour_continuations) +
                      ": must be an integer in [0, 20]");
  }
}

void AddFlag(ParameterIdentifiability* parameter, const std::string& flag,
             const std::string& reason) {
  parameter->identifiable = false;
  parameter->flags.push_back(flag);
  parameter->reasons.push_back(reason);
}

std::string FlagNotAtMinimum(const std::string& parameter, double value, double objective,
                             double best, IdentifiabilityResult* analysis) {
  const std::string sentence = "the finite-difference point " + parameter + " = " + Precise(value) +
                               " has a lower objective (" + Precise(objective) +
                               ") than the optimum (" + Precise(best) +
                               "): the optimiser stopped short of the minimum";
  for (ParameterIdentifiability& par : analysis->parameters) {
    if (par.name != parameter) continue;
    if (std::find(par.flags.begin(), par.flags.end(), "not_at_minimum") != par.flags.end()) break;
    AddFlag(&par, "not_at_minimum",
            sentence +
                " along it, so the value is not the best fit and the standard errors "
                "(which assume a minimum) do not bound its error; continue the search "
                "(a larger budget, optimizer.local_restarts, "
                "identifiability.better_neighbour_continuations, a global phase)");
  }
  return sentence;
}

std::optional<double> StandardErrorsFrom(const ParameterIdentifiability& parameter, double v) {
  const double gn = parameter.standard_error.value_or(0.0);
  const double scatter = parameter.scatter_standard_error.value_or(0.0);
  const double combined = std::sqrt(gn * gn + scatter * scatter);
  if (!(combined > 0.0) || !std::isfinite(combined)) return std::nullopt;
  return std::fabs(parameter.value - v) / combined;
}

double ChiSquaredQuantile(double p, int k) {
  TRIAXCAL_CHECK(p > 0.0 && p < 1.0 && k >= 1);
  // Bisection on the distribution function P(k/2, x/2), which increases with x.
  double lo = 0.0, hi = k + 40.0 * std::sqrt(2.0 * k) + 100.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (LowerRegularisedGamma(0.5 * k, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

IdentifiabilityResult AnalyseIdentifiability(const IdentifiabilityInput& input,
                                             const IdentifiabilityOptions& options) {
  const std::size_t p = input.parameters.size();
  const std::size_t m = input.residuals.size();
  TRIAXCAL_CHECK(input.values.size() == p && input.scales.size() == p);
  TRIAXCAL_CHECK(input.jacobian.size() == m);
  TRIAXCAL_CHECK(input.unavailable_reason.size() == p);
  TRIAXCAL_CHECK(input.calibration_packings >= 1 && input.reference_samples >= 1);
  TRIAXCAL_CHECK(input.output_sensitivity.size() == input.outputs.size());
  for (const auto& row : input.jacobian) TRIAXCAL_CHECK(row.size() == p);
  for (const auto& row : input.output_sensitivity) TRIAXCAL_CHECK(row.size() == p);

  IdentifiabilityResult result;
  result.residuals = static_cast<int>(m);
  result.sensitivity_correlation.assign(p, std::vector<double>(p, kNaN));
  result.parameter_correlation.assign(p, std::vector<double>(p, kNaN));
  double ssr = 0.0;
  for (double r : input.residuals) ssr += r * r;
  result.residual_variance =
      ssr / std::max<double>(1.0, static_cast<double>(m) - static_cast<double>(p));

  const Matrix& jacobian = input.jacobian;
  auto column_finite = [&](std::size_t j) {
    for (const std::vector<double>& row : jacobian) {
      if (!std::isfinite(row[j])) return false;
    }
    return true;
  };

  // Per parameter: availability, sensitivities, insensitivity.
  std::vector<bool> keep(p, false);
  for (std::size_t j = 0; j < p; ++j) {
    ParameterIdentifiability par;
    par.name = input.parameters[j];
    par.value = input.values[j];
    const bool available = input.unavailable_reason[j].empty() && column_finite(j);
    if (!available) {
      AddFlag(&par, "unavailable",
              input.unavailable_reason[j].empty() ? "the finite differences are not finite"
                                                  : input.unavailable_reason[j]);
      result.parameters.push_back(par);
      continue;
    }
    par.sensitivity_norm = std::sqrt(ColumnDot(jacobian, j, j));
    for (std::size_t i = 0; i < input.outputs.size(); ++i) {
      const double s = std::fabs(input.output_sensitivity[i][j]);
      if (std::isfinite(s) && s > par.largest_output_sensitivity) {
        par.largest_output_sensitivity = s;
        par.most_sensitive_output = input.outputs[i];
      }
    }
    if (par.sensitivity_norm == 0.0 ||
        par.largest_output_sensitivity < options.min_output_sensitivity) {
      AddFlag(&par, "insensitive",
              par.sensitivity_norm == 0.0
                  ? "no output changes at all when " + par.name + " changes by +-" +
                        Number(100.0 * options.relative_step) + " %"
                  : "the largest normalised sensitivity of any output to " + par.name + " is " +
                        Number(par.largest_output_sensitivity) + " (" + par.most_sensitive_output +
                        "), below " + Number(options.min_output_sensitivity) +
                        ": the data barely see this parameter");
    }
    keep[j] = par.sensitivity_norm > 0.0;
    result.parameters.push_back(par);
  }

  // Cosine similarity of the available columns.
  for (std::size_t a = 0; a < p; ++a) {
    for (std::size_t b = 0; b < p; ++b) {
      if (!keep[a] || !keep[b]) continue;
      result.sensitivity_correlation[a][b] =
          ColumnDot(jacobian, a, b) /
          std::sqrt(ColumnDot(jacobian, a, a) * ColumnDot(jacobian, b, b));
    }
  }

  // Gauss-Newton covariance over the kept parameters, scaled to unit column norms so that the
  // eigenvalue test does not depend on how strongly each parameter acts.
  std::vector<std::size_t> kept;
  for (std::size_t j = 0; j < p; ++j) {
    if (keep[j]) kept.push_back(j);
  }
  if (kept.empty()) {
    result.condition_number = std::numeric_limits<double>::infinity();
    result.note = "no parameter has a usable sensitivity: no covariance";
    return result;
  }
  const std::size_t k = kept.size();
  std::vector<double> norms(k);
  for (std::size_t c = 0; c < k; ++c) norms[c] = std::sqrt(ColumnDot(jacobian, kept[c], kept[c]));
  Matrix normal(k, std::vector<double>(k, 0.0));  // scaled J^T J: unit diagonal
  for (std::size_t a = 0; a < k; ++a) {
    for (std::size_t b = 0; b < k; ++b) {
      normal[a][b] = ColumnDot(jacobian, kept[a], kept[b]) / (norms[a] * norms[b]);
    }
  }
  std::vector<double> lambda;
  Matrix vectors;
  SymmetricEigen(normal, &lambda, &vectors);
  const double largest = lambda[k - 1];
  const double cutoff = kSingularEigenvalueFraction * largest;
  Matrix pseudo_inverse(k, std::vector<double>(k, 0.0));
  std::vector<bool> in_null(k, false);
  bool singular = false;
  for (std::size_t e = 0; e < k; ++e) {
    if (lambda[e] > cutoff) {
      for (std::size_t a = 0; a < k; ++a) {
        for (std::size_t b = 0; b < k; ++b) {
          pseudo_inverse[a][b] += vectors[a][e] * vectors[b][e] / lambda[e];
        }
      }
    } else {
      singular = true;
      for (std::size_t c = 0; c < k; ++c) {
        if (std::fabs(vectors[c][e]) >= kNullDirectionShare) in_null[c] = true;
      }
    }
  }
  result.condition_number =
      singular ? std::numeric_limits<double>::infinity() : largest / std::max(lambda[0], 1e-300);
  // Back to the relative parameters theta / s: J = scaled diag(norms).
  Matrix covariance(k, std::vector<double>(k, 0.0));
  for (std::size_t a = 0; a < k; ++a) {
    for (std::size_t b = 0; b < k; ++b) {
      covariance[a][b] = result.residual_variance * pseudo_inverse[a][b] / (norms[a] * norms[b]);
    }
  }
  // Sample scatter: d(theta / s) = -D^-1 (Js^T Js)^+ Js^T dr, Js = J D^-1 the scaled Jacobian.
  for (const std::vector<double>& shift : input.scatter_residual_shifts) {
    TRIAXCAL_CHECK(shift.size() == m);
    std::vector<double> projected(k, 0.0);  // Js^T dr
    for (std::size_t c = 0; c < k; ++c) {
      for (std::size_t i = 0; i < m; ++i)
        projected[c] += jacobian[i][kept[c]] / norms[c] * shift[i];
    }
    for (std::size_t a = 0; a < k; ++a) {
      double step = 0.0;
      for (std::size_t b = 0; b < k; ++b) step -= pseudo_inverse[a][b] * projected[b];
      result.parameters[kept[a]].scatter_shifts.push_back(step / norms[a] * input.scales[kept[a]]);
    }
  }
  // Each shift compares one packing with the mean of the calibration's Nc; the fit's error is
  // against a reference of Nr samples (see the header): scale the RMS to that.
  const double nc = input.calibration_packings, nr = input.reference_samples;
  const double averaging = std::sqrt((1.0 / nr + 1.0 / nc) / (1.0 + 1.0 / nc));
  result.calibration_packings = input.calibration_packings;
  result.reference_samples = input.reference_samples;
  result.scatter_averaging_factor = averaging;
  for (std::size_t a = 0; a < k; ++a) {
    ParameterIdentifiability& par = result.parameters[kept[a]];
    if (par.scatter_shifts.empty() || in_null[a]) continue;
    double sum = 0.0;
    for (double shift : par.scatter_shifts) sum += shift * shift;
    const int seeds = static_cast<int>(par.scatter_shifts.size());
    par.scatter_standard_error = std::sqrt(sum / seeds) * averaging;
    par.scatter_standard_error_upper90 =
        *par.scatter_standard_error * std::sqrt(seeds / ChiSquaredQuantile(0.10, seeds));
    if (par.value != 0.0) {
      par.relative_scatter_standard_error = *par.scatter_standard_error / std::fabs(par.value);
    }
  }
  for (std::size_t a = 0; a < k; ++a) {
    ParameterIdentifiability& par = result.parameters[kept[a]];
    if (in_null[a]) {
      AddFlag(&par, "singular",
              "J^T J is singular in a direction " + par.name +
                  " takes part in: some combination of the parameters leaves every output "
                  "unchanged");
      continue;
    }
    const double relative = std::sqrt(std::max(0.0, covariance[a][a]));
    par.standard_error = relative * input.scales[kept[a]];
    if (par.value != 0.0) par.relative_standard_error = *par.standard_error / std::fabs(par.value);
    if (par.relative_standard_error &&
        *par.relative_standard_error > options.max_relative_uncertainty) {
      AddFlag(&par, "uncertain",
              "relative standard error " + Number(100.0 * *par.relative_standard_error) +
                  " % (Gauss-Newton) exceeds " + Number(100.0 * options.max_relative_uncertainty) +
                  " %");
    } else if (par.relative_scatter_standard_error &&
               *par.scatter_standard_error_upper90 / std::fabs(par.value) >
                   options.max_relative_uncertainty) {
      // Judged by the 90 % upper bound, not the estimate: from a few seeds the RMS is itself
      // rough (from two, a tenth of the time more than 3 times too small), and a parameter is
      // called identifiable only if the data bound it with that confidence. (A paper-size twin
      // with 5 kN bonds had friction off by 48 % at an estimate of 18 %, bound 54 %.)
      AddFlag(&par, "uncertain",
              "sample-to-sample scatter would move it by " +
                  Number(100.0 * *par.relative_scatter_standard_error) +
                  " % (sample-scatter standard error from " +
                  std::to_string(par.scatter_shifts.size()) + " seeds), up to " +
                  Number(100.0 * *par.scatter_standard_error_upper90 / std::fabs(par.value)) +
                  " % (its 90 % upper bound), more than " +
                  Number(100.0 * options.max_relative_uncertainty) +
                  " %: the data determine it less well than the sample-to-sample scatter of the "
                  "simulation allows");
    }
  }
  for (std::size_t a = 0; a < k; ++a) {
    for (std::size_t b = 0; b < k; ++b) {
      if (in_null[a] || in_null[b]) continue;
      const double denominator = std::sqrt(covariance[a][a] * covariance[b][b]);
      result.parameter_correlation[kept[a]][kept[b]] =
          denominator > 0.0 ? covariance[a][b] / denominator : kNaN;
    }
  }
  for (std::size_t a = 0; a < k; ++a) {
    ParameterIdentifiability& par = result.parameters[kept[a]];
    for (std::size_t b = 0; b < k; ++b) {
      if (a == b) continue;
      const double rho = result.parameter_correlation[kept[a]][kept[b]];
      if (std::isfinite(rho) && std::fabs(rho) >= options.correlation_threshold) {
        AddFlag(&par, "trade_off",
                "trades off with " + input.parameters[kept[b]] + " (correlation " + Number(rho) +
                    "): the data determine a combination of the two better than each");
      }
    }
  }
  result.note =
      "Gauss-Newton covariance sigma^2 (J^T J)^-1 over " + std::to_string(kept.size()) +
      " parameters and " + std::to_string(m) +
      " residuals; residuals along a curve are correlated, so the standard errors are local and "
      "optimistic";
  return result;
}

std::optional<std::string> DiagnoseBondStrength(const std::vector<BondActivity>& activity,
                                                double tensile_strength_N,
                                                double shear_strength_N) {
  long installed = 0, broken = 0;
  double tension = 0.0, shear = 0.0, normal = 0.0;
  for (const BondActivity& a : activity) {
    installed += a.bonds_installed;
    broken += a.broken_tensile + a.broken_shear;
    tension = std::max(tension, a.max_bond_tension_N);
    shear = std::max(shear, a.max_bond_shear_N);
    normal = std::max(normal, a.max_normal_force_N);
  }
  if (broken > 0) return std::nullopt;
  if (installed == 0) {
    return std::string(
        "no bond was installed in any condition (no contact within the bond "
        "gap), so the bond strength has no effect on the curves");
  }
  const double largest = std::max(tension, shear);
  std::string reason = "no bond broke in any condition (" + std::to_string(installed) +
                       " bonds installed over the conditions, 0 broken, at the optimum and its "
                       "finite-difference neighbours): the largest bond tension seen was " +
                       Number(tension) + " N and the largest bond shear force " + Number(shear) +
                       " N (largest compressive contact force " + Number(normal) +
                       " N), against strengths of " + Number(tensile_strength_N) +
                       " N (tensile) and " + Number(shear_strength_N) + " N (shear)";
  if (largest > 0.0) {
    reason +=
        ", " + Number(std::min(tensile_strength_N, shear_strength_N) / largest) + " times larger";
  }
  reason +=
      ". Any strength above these forces gives the same curves, so the data cannot "
      "determine it";
  return reason;
}

}  // namespace triaxcal::calibrate
