// Bounded Levenberg-Marquardt for objectives that are sums of squared residuals, as the
// calibration objective is (calibrate/fit/objective.h: F = sum_k r_k^2).
//
// Why here and not in NLopt: NLopt's methods see only the value F, so BOBYQA has to learn the
// curvature of F from F alone (2n + 1 points for its first model, then one point per step). A
// calibration knows every residual r_k (hundreds of curve points, peaks and moduli), and the
// Gauss-Newton model F(x + d) ~ |r + J d|^2 built from n + 1 of them captures curved valleys that
// BOBYQA walks step by step: on the Table 2 twin BOBYQA spent 55 evaluations walking the
// friction-kn-kn/ks valley (experiments/table2/results/history.csv). This is the method of PEST
// (Doherty's Gauss-Marquardt-Levenberg), the customary calibration tool for groundwater and
// geotechnical models. Eigen's unsupported LevenbergMarquardt (MINPACK) has no bounds and no
// evaluation budget, and picks its own difference steps, far below the scale of a DEM
// objective's roughness; this one is ~150 lines over Eigen's dense solvers.
//
// The Jacobian is by forward differences with a fixed step, a fraction of each parameter's box:
// small steps would difference the run-to-run roughness of a DEM objective, not its trend.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace triaxcal::calibrate {

// An objective's value at a point and the residuals whose squares it sums. Empty residuals mark a
// point whose evaluation failed (value is then the objective's penalty).
struct ResidualValue {
  double value = 0.0;
  std::vector<double> residuals;
};

struct LeastSquaresOptions {
  // Forward-difference step of the Jacobian, as a fraction of each parameter's box width (the
  // step goes backwards where a forward one would leave the box).
  double jacobian_step = 0.02;
  // Per coordinate, a least step (absolute; empty or one entry per coordinate, 0 = none): the
  // first difference step of column j is max(jacobian_step (upper - lower), minimum_steps[j]).
  std::vector<double> minimum_steps;
  // Stop when an accepted step moves every parameter by at most
  // relative_x_tolerance |x_i| + absolute_x_tolerance (as NLopt's xtol_rel and xtol_abs do).
  double relative_x_tolerance = 1e-4;
  double absolute_x_tolerance = 0.0;
  // Stop when an accepted step lowers F by at most this fraction of F (0 disables).
  double relative_f_tolerance = 1e-6;
  // Stop after this many rejected steps in a row (each costs an evaluation): the model no longer
  // predicts the objective at any damping, the usual state at the roughness floor of a DEM fit.
  int max_rejections = 6;
  // Told a Jacobian's finite-difference points before they are evaluated one by one (the first
  // side of each column; may be empty): optimizer.h OptimizerOptions::prefetch.
  std::function<void(const std::vector<std::vector<double>>&)> prefetch;
};

enum class LeastSquaresEnd {
  kConverged,      // a tolerance was met, or no step improved any more
  kStartFailed,    // the start point's evaluation failed: no model can be built
  kEvaluatorDone,  // the evaluator returned nothing (budget spent, stop requested, error)
};

struct LeastSquaresResult {
  LeastSquaresEnd end = LeastSquaresEnd::kConverged;
  std::string message;  // why it ended, e.g. "x tolerance reached"
  int iterations = 0;   // Jacobians built
};

// Minimises F = value of `evaluate` over the box [lower, upper] from x (inside it). `evaluate`
// returns nothing to end the search (the caller keeps budgets, stop flags and the best point);
// every point it is given lies inside the box. Deterministic for fixed inputs.
LeastSquaresResult LevenbergMarquardt(
    const std::function<std::optional<ResidualValue>(const std::vector<double>&)>& evaluate,
    std::vector<double> x, const std::vector<double>& lower, const std::vector<double>& upper,
    const LeastSquaresOptions& options);

}  // namespace triaxcal::calibrate
