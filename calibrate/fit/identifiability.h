// How well the data determine each calibrated parameter, at the optimum.
//
// Inputs come from finite differences of the calibration objective's residuals r (whose squares
// sum to the objective; calibrate/fit/objective.h) around the optimum theta*:
//   J_ij = dr_i / d theta_j * s_j,   s_j = theta*_j (or the bound width where theta*_j = 0),
// i.e. the change of residual i per relative change of parameter j, and the same for named
// outputs y (peak, strain at peak, modulus, ... per condition), normalised by the reference's
// value of that output:  S_ij = dy_i / d theta_j * s_j / |y_ref,i|  (an elasticity).
//
// From J, the Gauss-Newton approximation of the objective's curvature (Bates & Watts 1988,
// "Nonlinear Regression Analysis", ch. 2):
//   sigma^2 = sum r^2 / max(1, m - p)             (m residuals, p parameters)
//   Cov(theta / s) = sigma^2 (J^T J)^-1,  standard error of theta_j = s_j sqrt(Cov_jj),
//   parameter correlation  Cov_jk / sqrt(Cov_jj Cov_kk).
// The residuals along one curve are correlated, so m overstates the independent data and the
// standard errors are optimistic: read them as the local, linearised uncertainty.
//
// Sample scatter. With common random numbers the fit is made on one set of packings; another set
// (another seed) shifts every residual by dr_k, systematically along whole curves, which
// sigma^2 above does not see. The shift it would cause in the fit is, linearised,
//   d(theta / s)_k = -(J^T J)^-1 J^T dr_k,
// and the scatter standard error of theta_j is s_j sqrt(mean_k d(theta_j / s_j)_k^2) over the
// extra seeds (IdentifiabilityOptions::scatter_seeds, simulated at the optimum). In a twin
// experiment the reference itself is such another sample, so this is the size of error to expect.
// With k seeds that RMS is itself a rough estimate (k = 2 by default): if the shifts are normal
// with mean 0 and standard deviation sigma, k RMS^2 / sigma^2 is chi-squared with k degrees of
// freedom, so sigma < RMS sqrt(k / chi2_k(0.10)) with 90 % confidence
// (scatter_standard_error_upper90; for k = 2 the bound is 3.1 times the RMS, for k = 6 1.6
// times). Approximate: every shift also carries the calibration packing's own deviation, an
// offset common to all seeds, so the shifts are not quite independent.
// Averaged packings. When the calibration's curves are the mean over Nc packings
// (objective.packing_seeds) and each reference curve the mean over Nr samples (a twin's
// synthetic_reference seeds; Nr = 1 for a lab test, one specimen, whose own scatter is taken to
// be a packing's), a shift compares one packing with the mean of Nc and has variance
// sigma^2 (1 + 1/Nc) for a per-packing scatter sigma, while the fit's error against the
// reference has variance sigma^2 (1/Nr + 1/Nc). The RMS is scaled by
// sqrt((1/Nr + 1/Nc) / (1 + 1/Nc)): 1 when Nr = 1 (every lab fit, and a twin with one reference
// seed), 0.82 for Nr = Nc = 2, 0.47 for Nr = Nc = 8.
//
// Flags (a parameter may carry several; any flag makes it "not identifiable"):
//   insensitive     no output changes by min_output_sensitivity per unit relative change, or
//                   the parameter's column of J is zero (the data cannot see it);
//   trade_off       |parameter correlation| with another >= correlation_threshold (the data
//                   determine a combination, not each);
//   uncertain       relative Gauss-Newton standard error > max_relative_uncertainty, or the
//                   90 % upper bound of the relative sample-scatter one is (from few seeds the
//                   scatter estimate is rough: a parameter counts as determined only if the
//                   bound is below);
//   singular        J^T J is singular in a direction this parameter takes part in;
//   bond_never_breaks  (added by the calibration from the simulations' force statistics; see
//                   DiagnoseBondStrength)
//   at_bound        (added by the calibration) the optimum lies on one of the parameter's bounds;
//   unavailable     a finite-difference simulation failed, so no sensitivity could be formed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace triaxcal::calibrate {

struct IdentifiabilityOptions {
  // Run the analysis after the optimisation (2 simulations of every candidate per parameter).
  bool enabled = true;
  // Finite-difference step: theta (1 +- relative_step) (log-scaled: theta exp(+-relative_step)),
  // one-sided at a bound. 5 % is large enough to rise above the objective's DEM noise and small
  // enough to stay near-linear.
  double relative_step = 0.05;
  // |parameter correlation| at or above this flags a trade-off. 0.9: the data then pin the
  // combination at least sqrt(1 / (1 - 0.9^2)) = 2.3 times better than either parameter alone.
  double correlation_threshold = 0.9;
  // Largest |S_ij| below this flags the parameter insensitive: a 1 % change then moves no output
  // by more than 0.01 % of its reference value.
  double min_output_sensitivity = 0.01;
  // Relative standard error above this flags the parameter uncertain: a parameter known only to
  // +-25 % (one standard error) is not calibrated in any useful sense.
  double max_relative_uncertainty = 0.25;
  // Packing seeds at which the optimum is simulated again for the sample-scatter uncertainty
  // (one evaluation and one set of packings each). Must differ from the calibration's seed (and,
  // in a twin, from the reference's). The job parser fills two by default.
  std::vector<std::uint64_t> scatter_seeds;
  // A finite-difference point that scores below the optimum by more than the optimiser's
  // relative f tolerance shows that the search stopped short of the minimum. The local phase is
  // then run again from the best such point (with its own max_evaluations budget and restarts)
  // and the differences are taken again at the new optimum, at most this many times (never
  // after optimizer.stop_value was reached); 0 only reports the better point (flag
  // not_at_minimum). On the paper-size breaking-bond twin Levenberg-Marquardt stopped twice at
  // kn/ks 1.68 while the difference point at -5 % scored 5 % lower; one continuation took the
  // objective from 0.00204 to 0.00160, below the truth's (experiments/table2/results/
  // history.csv, rows twin_breaking_bonds_lm_limit08_avg2 and ..._continued).
  int better_neighbour_continuations = 2;

  // Throws ConfigError naming "identifiability.<field>", the value and the rule.
  void Validate() const;
};

struct IdentifiabilityInput {
  std::vector<std::string> parameters;  // free parameter names (p)
  std::vector<double> values;           // theta*, physical
  std::vector<double> scales;           // s_j > 0
  std::vector<double> residuals;        // r(theta*), m
  // m x p (row-major by residual). A column of NaN marks a parameter whose finite difference
  // could not be formed; `unavailable_reason[j]` then says why.
  std::vector<std::vector<double>> jacobian;
  std::vector<std::string> unavailable_reason;          // p entries, empty where available
  std::vector<std::string> outputs;                     // q output names
  std::vector<std::vector<double>> output_sensitivity;  // q x p, S_ij (NaN where unavailable)
  // dr_k: residuals at the optimum with another packing seed minus those with the calibration's
  // (each of size m); empty when no extra seed was simulated.
  std::vector<std::vector<double>> scatter_residual_shifts;
  // Nc, packings the calibration's curves average, and Nr, samples each reference curve
  // averages (see the file comment); both >= 1.
  int calibration_packings = 1;
  int reference_samples = 1;
};

struct ParameterIdentifiability {
  std::string name;
  double value = 0.0;
  // ||J_j||: root-sum-square change of the residuals per unit relative change.
  double sensitivity_norm = 0.0;
  // max_i |S_ij| and the output where it occurs.
  double largest_output_sensitivity = 0.0;
  std::string most_sensitive_output;
  std::optional<double> standard_error;           // Gauss-Newton, physical units
  std::optional<double> relative_standard_error;  // standard_error / |value|
  // From the sample scatter (physical units; scaled for averaged packings, see the file
  // comment), and the shift each extra seed would cause (unscaled).
  std::optional<double> scatter_standard_error;
  std::optional<double> relative_scatter_standard_error;
  // One-sided 90 % upper confidence bound on the scatter standard error from the number of
  // seeds (see the file comment), physical units.
  std::optional<double> scatter_standard_error_upper90;
  std::vector<double> scatter_shifts;
  bool identifiable = true;
  std::vector<std::string> flags;    // "insensitive", "trade_off", ...
  std::vector<std::string> reasons;  // one sentence per flag, same order
};

// The p-quantile of the chi-squared distribution with k >= 1 degrees of freedom, 0 < p < 1
// (relative accuracy ~1e-10).
double ChiSquaredQuantile(double p, int k);

struct IdentifiabilityResult {
  std::vector<ParameterIdentifiability> parameters;
  // Cosine similarity of the columns of J (p x p; NaN where a column is zero or unavailable):
  // +-1 means two parameters change the residuals in the same pattern.
  std::vector<std::vector<double>> sensitivity_correlation;
  // From the Gauss-Newton covariance (p x p; NaN where a parameter was left out of it).
  std::vector<std::vector<double>> parameter_correlation;
  double residual_variance = 0.0;  // sigma^2
  int residuals = 0;               // m
  // Ratio of the largest to the smallest eigenvalue of the scaled J^T J over the parameters kept
  // in the covariance; +inf if singular.
  double condition_number = 0.0;
  // Nc, Nr and the factor sqrt((1/Nr + 1/Nc) / (1 + 1/Nc)) the scatter errors carry.
  int calibration_packings = 1;
  int reference_samples = 1;
  double scatter_averaging_factor = 1.0;
  std::string note;
};

// Adds a flag with its reason to a parameter and marks it not identifiable.
void AddFlag(ParameterIdentifiability* parameter, const std::string& flag,
             const std::string& reason);

// A finite-difference point of `parameter` (at `value`) that scored `objective` below the
// optimum's `best`: the optimiser stopped short along it. Flags the parameter `not_at_minimum`
// (once): its value is not the best fit, and its linearised standard errors, which assume a
// minimum, do not bound its error. Returns the sentence for the report's notes.
std::string FlagNotAtMinimum(const std::string& parameter, double value, double objective,
                             double best, IdentifiabilityResult* analysis);

// |value - v| in standard errors: the Gauss-Newton and the scatter one combined as
// independent, sqrt(se^2 + scatter^2) (either alone where the other is missing); none when
// neither is available or both are 0. A twin compares its fit with the truth so (a value far
// above 3 says the report's uncertainty understates the parameter's error).
std::optional<double> StandardErrorsFrom(const ParameterIdentifiability& parameter, double v);

// The analysis described in the file comment. Sizes must agree (checked).
IdentifiabilityResult AnalyseIdentifiability(const IdentifiabilityInput& input,
                                             const IdentifiabilityOptions& options);

// What the simulations of one condition saw of the bonds.
struct BondActivity {
  std::string condition;
  long bonds_installed = 0;
  long broken_tensile = 0;
  long broken_shear = 0;
  // Largest tension and largest shear force carried by an intact bond, N, over the sampled
  // states (calibrate/fit/calibration.h: several strains per test).
  double max_bond_tension_N = 0.0;
  double max_bond_shear_N = 0.0;
  // Largest compressive normal force and largest shear force of any contact, N: the scale of
  // the contact forces.
  double max_normal_force_N = 0.0;
  double max_shear_force_N = 0.0;
};

// If no bond broke in any condition (at the optimum and its finite-difference neighbours), the
// reason the bond strength cannot be determined, naming the largest forces and how far below
// the strengths they stay; otherwise nothing. Tensile and shear strengths in N.
std::optional<std::string> DiagnoseBondStrength(const std::vector<BondActivity>& activity,
                                                double tensile_strength_N, double shear_strength_N);

}  // namespace triaxcal::calibrate
