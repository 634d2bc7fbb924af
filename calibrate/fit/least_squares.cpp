#include "calibrate/fit/least_squares.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace triaxcal::calibrate {
namespace {

// Marquardt's damping, relative to the diagonal of J^T J: small, so that the first step is
// nearly Gauss-Newton; each rejection raises it (towards a short gradient step), each acceptance
// lowers it by Nielsen's rule (H. B. Nielsen, "Damping parameter in Marquardt's method", 1999).
constexpr double kInitialDamping = 1e-3;
constexpr double kMinDamping = 1e-12, kMaxDamping = 1e12;
// A step moves no parameter by more than `radius` times its box width: at most this, from a far
// start, where the first Gauss-Newton step can point many boxes away. A rejected step halves the
// radius below the step's own size (on the Table 2 twin the first step from kn = 25 kN/m went to
// 108 kN/m, past the truth's 60, and raising the damping alone barely shortened it: the damping
// acts on the direction's weak components first); a step that the model predicted well (ratio
// above 0.75) lets it grow again.
constexpr double kMaxStepFraction = 0.5;
constexpr double kGoodRatio = 0.75;

// J^T J, J^T r and J x from dot products summed in index order, from 0. Eigen's product
// kernels split these sums into blocks sized by the CPU's caches, so their last bits, and from
// them the whole search path, differed from machine to machine; the matrices are tiny
// (residuals x 4).
template <typename A, typename B>
double OrderedDot(const A& a, const B& b) {
  double sum = 0.0;
  for (Eigen::Index k = 0; k < a.size(); ++k) sum += a[k] * b[k];
  return sum;
}

Eigen::MatrixXd NormalMatrix(const Eigen::MatrixXd& jacobian) {
  const Eigen::Index n = jacobian.cols();
  Eigen::MatrixXd normal(n, n);
  for (Eigen::Index a = 0; a < n; ++a) {
    for (Eigen::Index b = 0; b < n; ++b) {
      normal(a, b) = OrderedDot(jacobian.col(a), jacobian.col(b));
    }
  }
  return normal;
}

Eigen::VectorXd TransposeTimes(const Eigen::MatrixXd& jacobian, const Eigen::VectorXd& r) {
  Eigen::VectorXd out(jacobian.cols());
  for (Eigen::Index a = 0; a < out.size(); ++a) out[a] = OrderedDot(jacobian.col(a), r);
  return out;
}

Eigen::VectorXd Times(const Eigen::MatrixXd& jacobian, const Eigen::VectorXd& x) {
  Eigen::VectorXd out(jacobian.rows());
  for (Eigen::Index i = 0; i < out.size(); ++i) out[i] = OrderedDot(jacobian.row(i), x);
  return out;
}

bool Usable(const ResidualValue& v, std::size_t m) {
  if (m == 0 || v.residuals.size() != m || !std::isfinite(v.value)) return false;
  return std::all_of(v.residuals.begin(), v.residuals.end(),
                     [](double r) { return std::isfinite(r); });
}

Eigen::VectorXd AsVector(const std::vector<double>& r) {
  return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

using Evaluator = std::function<std::optional<ResidualValue>(const std::vector<double>&)>;

// The first difference step of column j: forward, backwards where forward would leave the box.
double FirstStep(const std::vector<double>& x, std::size_t j, const std::vector<double>& lower,
                 const std::vector<double>& upper, const LeastSquaresOptions& options) {
  double h = options.jacobian_step * (upper[j] - lower[j]);
  if (j < options.minimum_steps.size()) h = std::max(h, options.minimum_steps[j]);
  return x[j] + h <= upper[j] ? h : -h;
}

// x with coordinate j moved by `step`, held in the box.
std::vector<double> Probe(const std::vector<double>& x, std::size_t j, double step,
                          const std::vector<double>& lower, const std::vector<double>& upper) {
  std::vector<double> probe = x;
  probe[j] = std::clamp(x[j] + step, lower[j], upper[j]);
  return probe;
}

// Fills `jacobian` by forward differences at x (residuals r), backwards at an upper bound; a
// failed side is tried the other way, and a column with neither is left zero (the parameter is
// then held for this iteration). False when the evaluator ended the search.
bool FillJacobian(const Evaluator& evaluate, const std::vector<double>& x, const Eigen::VectorXd& r,
                  const std::vector<double>& lower, const std::vector<double>& upper,
                  const LeastSquaresOptions& options, Eigen::MatrixXd* jacobian) {
  const std::size_t m = static_cast<std::size_t>(r.size());
  if (options.prefetch) {
    std::vector<std::vector<double>> first_sides;
    for (std::size_t j = 0; j < x.size(); ++j) {
      std::vector<double> probe = Probe(x, j, FirstStep(x, j, lower, upper, options), lower, upper);
      if (probe[j] != x[j]) first_sides.push_back(std::move(probe));
    }
    options.prefetch(first_sides);
  }
  for (std::size_t j = 0; j < x.size(); ++j) {
    const double first = FirstStep(x, j, lower, upper, options);
    auto column = jacobian->col(static_cast<Eigen::Index>(j));
    column.setZero();
    for (const double step : {first, -first}) {
      const std::vector<double> probe = Probe(x, j, step, lower, upper);
      if (probe[j] == x[j]) continue;
      const std::optional<ResidualValue> side = evaluate(probe);
      if (!side) return false;
      if (!Usable(*side, m)) continue;
      column = (AsVector(side->residuals) - r) / (probe[j] - x[j]);
      break;
    }
  }
  return true;
}

// The damped Gauss-Newton step of the `free` parameters (the others stay 0):
// (N_ff + damping diag(N_ff)) d_f = -g_f, with N = J^T J and g = J^T r.
Eigen::VectorXd DampedStep(const Eigen::MatrixXd& normal, const Eigen::VectorXd& gradient,
                           const std::vector<Eigen::Index>& free, double damping) {
  const auto p = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd system(p, p);
  Eigen::VectorXd rhs(p);
  for (Eigen::Index a = 0; a < p; ++a) {
    for (Eigen::Index b = 0; b < p; ++b) system(a, b) = normal(free[a], free[b]);
    system(a, a) += damping * normal(free[a], free[a]);
    rhs[a] = -gradient[free[a]];
  }
  const Eigen::VectorXd solved = system.ldlt().solve(rhs);
  Eigen::VectorXd step = Eigen::VectorXd::Zero(gradient.size());
  for (Eigen::Index a = 0; a < p; ++a) step[free[a]] = solved[a];
  return step;
}

LeastSquaresResult End(LeastSquaresEnd end, std::string message, int iterations) {
  LeastSquaresResult result;
  result.end = end;
  result.message = std::move(message);
  result.iterations = iterations;
  return result;
}

}  // namespace

LeastSquaresResult LevenbergMarquardt(const Evaluator& evaluate, std::vector<double> x,
                                      const std::vector<double>& lower,
                                      const std::vector<double>& upper,
                                      const LeastSquaresOptions& options) {
  const std::size_t n = x.size();
  const auto done = [](int iterations) {
    return End(LeastSquaresEnd::kEvaluatorDone, "stopped by the evaluator", iterations);
  };
  const std::optional<ResidualValue> start = evaluate(x);
  if (!start) return done(0);
  const std::size_t m = start->residuals.size();
  if (!Usable(*start, m)) {
    return End(LeastSquaresEnd::kStartFailed,
               "the start point gave no usable residuals (a failed simulation?): no model", 0);
  }
  Eigen::VectorXd r = AsVector(start->residuals);
  double f = start->value;
  double damping = kInitialDamping, growth = 2.0;
  double radius = kMaxStepFraction;
  Eigen::MatrixXd jacobian(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(n));
  int iterations = 0;

  for (;;) {
    ++iterations;
    if (!FillJacobian(evaluate, x, r, lower, upper, options, &jacobian)) {
      return done(iterations);
    }
    const Eigen::MatrixXd normal = NormalMatrix(jacobian);
    const Eigen::VectorXd gradient = TransposeTimes(jacobian, r);  // half the gradient of F
    if (!(normal.diagonal().maxCoeff() > 0.0)) {
      return End(LeastSquaresEnd::kConverged, "no residual changes with any parameter", iterations);
    }

    // Steps from this Jacobian until one lowers the objective.
    for (int rejections = 0;;) {
      // A parameter on a bound that the descent direction points out of is held, as is one that
      // changes no residual.
      std::vector<Eigen::Index> free;
      for (std::size_t j = 0; j < n; ++j) {
        const auto k = static_cast<Eigen::Index>(j);
        const bool pushed_out =
            (x[j] <= lower[j] && gradient[k] > 0.0) || (x[j] >= upper[j] && gradient[k] < 0.0);
        if (!pushed_out && normal(k, k) > 0.0) free.push_back(k);
      }
      if (free.empty()) {
        return End(LeastSquaresEnd::kConverged,
                   "every parameter is held on a bound the descent direction leaves", iterations);
      }
      const Eigen::VectorXd step = DampedStep(normal, gradient, free, damping);
      double scale = 1.0;
      for (std::size_t j = 0; j < n; ++j) {
        const double limit = radius * (upper[j] - lower[j]);
        const double size = std::fabs(step[static_cast<Eigen::Index>(j)]);
        if (size > limit) scale = std::min(scale, limit / size);
      }
      std::vector<double> trial(n);
      Eigen::VectorXd moved(static_cast<Eigen::Index>(n));
      bool small = true;
      double moved_fraction = 0.0;  // the step's largest move, as a fraction of the box
      for (std::size_t j = 0; j < n; ++j) {
        const auto k = static_cast<Eigen::Index>(j);
        trial[j] = std::clamp(x[j] + scale * step[k], lower[j], upper[j]);
        moved[k] = trial[j] - x[j];
        moved_fraction = std::max(moved_fraction, std::fabs(moved[k]) / (upper[j] - lower[j]));
        small = small && std::fabs(moved[k]) <= options.relative_x_tolerance * std::fabs(x[j]) +
                                                    options.absolute_x_tolerance;
      }
      if (small) return End(LeastSquaresEnd::kConverged, "x tolerance reached", iterations);
      // The reduction the linear model promises for the (clamped) step.
      const double predicted = r.squaredNorm() - (r + Times(jacobian, moved)).squaredNorm();
      const std::optional<ResidualValue> tried = evaluate(trial);
      if (!tried) return done(iterations);
      if (Usable(*tried, m) && tried->value < f && predicted > 0.0) {
        const double gain = f - tried->value;
        const double ratio = gain / predicted;
        const double before = f;
        damping = std::max(kMinDamping,
                           damping * std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3)));
        growth = 2.0;
        if (ratio > kGoodRatio)
          radius = std::min(kMaxStepFraction, std::max(radius, 2.0 * moved_fraction));
        x = trial;
        r = AsVector(tried->residuals);
        f = tried->value;
        if (options.relative_f_tolerance > 0.0 && gain <= options.relative_f_tolerance * before) {
          return End(LeastSquaresEnd::kConverged, "relative f tolerance reached", iterations);
        }
        break;
      }
      damping = std::min(kMaxDamping, damping * growth);
      growth *= 2.0;
      radius = 0.5 * moved_fraction;
      if (++rejections >= options.max_rejections) {
        return End(LeastSquaresEnd::kConverged,
                   std::to_string(rejections) + " steps in a row did not lower the objective",
                   iterations);
      }
    }
  }
}

}  // namespace triaxcal::calibrate
