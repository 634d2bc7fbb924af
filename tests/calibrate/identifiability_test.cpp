// Tests of calibrate/identifiability: the Gauss-Newton covariance and correlations against hand
// calculations, and each flag on a Jacobian built to trigger it.
#include "calibrate/fit/identifiability.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

// A 2 x 2 inverse and a few square roots: round-off only.
constexpr double kTight = 1e-10;

IdentifiabilityInput TwoParameters(const std::vector<std::vector<double>>& jacobian,
                                   const std::vector<double>& residuals) {
  IdentifiabilityInput in;
  in.parameters = {"friction", "kn_N_per_m"};
  in.values = {2.0, 6e4};
  in.scales = {2.0, 6e4};
  in.residuals = residuals;
  in.jacobian = jacobian;
  in.unavailable_reason = {"", ""};
  in.outputs = {"a:peak_kPa", "a:modulus_MPa"};
  in.output_sensitivity = {{1.0, 0.2}, {0.1, 0.9}};
  return in;
}

// Two scatter seeds that each shift the residuals by dr = -J d, d = (0.1, -0.05): a shift that
// moves the least-squares fit by exactly d (relative units), i.e. friction by 0.2 (10 %) and kn
// by 3,000 N/m (5 %). Small residuals: the Gauss-Newton errors (0.2 % and 0.1 %) stay below
// every threshold.
IdentifiabilityInput ScatteredFit() {
  const std::vector<std::vector<double>> j = {{1, 0}, {0, 2}, {1, 1}};
  IdentifiabilityInput in = TwoParameters(j, {0.001, -0.002, 0.001});
  const double d[] = {0.1, -0.05};
  std::vector<double> shift(3);
  for (int i = 0; i < 3; ++i) shift[i] = -(j[i][0] * d[0] + j[i][1] * d[1]);
  in.scatter_residual_shifts = {shift, shift};
  return in;
}

bool HasFlag(const ParameterIdentifiability& p, const std::string& flag) {
  for (const std::string& f : p.flags) {
    if (f == flag) return true;
  }
  return false;
}

TEST_CASE("the Gauss-Newton covariance matches a hand calculation",
          "[calibrate][identifiability]") {
  // J = [[1, 0], [0, 2], [1, 1]], r = [0.1, -0.2, 0.1]:
  //   sigma^2 = 0.06 / (3 - 2); J^T J = [[2, 1], [1, 5]], inverse [[5, -1], [-1, 2]] / 9.
  const IdentifiabilityResult result = AnalyseIdentifiability(
      TwoParameters({{1, 0}, {0, 2}, {1, 1}}, {0.1, -0.2, 0.1}), IdentifiabilityOptions());
  CHECK(result.residual_variance == Approx(0.06).epsilon(kTight));
  CHECK(result.residuals == 3);
  const ParameterIdentifiability& mu = result.parameters[0];
  const ParameterIdentifiability& kn = result.parameters[1];
  CHECK(*mu.relative_standard_error == Approx(std::sqrt(0.06 * 5.0 / 9.0)).epsilon(kTight));
  CHECK(*mu.standard_error == Approx(2.0 * std::sqrt(0.06 * 5.0 / 9.0)).epsilon(kTight));
  CHECK(*kn.standard_error == Approx(6e4 * std::sqrt(0.06 * 2.0 / 9.0)).epsilon(kTight));
  CHECK(result.parameter_correlation[0][1] == Approx(-1.0 / std::sqrt(10.0)).epsilon(kTight));
  CHECK(result.parameter_correlation[0][0] == Approx(1.0).epsilon(kTight));
  CHECK(result.sensitivity_correlation[0][1] == Approx(1.0 / std::sqrt(10.0)).epsilon(kTight));
  CHECK(mu.sensitivity_norm == Approx(std::sqrt(2.0)).epsilon(kTight));
  CHECK(mu.largest_output_sensitivity == 1.0);
  CHECK(mu.most_sensitive_output == "a:peak_kPa");
  CHECK(mu.identifiable);
  CHECK(kn.identifiable);
  CHECK(std::isfinite(result.condition_number));
}

TEST_CASE("chi-squared quantiles match tabulated values", "[calibrate][identifiability]") {
  // Closed forms where they exist: k = 2 is exponential, x = -2 ln(1 - p).
  CHECK(ChiSquaredQuantile(0.10, 2) == Approx(-2.0 * std::log(0.9)).epsilon(1e-9));
  CHECK(ChiSquaredQuantile(0.95, 2) == Approx(-2.0 * std::log(0.05)).epsilon(1e-9));
  // Tabulated (Abramowitz & Stegun table 26.8, 4-5 significant figures).
  CHECK(ChiSquaredQuantile(0.10, 1) == Approx(0.01579).epsilon(1e-3));
  CHECK(ChiSquaredQuantile(0.10, 6) == Approx(2.2041).epsilon(1e-4));
  CHECK(ChiSquaredQuantile(0.10, 10) == Approx(4.8652).epsilon(1e-4));
  CHECK(ChiSquaredQuantile(0.50, 1) == Approx(0.45494).epsilon(1e-4));
  CHECK(ChiSquaredQuantile(0.95, 10) == Approx(18.307).epsilon(1e-4));
}

TEST_CASE("the sample-scatter error is the fit's linearised shift",
          "[calibrate][identifiability]") {
  IdentifiabilityInput in = ScatteredFit();
  const IdentifiabilityResult result = AnalyseIdentifiability(in, IdentifiabilityOptions());
  const ParameterIdentifiability& mu = result.parameters[0];
  const ParameterIdentifiability& kn = result.parameters[1];
  REQUIRE(mu.scatter_shifts.size() == 2);
  CHECK(mu.scatter_shifts[0] == Approx(0.1 * 2.0).epsilon(kTight));
  CHECK(kn.scatter_shifts[1] == Approx(-0.05 * 6e4).epsilon(kTight));
  CHECK(*mu.scatter_standard_error == Approx(0.2).epsilon(kTight));
  CHECK(*kn.relative_scatter_standard_error == Approx(0.05).epsilon(kTight));
  // Two seeds: the 90 % bound is RMS sqrt(2 / chi2_2(0.10)), chi2_2(0.10) = -2 ln 0.9 exactly.
  CHECK(*mu.scatter_standard_error_upper90 ==
        Approx(0.2 * std::sqrt(2.0 / (-2.0 * std::log(0.9)))).epsilon(1e-8));
  // The flag goes by the 90 % bound (3.08 times the RMS from two seeds): friction's 10 % has a
  // bound of 31 %, above the default 25 %, so it is flagged; kn's 5 % (bound 15 %) is not.
  CHECK(HasFlag(mu, "uncertain"));
  CHECK(mu.reasons.back().find("sample-to-sample scatter would move it by 10 % "
                               "(sample-scatter standard error from 2 seeds), up to 30.8") == 0);
  CHECK(kn.identifiable);
  // With a threshold above friction's bound, nothing is flagged.
  IdentifiabilityOptions lenient;
  lenient.max_relative_uncertainty = 0.35;
  const IdentifiabilityResult accepted = AnalyseIdentifiability(in, lenient);
  CHECK(accepted.parameters[0].identifiable);
  CHECK(accepted.parameters[1].identifiable);
}

TEST_CASE("averaged packings scale the sample-scatter error to the fit's",
          "[calibrate][identifiability]") {
  // The same shifts as above (friction 0.2 = 10 %, kn 5 %), now from a fit averaging Nc = 2
  // packings against references of Nr = 2 samples: a shift (one packing against the mean of 2)
  // has variance sigma^2 (1 + 1/2), the fit's error sigma^2 (1/2 + 1/2), so the errors are
  // sqrt(1 / 1.5) = 0.816 of the shifts' RMS; the shifts themselves are reported unscaled.
  IdentifiabilityInput in = ScatteredFit();
  in.calibration_packings = 2;
  in.reference_samples = 2;
  const double factor = std::sqrt(1.0 / 1.5);
  const IdentifiabilityResult result = AnalyseIdentifiability(in, IdentifiabilityOptions());
  const ParameterIdentifiability& mu = result.parameters[0];
  CHECK(result.scatter_averaging_factor == Approx(factor).epsilon(kTight));
  CHECK(mu.scatter_shifts[0] == Approx(0.2).epsilon(kTight));
  CHECK(*mu.scatter_standard_error == Approx(0.2 * factor).epsilon(kTight));
  CHECK(*mu.relative_scatter_standard_error == Approx(0.1 * factor).epsilon(kTight));
  CHECK(*mu.scatter_standard_error_upper90 ==
        Approx(0.2 * factor * std::sqrt(2.0 / (-2.0 * std::log(0.9)))).epsilon(1e-8));
  // Friction's bound falls from 30.8 % to 25.1 %: still flagged at 25 %; at 26 % no longer.
  CHECK(HasFlag(mu, "uncertain"));
  IdentifiabilityOptions at26;
  at26.max_relative_uncertainty = 0.26;
  CHECK(AnalyseIdentifiability(in, at26).parameters[0].identifiable);
  // A lab fit (Nr = 1) keeps the shifts' RMS whatever Nc: one specimen scatters like a packing.
  in.reference_samples = 1;
  in.calibration_packings = 4;
  const IdentifiabilityResult lab = AnalyseIdentifiability(in, IdentifiabilityOptions());
  CHECK(*lab.parameters[0].scatter_standard_error == Approx(0.2).epsilon(kTight));
}

TEST_CASE("nearly proportional sensitivities are flagged as a trade-off",
          "[calibrate][identifiability]") {
  const IdentifiabilityResult result = AnalyseIdentifiability(
      TwoParameters({{1, 1.01}, {1, 0.99}, {1, 1}}, {0.01, -0.01, 0.0}), IdentifiabilityOptions());
  for (const ParameterIdentifiability& p : result.parameters) {
    CHECK(HasFlag(p, "trade_off"));
    CHECK_FALSE(p.identifiable);
  }
  CHECK(result.parameter_correlation[0][1] < -0.99);
  bool named = false;
  for (const std::string& reason : result.parameters[0].reasons) {
    named |= reason.find("trades off with kn_N_per_m (correlation -1)") == 0;
  }
  CHECK(named);
}

TEST_CASE("exactly proportional sensitivities make J^T J singular",
          "[calibrate][identifiability]") {
  const IdentifiabilityResult result = AnalyseIdentifiability(
      TwoParameters({{1, 2}, {2, 4}, {3, 6}}, {0.01, -0.01, 0.0}), IdentifiabilityOptions());
  CHECK(std::isinf(result.condition_number));
  for (const ParameterIdentifiability& p : result.parameters) {
    CHECK(HasFlag(p, "singular"));
    CHECK_FALSE(p.standard_error.has_value());
  }
}

TEST_CASE("a parameter no output responds to is insensitive, the other still analysed",
          "[calibrate][identifiability]") {
  IdentifiabilityInput in = TwoParameters({{1, 0}, {0, 0}, {1, 0}}, {0.1, -0.2, 0.1});
  in.output_sensitivity = {{1.0, 0.0}, {0.1, 0.0}};
  const IdentifiabilityResult result = AnalyseIdentifiability(in, IdentifiabilityOptions());
  const ParameterIdentifiability& kn = result.parameters[1];
  CHECK(HasFlag(kn, "insensitive"));
  CHECK(kn.reasons[0] == "no output changes at all when kn_N_per_m changes by +-5 %");
  CHECK_FALSE(kn.standard_error.has_value());
  // The other parameter: sigma^2 = 0.06 / 1, J^T J = [2].
  CHECK(*result.parameters[0].relative_standard_error ==
        Approx(std::sqrt(0.06 / 2.0)).epsilon(kTight));
  CHECK(std::isnan(result.parameter_correlation[0][1]));
}

TEST_CASE("weak output sensitivities and large uncertainties are flagged",
          "[calibrate][identifiability]") {
  IdentifiabilityInput in = TwoParameters({{1, 0}, {0, 1e-3}, {1, 0}}, {0.1, -0.2, 0.1});
  in.output_sensitivity = {{1.0, 0.004}, {0.1, -0.002}};
  const IdentifiabilityResult result = AnalyseIdentifiability(in, IdentifiabilityOptions());
  const ParameterIdentifiability& kn = result.parameters[1];
  CHECK(HasFlag(kn, "insensitive"));
  CHECK(kn.reasons[0] ==
        "the largest normalised sensitivity of any output to kn_N_per_m is 0.004 (a:peak_kPa), "
        "below 0.01: the data barely see this parameter");
  // Its column is small, so its standard error is large: sqrt(0.06) / 1e-3 = 245 (relative).
  CHECK(HasFlag(kn, "uncertain"));
  CHECK(*kn.relative_standard_error == Approx(std::sqrt(0.06) / 1e-3).epsilon(kTight));
}

TEST_CASE("a failed finite difference is reported as unavailable", "[calibrate][identifiability]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  IdentifiabilityInput in = TwoParameters({{1, nan}, {0, nan}, {1, nan}}, {0.1, -0.2, 0.1});
  in.unavailable_reason[1] = "both finite-difference simulations failed";
  const IdentifiabilityResult result = AnalyseIdentifiability(in, IdentifiabilityOptions());
  CHECK(result.parameters[1].flags == std::vector<std::string>({"unavailable"}));
  CHECK(result.parameters[1].reasons[0] == "both finite-difference simulations failed");
  CHECK(result.parameters[0].identifiable);
}

TEST_CASE("a bond that never breaks is diagnosed with the forces and the strength",
          "[calibrate][identifiability]") {
  BondActivity a;
  a.condition = "c100";
  a.bonds_installed = 1200;
  a.max_bond_tension_N = 0.2;
  a.max_bond_shear_N = 0.5;
  a.max_normal_force_N = 2.5;
  const std::optional<std::string> reason = DiagnoseBondStrength({a, a}, 5000.0, 5000.0);
  REQUIRE(reason.has_value());
  CHECK(reason->find("no bond broke in any condition (2400 bonds installed") != std::string::npos);
  CHECK(reason->find("largest bond tension seen was 0.2 N") != std::string::npos);
  CHECK(reason->find("largest bond shear force 0.5 N") != std::string::npos);
  CHECK(reason->find("1e+04 times larger") != std::string::npos);
  a.broken_shear = 3;
  CHECK_FALSE(DiagnoseBondStrength({a}, 5000.0, 5000.0).has_value());
  BondActivity none;
  CHECK(DiagnoseBondStrength({none}, 1.0, 1.0)->find("no bond was installed") == 0);
}

TEST_CASE("a finite-difference point below the optimum flags its parameter not_at_minimum",
          "[calibrate][identifiability]") {
  IdentifiabilityResult analysis;
  analysis.parameters.resize(2);
  analysis.parameters[0].name = "friction";
  analysis.parameters[1].name = "kn_N_per_m";
  const std::string note = FlagNotAtMinimum("friction", 0.303284, 0.00555706, 0.00577817, &analysis);
  CHECK(note ==
        "the finite-difference point friction = 0.303284 has a lower objective (0.00555706) than "
        "the optimum (0.00577817): the optimiser stopped short of the minimum");
  const ParameterIdentifiability& friction = analysis.parameters[0];
  CHECK_FALSE(friction.identifiable);
  REQUIRE(friction.flags == std::vector<std::string>{"not_at_minimum"});
  CHECK_THAT(friction.reasons[0], Catch::StartsWith(note) &&
                                      Catch::Contains("do not bound its error"));
  CHECK(analysis.parameters[1].identifiable);  // the other parameter is left alone
  CHECK(analysis.parameters[1].flags.empty());
  // Both sides below the optimum: one flag, the second sentence still returned for the notes.
  FlagNotAtMinimum("friction", 0.2744, 0.0055, 0.00577817, &analysis);
  CHECK(friction.flags.size() == 1);
}

TEST_CASE("default identifiability options are valid, bad ones are rejected by key",
          "[calibrate][identifiability]") {
  CHECK_NOTHROW(IdentifiabilityOptions().Validate());
  IdentifiabilityOptions o;
  o.relative_step = 0.0;
  CHECK_THROWS_WITH(o.Validate(), "identifiability.relative_step = 0: must be in (0, 0.5]");
  o = IdentifiabilityOptions();
  o.correlation_threshold = 1.0;
  CHECK_THROWS_WITH(o.Validate(), "identifiability.correlation_threshold = 1: must be in (0, 1)");
  o = IdentifiabilityOptions();
  CHECK(o.better_neighbour_continuations == 2);
  o.better_neighbour_continuations = 21;
  CHECK_THROWS_WITH(o.Validate(),
                    "identifiability.better_neighbour_continuations = 21: must be an integer in "
                    "[0, 20]");
}

TEST_CASE("a distance in standard errors combines the Gauss-Newton and the scatter one",
          "[calibrate][identifiability]") {
  ParameterIdentifiability p;
  p.value = 1.0;
  CHECK_FALSE(StandardErrorsFrom(p, 0.9).has_value());  // no error to measure by
  p.standard_error = 0.03;
  CHECK(*StandardErrorsFrom(p, 0.94) == Approx(2.0).epsilon(1e-12));
  p.scatter_standard_error = 0.04;  // sqrt(0.03^2 + 0.04^2) = 0.05
  CHECK(*StandardErrorsFrom(p, 0.85) == Approx(3.0).epsilon(1e-12));
  CHECK(*StandardErrorsFrom(p, 1.15) == Approx(3.0).epsilon(1e-12));
  p.standard_error.reset();
  CHECK(*StandardErrorsFrom(p, 1.2) == Approx(5.0).epsilon(1e-12));
  p.scatter_standard_error = 0.0;
  CHECK_FALSE(StandardErrorsFrom(p, 1.2).has_value());
}

}  // namespace
}  // namespace triaxcal::calibrate
