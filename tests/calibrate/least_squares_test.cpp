#include "calibrate/fit/least_squares.h"

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <optional>
#include <vector>

#include "calibrate/fit/optimizer.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

using Evaluator = std::function<std::optional<ResidualValue>(const std::vector<double>&)>;

ResidualValue FromResiduals(std::vector<double> r) {
  double sum = 0.0;
  for (double v : r) sum += v * v;
  return {sum, std::move(r)};
}

// A linear least-squares problem with an exact solution (1, -2, 0.5) inside [-5, 5]^3:
// r = A x - b with 5 residuals.
ResidualValue Linear(const std::vector<double>& x) {
  const double a[5][3] = {{1, 0, 0}, {0, 2, 0}, {1, 1, 1}, {0, 1, -3}, {2, 0, 1}};
  const double solution[3] = {1.0, -2.0, 0.5};
  std::vector<double> r(5);
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 3; ++j) r[i] += a[i][j] * (x[j] - solution[j]);
  }
  return FromResiduals(r);
}

const std::vector<double> kLower3 = {-5.0, -5.0, -5.0}, kUpper3 = {5.0, 5.0, 5.0};

}  // namespace

TEST_CASE("Levenberg-Marquardt solves a linear least-squares problem in one step",
          "[calibrate][least_squares]") {
  // Forward differences of a linear function are exact (to round-off, ~1e-15 relative), so the
  // first Gauss-Newton step, damped by 1e-3 of the diagonal, lands within ~1e-3 of the solution;
  // the next iterations remove the damping's share. 1e-9 is far above round-off.
  int calls = 0;
  const Evaluator evaluate = [&calls](const std::vector<double>& x) {
    ++calls;
    return std::optional<ResidualValue>(Linear(x));
  };
  LeastSquaresOptions options;
  options.relative_x_tolerance = 1e-12;
  options.relative_f_tolerance = 0.0;
  std::vector<double> best;
  double best_value = HUGE_VAL;
  const Evaluator tracked = [&](const std::vector<double>& x) {
    std::optional<ResidualValue> v = evaluate(x);
    if (v->value < best_value) {
      best_value = v->value;
      best = x;
    }
    return v;
  };
  const LeastSquaresResult result =
      LevenbergMarquardt(tracked, {4.0, 4.0, -4.0}, kLower3, kUpper3, options);
  CAPTURE(result.message, calls);
  CHECK(result.end == LeastSquaresEnd::kConverged);
  CHECK(best[0] == Approx(1.0).margin(1e-9));
  CHECK(best[1] == Approx(-2.0).margin(1e-9));
  CHECK(best[2] == Approx(0.5).margin(1e-9));
  // One step per Jacobian (3 evaluations each) from the start: a handful, not dozens.
  CHECK(calls <= 30);
}

TEST_CASE("a parameter no residual depends on is held, not driven off by a singular system",
          "[calibrate][least_squares]") {
  // As a bond strength far above every contact force: the third parameter changes nothing.
  const Evaluator evaluate = [](const std::vector<double>& x) {
    return std::optional<ResidualValue>(FromResiduals({x[0] - 1.0, 3.0 * (x[1] + 2.0)}));
  };
  std::vector<std::vector<double>> points;
  const Evaluator recorded = [&](const std::vector<double>& x) {
    points.push_back(x);
    return evaluate(x);
  };
  const LeastSquaresResult result =
      LevenbergMarquardt(recorded, {0.0, 0.0, 2.5}, kLower3, kUpper3, LeastSquaresOptions{});
  CHECK(result.end == LeastSquaresEnd::kConverged);
  for (const std::vector<double>& x : points) {
    for (double v : x) CHECK(std::isfinite(v));
  }
  const std::vector<double>& last = points.back();
  CHECK(last[0] == Approx(1.0).margin(1e-6));
  CHECK(last[1] == Approx(-2.0).margin(1e-6));
  // Only its Jacobian probes move it; every step keeps it at the start value.
  int moved_off = 0;
  for (const std::vector<double>& x : points) moved_off += x[2] != 2.5;
  CHECK(moved_off == result.iterations);
}

TEST_CASE("a least step differences a response quantised coarser than the Jacobian step",
          "[calibrate][least_squares]") {
  // As a porosity held only to a tolerance: the residual sees x rounded to a grid of 0.1, so the
  // default step (2 % of the box [0, 1]) differences nothing from x = 0.31 and the search
  // cannot move; a least step of 0.15 crosses a grid line and the search reaches the grid cell
  // of the solution 0.7 (within one cell: the rounded model is exact only there).
  const Evaluator quantised = [](const std::vector<double>& x) {
    const double seen = 0.1 * std::round(x[0] / 0.1);
    return std::optional<ResidualValue>(FromResiduals({seen - 0.7}));
  };
  // The lowest objective a search from 0.31 reaches with these options.
  const auto best_value = [&quantised](const LeastSquaresOptions& options) {
    double best = HUGE_VAL;
    const Evaluator tracked = [&](const std::vector<double>& x) {
      std::optional<ResidualValue> v = quantised(x);
      best = std::min(best, v->value);
      return v;
    };
    LevenbergMarquardt(tracked, {0.31}, {0.0}, {1.0}, options);
    return best;
  };
  const double best_plain = best_value(LeastSquaresOptions{});
  CHECK(best_plain == Approx(0.16).epsilon(1e-12));  // (0.3 - 0.7)^2: never moved
  LeastSquaresOptions floored;
  floored.minimum_steps = {0.15};
  const double best_floored = best_value(floored);
  CHECK(best_floored < 1e-20);
}

TEST_CASE("a failed evaluation (no residuals) rejects the step and the search goes on",
          "[calibrate][least_squares]") {
  // Points with x0 > 1.5 "fail" like a DEM run that diverged (penalty 10, no residuals). The
  // minimum of the rest is at (1, 1); the first Gauss-Newton step from (-1, -1) overshoots into
  // the failed region (r0 = exp(x0 - 1) - 1 is flat there: the step is capped at x0 = 2).
  const Evaluator evaluate = [](const std::vector<double>& x) -> std::optional<ResidualValue> {
    if (x[0] > 1.5) return ResidualValue{10.0, {}};
    return FromResiduals({std::exp(x[0] - 1.0) - 1.0, x[1] - 1.0});
  };
  std::vector<double> best;
  double best_value = HUGE_VAL;
  int failed = 0;
  const Evaluator recorded = [&](const std::vector<double>& x) {
    std::optional<ResidualValue> v = evaluate(x);
    if (v->residuals.empty()) {
      ++failed;
    } else if (v->value < best_value) {
      best_value = v->value;
      best = x;
    }
    return v;
  };
  const LeastSquaresResult result =
      LevenbergMarquardt(recorded, {-1.0, -1.0}, {-2.0, -2.0}, {4.0, 4.0}, LeastSquaresOptions{});
  CAPTURE(result.message, failed);
  CHECK(result.end == LeastSquaresEnd::kConverged);
  CHECK(failed >= 1);
  // The default tolerances (x 1e-4 relative, f 1e-6 relative) end it within ~1e-4 of (1, 1).
  REQUIRE(best.size() == 2);
  CHECK(best[0] == Approx(1.0).margin(1e-3));
  CHECK(best[1] == Approx(1.0).margin(1e-3));
}

TEST_CASE("a failed start point ends the search with a reason", "[calibrate][least_squares]") {
  int calls = 0;
  const Evaluator failing = [&calls](const std::vector<double>&) {
    ++calls;
    return std::optional<ResidualValue>(ResidualValue{10.0, {}});
  };
  const LeastSquaresResult result =
      LevenbergMarquardt(failing, {0.0, 0.0, 0.0}, kLower3, kUpper3, LeastSquaresOptions{});
  CHECK(result.end == LeastSquaresEnd::kStartFailed);
  CHECK_THAT(result.message, Catch::Contains("start point"));
  CHECK(calls == 1);
}

TEST_CASE("Levenberg-Marquardt through Minimize: refused without residuals, resumable with them",
          "[calibrate][least_squares]") {
  OptimizerOptions options;
  options.local_algorithm = OptimizerAlgorithm::kLevenbergMarquardt;
  options.max_evaluations = 200;
  const auto value_only = [](const std::vector<double>& x) { return Linear(x).value; };
  CHECK_THROWS_AS(Minimize(value_only, {0.0, 0.0, 0.0}, kLower3, kUpper3, options), ConfigError);
  CHECK_THROWS_WITH(Minimize(value_only, {0.0, 0.0, 0.0}, kLower3, kUpper3, options),
                    "optimizer.local_algorithm = \"levenberg-marquardt\": needs an objective "
                    "that gives its residuals (a sum of squares)");

  // Deterministic: a replay asks for the same points in the same order (a journal relies on it).
  std::vector<std::vector<double>> first_points, second_points;
  auto recording = [](std::vector<std::vector<double>>* points) {
    return ResidualObjective([points](const std::vector<double>& x) {
      points->push_back(x);
      return Linear(x);
    });
  };
  const OptimizerSummary first =
      Minimize(recording(&first_points), {4.0, 4.0, -4.0}, kLower3, kUpper3, options);
  const OptimizerSummary second =
      Minimize(recording(&second_points), {4.0, 4.0, -4.0}, kLower3, kUpper3, options);
  CHECK(first_points == second_points);
  CHECK(first.best_x == second.best_x);
  CHECK(first.status == OptimizerStatus::kConverged);
  CHECK_THAT(first.message, Catch::StartsWith("levenberg-marquardt: "));
  CHECK(first.best_value < 1e-12);
}

TEST_CASE("Levenberg-Marquardt honours the budget, the stop flag and the stop value",
          "[calibrate][least_squares]") {
  OptimizerOptions options;
  options.local_algorithm = OptimizerAlgorithm::kLevenbergMarquardt;
  options.relative_x_tolerance = 1e-14;
  options.relative_f_tolerance = 0.0;
  int calls = 0;
  std::atomic<bool> stop{false};
  const ResidualObjective objective = [&](const std::vector<double>& x) {
    if (++calls == 7) stop = true;
    return Linear(x);
  };
  SECTION("budget") {
    options.max_evaluations = 5;
    const OptimizerSummary s = Minimize(objective, {4.0, 4.0, -4.0}, kLower3, kUpper3, options);
    CHECK(s.status == OptimizerStatus::kMaxEvaluationsReached);
    CHECK(s.evaluations == 5);
    CHECK(calls == 5);
  }
  SECTION("stop flag") {
    const OptimizerSummary s =
        Minimize(objective, {4.0, 4.0, -4.0}, kLower3, kUpper3, options, &stop);
    CHECK(s.status == OptimizerStatus::kStopped);
    CHECK(calls == 7);
  }
  SECTION("stop value") {
    options.stop_value = 1.0;  // the start's value is 158.75; the first step gets below 1
    const OptimizerSummary s = Minimize(objective, {3.0, 1.0, -2.0}, kLower3, kUpper3, options);
    CHECK(s.status == OptimizerStatus::kStopValueReached);
    CHECK(s.best_value <= 1.0);
    CHECK(calls == 5);  // the start, three Jacobian probes, the step
  }
}

}  // namespace triaxcal::calibrate
