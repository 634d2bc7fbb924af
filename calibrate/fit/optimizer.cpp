// The only translation unit that includes NLopt, so that a change of optimisation library stays
// in this file.
#include "calibrate/fit/optimizer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <new>
#include <nlopt.hpp>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

struct AlgorithmEntry {
  OptimizerAlgorithm algorithm;
  const char* name;
  nlopt::algorithm nlopt_algorithm;  // unused where least_squares
  bool global;
  bool least_squares;  // least_squares.h, not NLopt
};

// The single table behind names, parsing and the NLopt mapping.
constexpr AlgorithmEntry kAlgorithms[] = {
    {OptimizerAlgorithm::kBobyqa, "bobyqa", nlopt::LN_BOBYQA, false, false},
    {OptimizerAlgorithm::kSubplex, "subplex", nlopt::LN_SBPLX, false, false},
    {OptimizerAlgorithm::kNelderMead, "nelder-mead", nlopt::LN_NELDERMEAD, false, false},
    {OptimizerAlgorithm::kCobyla, "cobyla", nlopt::LN_COBYLA, false, false},
    {OptimizerAlgorithm::kDirectL, "direct-l", nlopt::GN_DIRECT_L, true, false},
    {OptimizerAlgorithm::kCrs2, "crs2", nlopt::GN_CRS2_LM, true, false},
    {OptimizerAlgorithm::kIsres, "isres", nlopt::GN_ISRES, true, false},
    {OptimizerAlgorithm::kLevenbergMarquardt, "levenberg-marquardt", nlopt::NUM_ALGORITHMS, false,
     true},
};

const AlgorithmEntry& Entry(OptimizerAlgorithm algorithm) {
  for (const AlgorithmEntry& entry : kAlgorithms) {
    if (entry.algorithm == algorithm) return entry;
  }
  TRIAXCAL_CHECK(false && "OptimizerAlgorithm missing from kAlgorithms");
  return kAlgorithms[0];
}

// "a, b, c" over the algorithms for which `keep` holds.
template <typename Predicate>
std::string AlgorithmList(Predicate keep) {
  std::string list;
  for (const AlgorithmEntry& entry : kAlgorithms) {
    if (!keep(entry)) continue;
    if (!list.empty()) list += ", ";
    list += entry.name;
  }
  return list;
}

std::string FormatVector(const std::vector<double>& x) {
  std::string text = "[";
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (i > 0) text += ", ";
    text += FormatValue(x[i]);
  }
  return text + "]";
}

bool BitwiseEqual(const double* a, const std::vector<double>& b) {
  return !b.empty() && std::memcmp(a, b.data(), b.size() * sizeof(double)) == 0;
}

void CheckBoundsAndStart(const std::vector<double>& x0, const std::vector<double>& lower,
                         const std::vector<double>& upper) {
  if (x0.empty() || lower.size() != x0.size() || upper.size() != x0.size()) {
    throw ConfigError("Minimize: x0, lower and upper have sizes " + std::to_string(x0.size()) +
                      ", " + std::to_string(lower.size()) + ", " + std::to_string(upper.size()) +
                      ": must be equal and > 0");
  }
  for (std::size_t i = 0; i < x0.size(); ++i) {
    const std::string index = "[" + std::to_string(i) + "]";
    if (!(std::isfinite(lower[i]) && std::isfinite(upper[i]) && lower[i] < upper[i])) {
      throw ConfigError("Minimize: bounds" + index + " = [" + FormatValue(lower[i]) + ", " +
                        FormatValue(upper[i]) + "]: must be finite with lower < upper");
    }
    RequireInRange("Minimize: x0" + index, x0[i], lower[i], upper[i]);
  }
}

// Shared by all phases of one Minimize call; NLopt reaches it through the callback's data pointer.
struct EvaluationState {
  const ResidualObjective* objective = nullptr;
  const std::atomic<bool>* stop_requested = nullptr;
  const std::vector<double>* lower = nullptr;
  const std::vector<double>* upper = nullptr;
  nlopt::opt* running = nullptr;  // The phase's optimiser, to force a stop.
  std::exception_ptr error;       // The objective's exception, re-thrown after NLopt returns.
  bool stopped = false;           // The caller's stop flag ended the run.
  bool budget_spent = false;      // The phase used its budget (enforced here: CRS2 overshoots).
  int evaluations = 0;
  int phase_budget = 0;
  int phase_repeats = 0;  // Calls at the best point, answered without evaluating.
  int phase_evaluations = 0;
  double phase_best_value = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
  double best_value = std::numeric_limits<double>::infinity();
  std::vector<double> best_residuals;  // at best_x (empty for a value-only objective)
};

// Evaluates one point for any phase. Returns nothing once the phase must end: an earlier error,
// a stop request or a spent budget (`state` says which). Points are clamped into the box: DIRECT-L
// maps its unit cube back with round-off (2 + 9e-16 seen for an upper bound of 2). Never throws:
// the objective's exception is kept in `state` for Minimize to re-throw.
std::optional<ResidualValue> EvaluatePoint(EvaluationState* state, std::vector<double> point) {
  if (state->error || state->stopped || state->budget_spent) return std::nullopt;
  if (state->stop_requested != nullptr && state->stop_requested->load()) {
    state->stopped = true;
    return std::nullopt;
  }
  if (state->phase_evaluations >= state->phase_budget) {
    state->budget_spent = true;
    return std::nullopt;
  }
  for (std::size_t i = 0; i < point.size(); ++i) {
    point[i] = std::min(std::max(point[i], (*state->lower)[i]), (*state->upper)[i]);
  }
  // The local phase starts at the global phase's best point, and converged populations repeat
  // it: reuse its value, which a DEM run would take minutes to recompute.
  if (std::isfinite(state->best_value) && state->best_x.size() == point.size() &&
      BitwiseEqual(point.data(), state->best_x)) {
    ++state->phase_repeats;
    state->phase_best_value = std::min(state->phase_best_value, state->best_value);
    return ResidualValue{state->best_value, state->best_residuals};
  }
  try {
    ResidualValue result = (*state->objective)(point);
    ++state->evaluations;
    ++state->phase_evaluations;
    if (!std::isfinite(result.value)) {
      throw std::domain_error("Minimize: objective returned " + FormatValue(result.value) +
                              " at x = " + FormatVector(point) + ": must be finite");
    }
    // Strictly lower: the first of equal values wins, which keeps the run deterministic.
    if (result.value < state->phase_best_value) state->phase_best_value = result.value;
    if (result.value < state->best_value) {
      state->best_value = result.value;
      state->best_x = point;
      state->best_residuals = result.residuals;
    }
    return result;
  } catch (...) {
    state->error = std::current_exception();
    return std::nullopt;
  }
}

// NLopt's objective callback. Never throws: NLopt's own catch-all would replace the objective's
// exception by a bare "nlopt failure", so the exception is kept and re-thrown by Minimize.
double EvaluateForNlopt(unsigned n, const double* x, double* /*gradient: derivative-free*/,
                        void* data) {
  auto* state = static_cast<EvaluationState*>(data);
  const std::optional<ResidualValue> result = EvaluatePoint(state, std::vector<double>(x, x + n));
  if (!result) {
    // HUGE_VAL never becomes NLopt's best point, and force_stop ends the phase at once.
    state->running->force_stop();
    return HUGE_VAL;
  }
  return result->value;
}

// Maps a normal NLopt return to a status and the reason text.
std::pair<OptimizerStatus, std::string> DescribeResult(nlopt::result result, int budget,
                                                       const OptimizerOptions& options) {
  switch (result) {
    case nlopt::SUCCESS:
      return {OptimizerStatus::kConverged, "converged"};
    case nlopt::STOPVAL_REACHED:
      return {OptimizerStatus::kStopValueReached,
              "objective reached the stop value " + FormatValue(options.stop_value.value_or(0))};
    case nlopt::FTOL_REACHED:
      return {OptimizerStatus::kConverged,
              "relative f tolerance " + FormatValue(options.relative_f_tolerance) + " reached"};
    case nlopt::XTOL_REACHED:
      return {OptimizerStatus::kConverged, "x tolerance reached"};
    case nlopt::MAXEVAL_REACHED:
      return {OptimizerStatus::kMaxEvaluationsReached,
              "maximum evaluations (" + std::to_string(budget) + ") reached"};
    default:
      return {OptimizerStatus::kFailure,
              "unexpected NLopt result " + std::to_string(static_cast<int>(result))};
  }
}

// Resets the phase counters of `state` for a phase with `budget` evaluations.
void BeginPhase(int budget, EvaluationState* state) {
  state->budget_spent = false;
  state->phase_budget = budget;
  state->phase_repeats = 0;
  state->phase_evaluations = 0;
  state->phase_best_value = std::numeric_limits<double>::infinity();
}

// Re-throws the objective's exception, lets a stop request or a spent budget override the
// algorithm's own status, and writes the phase's summary line.
void FinishPhase(int budget, const EvaluationState& state, OptimizerPhaseSummary* phase) {
  if (state.error) std::rethrow_exception(state.error);
  if (state.stopped) {
    phase->status = OptimizerStatus::kStopped;
    phase->message = "stopped on request";
  } else if (state.budget_spent) {
    phase->status = OptimizerStatus::kMaxEvaluationsReached;
    phase->message = "maximum evaluations (" + std::to_string(budget) + ") reached";
  }
  phase->evaluations = state.phase_evaluations;
  phase->best_value = state.phase_best_value;
  phase->message = std::string(Entry(phase->algorithm).name) + ": " + phase->message + " after " +
                   std::to_string(phase->evaluations) + " evaluations";
  if (state.phase_repeats > 0) {
    phase->message += " (and " + std::to_string(state.phase_repeats) +
                      " repeats of the best point, not re-evaluated)";
  }
  phase->message += ", best value " + FormatValue(phase->best_value);
}

// Runs one NLopt phase from x; the best point seen is tracked in `state`, not taken from NLopt.
OptimizerPhaseSummary RunNloptPhase(OptimizerAlgorithm algorithm, int budget, std::vector<double> x,
                                    const std::vector<double>& lower,
                                    const std::vector<double>& upper,
                                    const OptimizerOptions& options, EvaluationState* state) {
  const unsigned n = static_cast<unsigned>(x.size());
  nlopt::opt opt(Entry(algorithm).nlopt_algorithm, n);
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  opt.set_maxeval(budget);
  if (options.stop_value) opt.set_stopval(*options.stop_value);
  if (!IsGlobalAlgorithm(algorithm)) {
    // Tolerances apply to the local phase only; see OptimizerOptions::relative_x_tolerance.
    opt.set_xtol_rel(options.relative_x_tolerance);
    opt.set_xtol_abs(options.absolute_x_tolerance);
    opt.set_ftol_rel(options.relative_f_tolerance);
    std::vector<double> step(n);
    for (unsigned i = 0; i < n; ++i) {
      step[i] = options.initial_step_fraction * (upper[i] - lower[i]);
    }
    opt.set_initial_step(step);
  }
  opt.set_min_objective(EvaluateForNlopt, state);
  // Seeded per phase so that a replay draws the same random numbers whatever ran before.
  nlopt::srand(static_cast<unsigned long>(options.seed));

  state->running = &opt;
  BeginPhase(budget, state);
  OptimizerPhaseSummary phase;
  phase.algorithm = algorithm;
  double final_value = 0.0;
  try {
    const nlopt::result result = opt.optimize(x, final_value);
    std::tie(phase.status, phase.message) = DescribeResult(result, budget, options);
  } catch (const nlopt::roundoff_limited&) {
    phase.status = OptimizerStatus::kRoundoffLimited;
    phase.message = "stopped by round-off (best point kept)";
  } catch (const nlopt::forced_stop&) {
    phase.status = OptimizerStatus::kFailure;
    phase.message = "forced stop";
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& error) {
    // NLopt reports its own failures and rejected arguments as std::runtime_error and
    // std::invalid_argument; the objective cannot reach here (EvaluateForNlopt catches).
    phase.status = OptimizerStatus::kFailure;
    phase.message = std::string("NLopt failed: ") + error.what();
  }
  state->running = nullptr;
  // Checked whatever optimize() returned: an algorithm may report its budget even when forced.
  FinishPhase(budget, *state, &phase);
  return phase;
}

// Runs one Levenberg-Marquardt phase from x (least_squares.h).
OptimizerPhaseSummary RunLeastSquaresPhase(int budget, const std::vector<double>& x,
                                           const std::vector<double>& lower,
                                           const std::vector<double>& upper,
                                           const OptimizerOptions& options,
                                           EvaluationState* state) {
  BeginPhase(budget, state);
  LeastSquaresOptions least_squares;
  least_squares.jacobian_step = options.jacobian_step;
  least_squares.minimum_steps = options.minimum_jacobian_steps;
  least_squares.relative_x_tolerance = options.relative_x_tolerance;
  least_squares.absolute_x_tolerance = options.absolute_x_tolerance;
  least_squares.relative_f_tolerance = options.relative_f_tolerance;
  if (options.prefetch) {
    // Only the points this phase will evaluate: within its budget, not the kept best point.
    least_squares.prefetch = [&options, state](const std::vector<std::vector<double>>& points) {
      std::vector<std::vector<double>> wanted;
      int left = state->phase_budget - state->phase_evaluations;
      for (const std::vector<double>& p : points) {
        if (left <= 0) break;
        if (state->best_x.size() == p.size() && BitwiseEqual(p.data(), state->best_x)) continue;
        wanted.push_back(p);
        --left;
      }
      options.prefetch(wanted);
    };
  }
  bool stop_value_reached = false;
  auto evaluate = [&](const std::vector<double>& point) -> std::optional<ResidualValue> {
    if (stop_value_reached) return std::nullopt;
    std::optional<ResidualValue> result = EvaluatePoint(state, point);
    if (result && options.stop_value && result->value <= *options.stop_value) {
      stop_value_reached = true;
    }
    return result;
  };
  const LeastSquaresResult result = LevenbergMarquardt(evaluate, x, lower, upper, least_squares);
  OptimizerPhaseSummary phase;
  phase.algorithm = OptimizerAlgorithm::kLevenbergMarquardt;
  if (stop_value_reached) {
    phase.status = OptimizerStatus::kStopValueReached;
    phase.message = "objective reached the stop value " + FormatValue(*options.stop_value);
  } else if (result.end == LeastSquaresEnd::kStartFailed) {
    phase.status = OptimizerStatus::kFailure;
    phase.message = result.message;
  } else {
    phase.status = OptimizerStatus::kConverged;
    phase.message = result.message;
  }
  phase.message += " (" + std::to_string(result.iterations) + " Jacobians)";
  FinishPhase(budget, *state, &phase);
  return phase;
}

OptimizerPhaseSummary RunPhase(OptimizerAlgorithm algorithm, int budget, std::vector<double> x,
                               const std::vector<double>& lower, const std::vector<double>& upper,
                               const OptimizerOptions& options, EvaluationState* state) {
  if (NeedsResiduals(algorithm)) {
    return RunLeastSquaresPhase(budget, x, lower, upper, options, state);
  }
  return RunNloptPhase(algorithm, budget, std::move(x), lower, upper, options, state);
}

}  // namespace

const std::vector<OptimizerAlgorithm>& AllOptimizerAlgorithms() {
  static const std::vector<OptimizerAlgorithm> all = [] {
    std::vector<OptimizerAlgorithm> algorithms;
    for (const AlgorithmEntry& entry : kAlgorithms) algorithms.push_back(entry.algorithm);
    return algorithms;
  }();
  return all;
}

std::string OptimizerAlgorithmName(OptimizerAlgorithm algorithm) { return Entry(algorithm).name; }

OptimizerAlgorithm ParseOptimizerAlgorithm(const std::string& key, const std::string& value) {
  for (const AlgorithmEntry& entry : kAlgorithms) {
    if (value == entry.name) return entry.algorithm;
  }
  throw ConfigError(key + " = \"" + value + "\": must be one of " +
                    AlgorithmList([](const AlgorithmEntry&) { return true; }));
}

bool IsGlobalAlgorithm(OptimizerAlgorithm algorithm) { return Entry(algorithm).global; }

bool NeedsResiduals(OptimizerAlgorithm algorithm) { return Entry(algorithm).least_squares; }

std::string OptimizerStatusName(OptimizerStatus status) {
  switch (status) {
    case OptimizerStatus::kNotRun:
      return "not-run";
    case OptimizerStatus::kConverged:
      return "converged";
    case OptimizerStatus::kStopValueReached:
      return "stop-value-reached";
    case OptimizerStatus::kMaxEvaluationsReached:
      return "max-evaluations-reached";
    case OptimizerStatus::kRoundoffLimited:
      return "roundoff-limited";
    case OptimizerStatus::kStopped:
      return "stopped";
    case OptimizerStatus::kFailure:
      return "failure";
  }
  TRIAXCAL_CHECK(false && "OptimizerStatus missing from OptimizerStatusName");
  return "";
}

void OptimizerOptions::Validate() const {
  if (global_algorithm && !IsGlobalAlgorithm(*global_algorithm)) {
    throw ConfigError("optimizer.global_algorithm = \"" +
                      OptimizerAlgorithmName(*global_algorithm) + "\": must be one of " +
                      AlgorithmList([](const AlgorithmEntry& entry) { return entry.global; }));
  }
  if (local_algorithm && IsGlobalAlgorithm(*local_algorithm)) {
    throw ConfigError("optimizer.local_algorithm = \"" + OptimizerAlgorithmName(*local_algorithm) +
                      "\": must be one of " +
                      AlgorithmList([](const AlgorithmEntry& entry) { return !entry.global; }));
  }
  if (!global_algorithm && !local_algorithm) {
    throw ConfigError(
        "optimizer.local_algorithm = none: must be set when optimizer.global_algorithm is none");
  }
  RequirePositive("optimizer.global_max_evaluations", global_max_evaluations);
  RequirePositive("optimizer.max_evaluations", max_evaluations);
  RequireNonNegative("optimizer.relative_x_tolerance", relative_x_tolerance);
  RequireNonNegative("optimizer.absolute_x_tolerance", absolute_x_tolerance);
  RequireNonNegative("optimizer.relative_f_tolerance", relative_f_tolerance);
  if (stop_value && !std::isfinite(*stop_value)) {
    throw ConfigError("optimizer.stop_value = " + FormatValue(*stop_value) + ": must be finite");
  }
  if (local_restarts < 0 || local_restarts > 100) {
    throw ConfigError("optimizer.local_restarts = " + std::to_string(local_restarts) +
                      ": must be an integer in [0, 100]");
  }
  if (!(initial_step_fraction > 0.0 && initial_step_fraction <= 0.5)) {
    throw ConfigError("optimizer.initial_step_fraction = " + FormatValue(initial_step_fraction) +
                      ": must be in (0, 0.5]");
  }
  if (!(jacobian_step > 0.0 && jacobian_step <= 0.5)) {
    throw ConfigError("optimizer.jacobian_step = " + FormatValue(jacobian_step) +
                      ": must be in (0, 0.5]");
  }
}

namespace {

OptimizerSummary MinimizeResiduals(const ResidualObjective& objective, bool gives_residuals,
                                   std::vector<double> x0, const std::vector<double>& lower,
                                   const std::vector<double>& upper,
                                   const OptimizerOptions& options,
                                   const std::atomic<bool>* stop_requested) {
  options.Validate();
  CheckBoundsAndStart(x0, lower, upper);
  if (options.local_algorithm && NeedsResiduals(*options.local_algorithm) && !gives_residuals) {
    throw ConfigError("optimizer.local_algorithm = \"" +
                      OptimizerAlgorithmName(*options.local_algorithm) +
                      "\": needs an objective that gives its residuals (a sum of squares)");
  }

  EvaluationState state;
  state.objective = &objective;
  state.stop_requested = stop_requested;
  state.lower = &lower;
  state.upper = &upper;

  OptimizerSummary summary;
  summary.message.clear();
  auto record = [&summary](const OptimizerPhaseSummary& phase) {
    if (!summary.message.empty()) summary.message += "; ";
    summary.message += phase.message;
    summary.status = phase.status;
    summary.phases.push_back(phase);
  };

  bool run_local = options.local_algorithm.has_value();
  if (options.global_algorithm) {
    record(RunPhase(*options.global_algorithm, options.global_max_evaluations, x0, lower, upper,
                    options, &state));
    const OptimizerStatus status = summary.status;
    if (status == OptimizerStatus::kStopped || status == OptimizerStatus::kStopValueReached) {
      run_local = false;
    }
  }
  if (run_local) {
    // Polish from the best point seen so far, which may be better than NLopt's final point.
    const std::vector<double> start = std::isfinite(state.best_value) ? state.best_x : x0;
    record(RunPhase(*options.local_algorithm, options.max_evaluations, start, lower, upper, options,
                    &state));
    int budget_left = options.max_evaluations - summary.phases.back().evaluations;
    for (int restart = 1; restart <= options.local_restarts; ++restart) {
      const OptimizerStatus status = summary.phases.back().status;
      // Only a phase that stopped on a tolerance (or round-off) is restarted: a spent budget,
      // a stop request, a reached stop value or a failure ends the search.
      if (status != OptimizerStatus::kConverged && status != OptimizerStatus::kRoundoffLimited) {
        break;
      }
      if (budget_left <= 0 || !std::isfinite(state.best_value)) break;
      const double before = state.best_value;
      OptimizerPhaseSummary phase = RunPhase(*options.local_algorithm, budget_left, state.best_x,
                                             lower, upper, options, &state);
      phase.message = "restart " + std::to_string(restart) + " of " + phase.message;
      budget_left -= phase.evaluations;
      record(phase);
      // A restart that did not improve the best value meaningfully: converged for good.
      const double gain = before - state.best_value;
      if (!(gain > options.relative_f_tolerance * std::fabs(before))) break;
    }
  }

  summary.best_x = std::isfinite(state.best_value) ? state.best_x : x0;
  summary.best_value = state.best_value;
  summary.evaluations = state.evaluations;
  return summary;
}

}  // namespace

OptimizerSummary Minimize(const std::function<double(const std::vector<double>&)>& objective,
                          std::vector<double> x0, const std::vector<double>& lower,
                          const std::vector<double>& upper, const OptimizerOptions& options,
                          const std::atomic<bool>* stop_requested) {
  const ResidualObjective value_only = [&objective](const std::vector<double>& x) {
    return ResidualValue{objective(x), {}};
  };
  return MinimizeResiduals(value_only, false, std::move(x0), lower, upper, options, stop_requested);
}

OptimizerSummary Minimize(const ResidualObjective& objective, std::vector<double> x0,
                          const std::vector<double>& lower, const std::vector<double>& upper,
                          const OptimizerOptions& options,
                          const std::atomic<bool>* stop_requested) {
  return MinimizeResiduals(objective, true, std::move(x0), lower, upper, options, stop_requested);
}

}  // namespace triaxcal::calibrate
