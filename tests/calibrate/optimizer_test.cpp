#include "calibrate/fit/optimizer.h"

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

// Rosenbrock's valley function; minimum 0 at (1, 1) (NLopt test/testfuncs.c, function 0).
double Rosenbrock(const std::vector<double>& x) {
  const double a = x[1] - x[0] * x[0];
  const double b = 1.0 - x[0];
  return 100.0 * a * a + b * b;
}

// The same as a least-squares problem: r = (10 (y - x^2), 1 - x), value = Rosenbrock(x) (the
// formula above, so that a value-only run and this one compare bit for bit).
ResidualValue RosenbrockResiduals(const std::vector<double>& x) {
  return {Rosenbrock(x), {10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]}};
}

const std::vector<double> kLower = {-2.0, -2.0};
const std::vector<double> kUpper = {2.0, 2.0};
// NLopt's and Powell's customary start for Rosenbrock, on the far side of the valley.
const std::vector<double> kStart = {-1.2, 1.0};

// Options that run one algorithm alone. Local phases stop on x alone: ftol_rel would stop the
// slow creep along the valley floor early. Global phases always run their budget (Minimize gives
// them no tolerances).
OptimizerOptions SingleAlgorithm(OptimizerAlgorithm algorithm, int budget) {
  OptimizerOptions options;
  if (IsGlobalAlgorithm(algorithm)) {
    options.global_algorithm = algorithm;
    options.global_max_evaluations = budget;
    options.local_algorithm.reset();
  } else {
    options.local_algorithm = algorithm;
    options.max_evaluations = budget;
  }
  options.relative_x_tolerance = 1e-10;
  options.relative_f_tolerance = 0.0;
  return options;
}

// Records every point asked for, to check the bounds and count calls. Gives the residuals too, so
// that every algorithm, Levenberg-Marquardt included, can run on it.
struct RecordingObjective {
  std::vector<std::vector<double>> points;
  ResidualValue operator()(const std::vector<double>& x) {
    points.push_back(x);
    return RosenbrockResiduals(x);
  }
  bool AllInside(const std::vector<double>& lower, const std::vector<double>& upper) const {
    for (const std::vector<double>& x : points) {
      for (std::size_t i = 0; i < x.size(); ++i) {
        if (x[i] < lower[i] || x[i] > upper[i]) return false;
      }
    }
    return true;
  }
};

struct RosenbrockCase {
  OptimizerAlgorithm algorithm;
  int budget;
  double x_tolerance;  // Allowed |x_i - 1|; the reason is in the table below.
};

}  // namespace

TEST_CASE("every exposed algorithm finds the Rosenbrock minimum", "[calibrate][optimizer]") {
  // Rosenbrock evaluations cost ~0.1 us, so even the slow methods' budgets run in milliseconds.
  // Local tolerances: along the valley floor f grows like |dx|^2, so round-off in f (~1e-16)
  // limits x to ~1e-8; 1e-6 leaves two decades of margin over the observed error (<= 3e-8).
  // COBYLA's linear models zig-zag along the curved valley: it needs ~34000 evaluations.
  // DIRECT-L only subdivides boxes: 5000 evaluations bring it to ~1e-10 (2000 give only 4e-7).
  // CRS2 (5000) and ISRES (20000) are stochastic; checked over five seeds at 1e-4, >= 1e3 times
  // their worst observed error (< 1e-8), since a random search converges less reliably than a
  // deterministic one. Levenberg-Marquardt with the default Jacobian step (0.02 of the box, 0.08
  // here: a 4 % error in the Jacobian) still converges on this zero-residual problem.
  const std::vector<RosenbrockCase> cases = {
      {OptimizerAlgorithm::kBobyqa, 2000, 1e-6},
      {OptimizerAlgorithm::kSubplex, 2000, 1e-6},
      {OptimizerAlgorithm::kNelderMead, 2000, 1e-6},
      {OptimizerAlgorithm::kCobyla, 50000, 1e-6},
      {OptimizerAlgorithm::kDirectL, 5000, 1e-6},
      {OptimizerAlgorithm::kCrs2, 5000, 1e-4},
      {OptimizerAlgorithm::kIsres, 20000, 1e-4},
      {OptimizerAlgorithm::kLevenbergMarquardt, 2000, 1e-6},
  };
  REQUIRE(cases.size() == AllOptimizerAlgorithms().size());
  for (const RosenbrockCase& test : cases) {
    const bool stochastic =
        test.algorithm == OptimizerAlgorithm::kCrs2 || test.algorithm == OptimizerAlgorithm::kIsres;
    for (std::uint64_t seed = 1; seed <= (stochastic ? 5u : 1u); ++seed) {
      CAPTURE(OptimizerAlgorithmName(test.algorithm), seed);
      OptimizerOptions options = SingleAlgorithm(test.algorithm, test.budget);
      options.seed = seed;
      RecordingObjective objective;
      const OptimizerSummary summary =
          Minimize(ResidualObjective(std::ref(objective)), kStart, kLower, kUpper, options);
      CAPTURE(summary.message);
      CHECK((summary.status == OptimizerStatus::kConverged ||
             summary.status == OptimizerStatus::kMaxEvaluationsReached));
      REQUIRE(summary.best_x.size() == 2);
      CHECK(summary.best_x[0] == Approx(1.0).margin(test.x_tolerance));
      CHECK(summary.best_x[1] == Approx(1.0).margin(test.x_tolerance));
      // The value must be the objective at best_x, bit for bit: it was computed there.
      CHECK(summary.best_value == Rosenbrock(summary.best_x));
      CHECK(summary.evaluations <= test.budget);
      CHECK(summary.evaluations == static_cast<int>(objective.points.size()));
      CHECK(objective.AllInside(kLower, kUpper));
      REQUIRE(summary.phases.size() == 1);
      CHECK(summary.phases[0].algorithm == test.algorithm);
    }
  }
}

TEST_CASE("a global phase then BOBYQA polishes Rosenbrock from the global best",
          "[calibrate][optimizer]") {
  // 200 global evaluations only find the valley (best values 0.01-0.1); BOBYQA then converges in
  // < 100 more. Tolerance 1e-6 as for the local methods above.
  constexpr double kTolerance = 1e-6;
  constexpr int kGlobalBudget = 200;
  for (OptimizerAlgorithm global : AllOptimizerAlgorithms()) {
    if (!IsGlobalAlgorithm(global)) continue;
    CAPTURE(OptimizerAlgorithmName(global));
    OptimizerOptions options = SingleAlgorithm(global, kGlobalBudget);
    options.local_algorithm = OptimizerAlgorithm::kBobyqa;
    options.max_evaluations = 1000;
    RecordingObjective objective;
    const OptimizerSummary summary =
        Minimize(ResidualObjective(std::ref(objective)), kStart, kLower, kUpper, options);
    CAPTURE(summary.message);
    REQUIRE(summary.phases.size() == 2);
    CHECK(summary.phases[0].algorithm == global);
    CHECK(summary.phases[0].status == OptimizerStatus::kMaxEvaluationsReached);
    CHECK(summary.phases[0].evaluations == kGlobalBudget);
    CHECK(summary.phases[1].algorithm == OptimizerAlgorithm::kBobyqa);
    CHECK(summary.phases[1].best_value < summary.phases[0].best_value);
    CHECK(summary.status == summary.phases[1].status);
    CHECK(summary.evaluations == summary.phases[0].evaluations + summary.phases[1].evaluations);
    CHECK(summary.evaluations == static_cast<int>(objective.points.size()));
    CHECK(summary.best_x[0] == Approx(1.0).margin(kTolerance));
    CHECK(summary.best_x[1] == Approx(1.0).margin(kTolerance));
  }
}

TEST_CASE("the local phase does not re-evaluate the global best it starts from",
          "[calibrate][optimizer]") {
  OptimizerOptions options = SingleAlgorithm(OptimizerAlgorithm::kDirectL, 100);
  options.local_algorithm = OptimizerAlgorithm::kBobyqa;
  RecordingObjective objective;
  Minimize(ResidualObjective(std::ref(objective)), kStart, kLower, kUpper, options);
  // BOBYQA starts where the best of DIRECT-L's 100 points was; it must not pay for it twice.
  std::vector<double> global_best = objective.points[0];
  for (std::size_t i = 0; i < 100; ++i) {
    if (Rosenbrock(objective.points[i]) < Rosenbrock(global_best))
      global_best = objective.points[i];
  }
  int calls_at_global_best = 0;
  for (const std::vector<double>& x : objective.points) calls_at_global_best += x == global_best;
  CHECK(calls_at_global_best == 1);
}

TEST_CASE("an optimum on a bound is found on the bound", "[calibrate][optimizer]") {
  // Unconstrained minimum at (3, -0.5), outside the box: the bounded one is (2, -0.5), with x0 on
  // the upper bound. The active coordinate must land on the bound to 1e-6 (the methods project or
  // clamp onto the bound; the global ones approach it within their resolution); the free one to
  // 1e-4, since f is flat (quadratic) there and only xtol_rel = 1e-10 limits it.
  auto bowl = [](const std::vector<double>& x) {
    return ResidualValue{(x[0] - 3.0) * (x[0] - 3.0) + (x[1] + 0.5) * (x[1] + 0.5),
                         {x[0] - 3.0, x[1] + 0.5}};
  };
  constexpr double kActiveTolerance = 1e-6;
  constexpr double kFreeTolerance = 1e-4;
  for (OptimizerAlgorithm algorithm : AllOptimizerAlgorithms()) {
    CAPTURE(OptimizerAlgorithmName(algorithm));
    // Budgets as in the Rosenbrock test; the bowl is easier.
    const int budget = algorithm == OptimizerAlgorithm::kIsres ? 20000 : 5000;
    std::vector<std::vector<double>> points;
    const ResidualObjective recorded = [&](const std::vector<double>& x) {
      points.push_back(x);
      return bowl(x);
    };
    const OptimizerSummary summary =
        Minimize(recorded, {0.0, 0.0}, kLower, kUpper, SingleAlgorithm(algorithm, budget));
    CAPTURE(summary.message);
    CHECK(summary.best_x[0] == Approx(2.0).margin(kActiveTolerance));
    CHECK(summary.best_x[1] == Approx(-0.5).margin(kFreeTolerance));
    CHECK(summary.best_x[0] <= 2.0);
    // DIRECT-L asks for x = 2 + 9e-16 here; Minimize must clamp it.
    int outside = 0;
    for (const std::vector<double>& x : points) {
      outside += !(x[0] >= -2.0 && x[0] <= 2.0 && x[1] >= -2.0 && x[1] <= 2.0);
    }
    CHECK(outside == 0);
  }
}

TEST_CASE("default optimizer options are valid", "[calibrate][optimizer]") {
  CHECK_NOTHROW(OptimizerOptions{}.Validate());
}

TEST_CASE("bad optimizer options are rejected naming field, value and rule",
          "[calibrate][optimizer]") {
  OptimizerOptions options;
  SECTION("max_evaluations") {
    options.max_evaluations = 0;
    CHECK_THROWS_WITH(options.Validate(), "optimizer.max_evaluations = 0: must be > 0");
  }
  SECTION("global_max_evaluations") {
    options.global_max_evaluations = -5;
    CHECK_THROWS_WITH(options.Validate(), "optimizer.global_max_evaluations = -5: must be > 0");
  }
  SECTION("relative_x_tolerance") {
    options.relative_x_tolerance = -1e-3;
    CHECK_THROWS_WITH(options.Validate(), "optimizer.relative_x_tolerance = -0.001: must be >= 0");
  }
  SECTION("absolute_x_tolerance") {
    options.absolute_x_tolerance = -1.0;
    CHECK_THROWS_WITH(options.Validate(), "optimizer.absolute_x_tolerance = -1: must be >= 0");
  }
  SECTION("relative_f_tolerance") {
    options.relative_f_tolerance = std::nan("");
    CHECK_THROWS_WITH(options.Validate(), "optimizer.relative_f_tolerance = nan: must be >= 0");
  }
  SECTION("stop_value") {
    options.stop_value = -HUGE_VAL;
    CHECK_THROWS_WITH(options.Validate(), "optimizer.stop_value = -inf: must be finite");
  }
  SECTION("jacobian_step") {
    options.jacobian_step = 0.0;
    CHECK_THROWS_WITH(options.Validate(), "optimizer.jacobian_step = 0: must be in (0, 0.5]");
  }
  SECTION("initial_step_fraction") {
    options.initial_step_fraction = 0.7;
    CHECK_THROWS_WITH(options.Validate(),
                      "optimizer.initial_step_fraction = 0.7: must be in (0, 0.5]");
    options.initial_step_fraction = 0.0;
    CHECK_THROWS_WITH(options.Validate(),
                      "optimizer.initial_step_fraction = 0: must be in (0, 0.5]");
  }
  SECTION("a global algorithm as the local one") {
    options.local_algorithm = OptimizerAlgorithm::kDirectL;
    CHECK_THROWS_WITH(options.Validate(),
                      "optimizer.local_algorithm = \"direct-l\": must be one of bobyqa, subplex, "
                      "nelder-mead, cobyla, levenberg-marquardt");
  }
  SECTION("a local algorithm as the global one") {
    options.global_algorithm = OptimizerAlgorithm::kBobyqa;
    CHECK_THROWS_WITH(
        options.Validate(),
        "optimizer.global_algorithm = \"bobyqa\": must be one of direct-l, crs2, isres");
  }
  SECTION("no phase at all") {
    options.local_algorithm.reset();
    CHECK_THROWS_WITH(options.Validate(),
                      "optimizer.local_algorithm = none: must be set when "
                      "optimizer.global_algorithm is none");
  }
}

TEST_CASE("Minimize rejects bad options before evaluating anything", "[calibrate][optimizer]") {
  OptimizerOptions options;
  options.max_evaluations = 0;
  int calls = 0;
  auto counted = [&calls](const std::vector<double>& x) {
    ++calls;
    return Rosenbrock(x);
  };
  // A ConfigError: the command reports it as bad input (exit code 2).
  CHECK_THROWS_AS(Minimize(counted, kStart, kLower, kUpper, options), ConfigError);
  CHECK(calls == 0);
}

TEST_CASE("algorithm names round-trip and a bad name lists the allowed ones",
          "[calibrate][optimizer]") {
  for (OptimizerAlgorithm algorithm : AllOptimizerAlgorithms()) {
    CHECK(ParseOptimizerAlgorithm("optimizer.local_algorithm", OptimizerAlgorithmName(algorithm)) ==
          algorithm);
  }
  CHECK(OptimizerAlgorithmName(OptimizerAlgorithm::kSubplex) == "subplex");
  CHECK(OptimizerAlgorithmName(OptimizerAlgorithm::kNelderMead) == "nelder-mead");
  CHECK(OptimizerAlgorithmName(OptimizerAlgorithm::kDirectL) == "direct-l");
  CHECK_THROWS_AS(ParseOptimizerAlgorithm("optimizer.local_algorithm", "BOBYQA"), ConfigError);
  CHECK_THROWS_WITH(ParseOptimizerAlgorithm("optimizer.local_algorithm", "BOBYQA"),
                    "optimizer.local_algorithm = \"BOBYQA\": must be one of bobyqa, subplex, "
                    "nelder-mead, cobyla, direct-l, crs2, isres, levenberg-marquardt");
}

TEST_CASE("bad bounds or start point are rejected", "[calibrate][optimizer]") {
  const OptimizerOptions options;
  CHECK_THROWS_WITH(Minimize(Rosenbrock, {0.0, 3.0}, kLower, kUpper, options),
                    "Minimize: x0[1] = 3: must be in [-2, 2]");
  CHECK_THROWS_WITH(Minimize(Rosenbrock, {0.0, 0.0}, {-2.0, 1.0}, {2.0, 1.0}, options),
                    "Minimize: bounds[1] = [1, 1]: must be finite with lower < upper");
  CHECK_THROWS_WITH(Minimize(Rosenbrock, {0.0}, kLower, kUpper, options),
                    "Minimize: x0, lower and upper have sizes 1, 2, 2: must be equal and > 0");
}

namespace {
// An exception type NLopt knows nothing about, to check type and message both survive.
class SimulationCrashed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
}  // namespace

TEST_CASE("an exception from the objective reaches the caller unchanged",
          "[calibrate][optimizer]") {
  constexpr int kCrashAt = 5;
  for (OptimizerAlgorithm algorithm : AllOptimizerAlgorithms()) {
    CAPTURE(OptimizerAlgorithmName(algorithm));
    int calls = 0;
    const ResidualObjective crashing = [&calls](const std::vector<double>& x) {
      if (++calls == kCrashAt) throw SimulationCrashed("DEM run 5 segfaulted in the servo");
      return RosenbrockResiduals(x);
    };
    const OptimizerOptions options = SingleAlgorithm(algorithm, 1000);
    CHECK_THROWS_AS(Minimize(crashing, kStart, kLower, kUpper, options), SimulationCrashed);
    calls = 0;
    CHECK_THROWS_WITH(Minimize(crashing, kStart, kLower, kUpper, options),
                      "DEM run 5 segfaulted in the servo");
    // NLopt stops at once: no evaluation after the one that threw.
    CHECK(calls == kCrashAt);
  }
  // std::invalid_argument is the type NLopt itself maps to "nlopt invalid argument".
  auto rejecting = [](const std::vector<double>&) -> double {
    throw std::invalid_argument("contact.kn = -1: must be > 0");
  };
  CHECK_THROWS_WITH(Minimize(rejecting, kStart, kLower, kUpper, OptimizerOptions{}),
                    "contact.kn = -1: must be > 0");
}

TEST_CASE("a non-finite objective value stops the run with an error naming x",
          "[calibrate][optimizer]") {
  auto broken = [](const std::vector<double>&) { return std::nan(""); };
  CHECK_THROWS_AS(Minimize(broken, {0.5, 0.25}, kLower, kUpper, OptimizerOptions{}),
                  std::domain_error);
  CHECK_THROWS_WITH(Minimize(broken, {0.5, 0.25}, kLower, kUpper, OptimizerOptions{}),
                    "Minimize: objective returned nan at x = [0.5, 0.25]: must be finite");
}

TEST_CASE("the stop flag ends the run gracefully with the best point so far",
          "[calibrate][optimizer]") {
  constexpr int kStopAfter = 10;
  std::atomic<bool> stop{false};
  std::vector<std::vector<double>> points;
  auto stopping = [&](const std::vector<double>& x) {
    points.push_back(x);
    if (static_cast<int>(points.size()) == kStopAfter)
      stop = true;  // As a signal handler or GUI thread would.
    return Rosenbrock(x);
  };

  SECTION("local phase") {
    const OptimizerSummary summary =
        Minimize(stopping, kStart, kLower, kUpper, OptimizerOptions{}, &stop);
    CHECK(summary.status == OptimizerStatus::kStopped);
    CHECK(OptimizerStatusName(summary.status) == "stopped");
    CHECK_THAT(summary.message, Catch::Contains("stopped on request"));
    CHECK(summary.evaluations == kStopAfter);
    REQUIRE(static_cast<int>(points.size()) == kStopAfter);
    double best = HUGE_VAL;
    for (const std::vector<double>& x : points) best = std::min(best, Rosenbrock(x));
    CHECK(summary.best_value == best);
    CHECK(Rosenbrock(summary.best_x) == best);
  }
  SECTION("a stop in the global phase skips the local phase") {
    OptimizerOptions options;
    options.global_algorithm = OptimizerAlgorithm::kCrs2;
    const OptimizerSummary summary = Minimize(stopping, kStart, kLower, kUpper, options, &stop);
    CHECK(summary.status == OptimizerStatus::kStopped);
    CHECK(summary.phases.size() == 1);
    CHECK(summary.evaluations == kStopAfter);
  }
  SECTION("a flag raised before the start evaluates nothing") {
    stop = true;
    const OptimizerSummary summary =
        Minimize(stopping, kStart, kLower, kUpper, OptimizerOptions{}, &stop);
    CHECK(summary.status == OptimizerStatus::kStopped);
    CHECK(summary.evaluations == 0);
    CHECK(points.empty());
    CHECK(summary.best_x == kStart);
    CHECK(summary.best_value == HUGE_VAL);
  }
}

TEST_CASE("the evaluation budget is a hard limit", "[calibrate][optimizer]") {
  // NLopt's CRS2 overshoots maxeval by one (501 evaluations for 500); a DEM evaluation costs
  // minutes, so Minimize enforces the budget itself.
  for (OptimizerAlgorithm algorithm : AllOptimizerAlgorithms()) {
    CAPTURE(OptimizerAlgorithmName(algorithm));
    // 30: below what any of them needs here (Levenberg-Marquardt converges in 48).
    constexpr int kBudget = 30;
    const OptimizerSummary summary = Minimize(ResidualObjective(RosenbrockResiduals), kStart,
                                              kLower, kUpper, SingleAlgorithm(algorithm, kBudget));
    CHECK(summary.status == OptimizerStatus::kMaxEvaluationsReached);
    CHECK(summary.evaluations == kBudget);
    CHECK_THAT(summary.message, Catch::Contains("maximum evaluations (30) reached"));
  }
}

TEST_CASE("stop_value ends the run once reached", "[calibrate][optimizer]") {
  // 1e-3 is reached in the valley long before convergence.
  constexpr double kStopValue = 1e-3;
  OptimizerOptions options = SingleAlgorithm(OptimizerAlgorithm::kCrs2, 5000);
  options.stop_value = kStopValue;
  options.local_algorithm = OptimizerAlgorithm::kBobyqa;
  const OptimizerSummary summary = Minimize(Rosenbrock, kStart, kLower, kUpper, options);
  CHECK(summary.status == OptimizerStatus::kStopValueReached);
  CHECK(summary.best_value <= kStopValue);
  CHECK(summary.phases.size() == 1);  // The global phase reached it: no local polish.
}

TEST_CASE("a run repeats bit for bit for the same seed", "[calibrate][optimizer]") {
  // Resuming from a journal replays the optimiser, which needs exact repetition, CRS2 included.
  OptimizerOptions options = SingleAlgorithm(OptimizerAlgorithm::kCrs2, 300);
  options.local_algorithm = OptimizerAlgorithm::kBobyqa;
  options.seed = 12345;
  const OptimizerSummary first = Minimize(Rosenbrock, kStart, kLower, kUpper, options);
  const OptimizerSummary second = Minimize(Rosenbrock, kStart, kLower, kUpper, options);
  CHECK(first.best_x == second.best_x);
  CHECK(first.best_value == second.best_value);
  CHECK(first.evaluations == second.evaluations);
  options.seed = 54321;
  const OptimizerSummary other_seed = Minimize(Rosenbrock, kStart, kLower, kUpper, options);
  CHECK(other_seed.phases[0].best_value != first.phases[0].best_value);
}

TEST_CASE("an unused summary says so", "[calibrate][optimizer]") {
  const OptimizerSummary summary;
  CHECK(summary.status == OptimizerStatus::kNotRun);
  CHECK(summary.message == "Minimize was not called.");
}

}  // namespace triaxcal::calibrate
