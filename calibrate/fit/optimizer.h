// Derivative-free bounded minimisation for calibration: a thin wrapper over NLopt (and over the
// least-squares method of least_squares.h) that the rest of triaxcal reads through
// OptimizerOptions and OptimizerSummary. NLopt itself is included only by optimizer.cpp.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/fit/least_squares.h"

namespace triaxcal::calibrate {

// The NLopt algorithms a job file may name. Local ones start from a point and use
// OptimizerOptions::initial_step_fraction; global ones search the whole box and need only the
// bounds. All are derivative-free: a DEM objective has no gradient.
enum class OptimizerAlgorithm {
  kBobyqa,      // "bobyqa": NLopt LN_BOBYQA, Powell's quadratic trust-region model.
  kSubplex,     // "subplex": NLopt LN_SBPLX, Rowan's Nelder-Mead on subspaces.
  kNelderMead,  // "nelder-mead": NLopt LN_NELDERMEAD, the simplex method with bounds.
  kCobyla,      // "cobyla": NLopt LN_COBYLA, Powell's linear approximations.
  kDirectL,     // "direct-l": NLopt GN_DIRECT_L, locally biased DIRECT; deterministic.
  kCrs2,        // "crs2": NLopt GN_CRS2_LM, controlled random search; uses the seed.
  kIsres,       // "isres": NLopt GN_ISRES, evolution strategy; uses the seed.
  // "levenberg-marquardt": bounded Levenberg-Marquardt on the residuals (least_squares.h), not
  // NLopt; local; needs an objective that gives its residuals (the residual Minimize below).
  kLevenbergMarquardt,
};

// Every exposed algorithm, in the order above (for tests and help texts).
const std::vector<OptimizerAlgorithm>& AllOptimizerAlgorithms();

// The job-file name of an algorithm, e.g. "nelder-mead".
std::string OptimizerAlgorithmName(OptimizerAlgorithm algorithm);

// Parses a job-file name. `key` is the key path used in the error, e.g.
// "optimizer.local_algorithm". Throws ConfigError:
// 'optimizer.local_algorithm = "bobyqa2": must be one of bobyqa, subplex, ...'.
OptimizerAlgorithm ParseOptimizerAlgorithm(const std::string& key, const std::string& value);

// True for DIRECT-L, CRS2 and ISRES: they search the whole box and ignore the start point.
bool IsGlobalAlgorithm(OptimizerAlgorithm algorithm);

// True for Levenberg-Marquardt: it needs the residuals, not only the value.
bool NeedsResiduals(OptimizerAlgorithm algorithm);

struct OptimizerOptions {
  // Global phase, run first over the whole box; none (the default) skips it. A DEM objective
  // costs minutes per evaluation, so the global phase is opt-in.
  std::optional<OptimizerAlgorithm> global_algorithm;
  // Evaluation budget of the global phase, which stops only on this budget, stop_value or the
  // stop flag: the x and f tolerances below are not given to it, because CRS2's test looks at a
  // single trial step and can end the search early (on Rosenbrock, seed 4: error 2e-3 after 644
  // of 5000 evaluations). 1000 lets DIRECT-L or CRS2 resolve a basin in 2-6 dimensions.
  int global_max_evaluations = 1000;
  // Local phase, started from the global phase's best point (or from x0 without one); none runs
  // the global phase alone. BOBYQA is the default: it needs the fewest evaluations on smooth
  // bounded problems (NLopt's own recommendation for derivative-free local work).
  std::optional<OptimizerAlgorithm> local_algorithm = OptimizerAlgorithm::kBobyqa;
  // Evaluation budget of the local phase. BOBYQA converges in a few hundred evaluations in up to
  // ~6 parameters.
  int max_evaluations = 300;
  // Local phase: stop when a step changes every parameter by less than this fraction of its value
  // (NLopt xtol_rel); 0 disables. 1e-4 is below the run-to-run scatter of a DEM triaxial test.
  double relative_x_tolerance = 1e-4;
  // Local phase: stop when a step changes every parameter by less than this, in the caller's
  // (possibly log) units (NLopt xtol_abs); 0 disables. Needed for parameters near 0, where a
  // relative tolerance never fires.
  double absolute_x_tolerance = 0.0;
  // Local phase: stop when an iteration changes the objective by less than this fraction of its
  // value (NLopt ftol_rel); 0 disables.
  double relative_f_tolerance = 1e-6;
  // Stop as soon as the objective is at or below this value (NLopt stopval); none disables. Use it
  // when a misfit below the lab scatter is good enough.
  std::optional<double> stop_value;
  // Seed of NLopt's random generator (nlopt::srand), set before each phase so that CRS2 and ISRES
  // repeat exactly; a resumed run relies on that to replay its journal.
  std::uint64_t seed = 1;
  // First step of a local method in each parameter, as a fraction of that parameter's bound width.
  // Must be in (0, 0.5]: BOBYQA needs twice the step to fit inside the bounds. 0.1 explores a
  // tenth of the box before the model narrows in.
  double initial_step_fraction = 0.1;
  // Restarts of the local phase: when it stops on a tolerance (not on its budget), it is started
  // again from the best point with a fresh initial step, at most this many times, until a
  // restart improves the best value by no more than relative_f_tolerance of it (or by nothing
  // when that is 0). Every restart spends the same max_evaluations budget (the local phase's
  // total). 0 = no restart. On a DEM objective BOBYQA's trust region shrinks to the scale of the
  // objective's roughness and stops short in long shallow valleys (friction-bond, kn-kn/ks): a
  // restart rebuilds the model at the full step and walks on (docs/how_the_defaults_were_chosen.md,
  // "Optimiser").
  int local_restarts = 0;
  // Levenberg-Marquardt only: forward-difference step of its Jacobian, as a fraction of each
  // parameter's bound width, in (0, 0.5]. 0.02 moves kn by ~7 % on a log range of 10-300 kN/m and
  // friction by 0.018 on [0.1, 1]: steps of the size the identifiability analysis differences
  // with, well above the roughness of a DEM objective under common random numbers.
  double jacobian_step = 0.02;
  // Levenberg-Marquardt only: per coordinate, the least forward-difference step in the unit box
  // (empty, or one entry per coordinate; 0: jacobian_step alone), for parameters whose effect
  // is quantised more coarsely than jacobian_step (calibrate/fit/porosity_steps.h). Not a
  // setting of the job: the calibration sets it.
  std::vector<double> minimum_jacobian_steps;
  // Told the points Levenberg-Marquardt is about to evaluate one after another (a Jacobian's
  // finite-difference points, within the phase's budget), so that an objective that can runs
  // them in one batch; may be empty. Not a setting of the job: the calibration sets it.
  std::function<void(const std::vector<std::vector<double>>&)> prefetch;

  // Throws ConfigError naming the field, its value and the rule, e.g.
  // "optimizer.max_evaluations = 0: must be > 0".
  void Validate() const;
};

enum class OptimizerStatus {
  kNotRun,                 // Minimize was not called.
  kConverged,              // An x or f tolerance was met (or NLopt reported plain success).
  kStopValueReached,       // The objective reached OptimizerOptions::stop_value.
  kMaxEvaluationsReached,  // The phase used its whole budget.
  kRoundoffLimited,        // NLopt could not progress for round-off; best_x is still usable.
  kStopped,                // The caller's stop flag was raised; best_x is the best so far.
  kFailure,                // NLopt failed (see message); best_x is the best seen, if any.
};

// "not-run", "converged", "stop-value-reached", "max-evaluations-reached", "roundoff-limited",
// "stopped", "failure": the strings written to outputs.
std::string OptimizerStatusName(OptimizerStatus status);

// What one phase (global or local) did.
struct OptimizerPhaseSummary {
  OptimizerAlgorithm algorithm = OptimizerAlgorithm::kBobyqa;
  OptimizerStatus status = OptimizerStatus::kNotRun;
  std::string message;
  // Objective evaluations made in this phase (at most its budget).
  int evaluations = 0;
  // Best value seen in this phase; +inf if none.
  double best_value = std::numeric_limits<double>::infinity();
};

struct OptimizerSummary {
  // The last phase's status, or kStopped / kStopValueReached when that ended the run early.
  OptimizerStatus status = OptimizerStatus::kNotRun;
  // One line per phase, e.g. "bobyqa: relative x tolerance reached after 152 evaluations".
  std::string message = "Minimize was not called.";
  // Best point seen over all phases (the caller's scaling); x0 if nothing was evaluated.
  std::vector<double> best_x;
  // Objective at best_x; +inf if nothing was evaluated.
  double best_value = std::numeric_limits<double>::infinity();
  // Objective evaluations over all phases (calls of the objective; see Minimize on repeats).
  int evaluations = 0;
  // The phases in the order run: global (if any), then local (if any and not skipped).
  std::vector<OptimizerPhaseSummary> phases;
};

// Minimises `objective` over the box [lower, upper], starting from x0, with the global phase and
// then the local phase of `options`. Works in whatever scaling the caller gives (the caller maps
// log-scaled parameters). Deterministic for fixed inputs and seed, so a journaled run replays.
//
// Contract:
// - options.Validate() is called; x0, lower and upper must have the same non-zero size, finite
//   bounds with lower[i] < upper[i], and lower[i] <= x0[i] <= upper[i]; otherwise ConfigError.
// - The objective only sees points inside the box: NLopt's points are clamped to it (DIRECT-L
//   overshoots a bound by round-off). A point bitwise equal to the best so far (where the local
//   phase starts, or a converged population repeats) gets the best value without a call.
// - Each phase's budget is a hard limit on objective calls (NLopt's CRS2 overshoots by one).
// - The objective must return a finite value; a non-finite one stops the run with a
//   std::domain_error naming x. Physics failures should be turned into a finite penalty by the
//   objective (kernel/core/error.h: physics failures are outcomes).
// - An exception thrown by the objective stops NLopt and is re-thrown here unchanged (same type,
//   same message). Evaluations made before it are lost to the summary (a journal keeps them).
// - `stop_requested`, if given, is read before each evaluation; once true, no more evaluations
//   are made and the summary comes back with status kStopped and the best point so far. It may be
//   set from another thread or a signal handler.
// - Not thread-safe across concurrent calls: NLopt's random seed is process-wide.
// - Levenberg-Marquardt needs the residuals: with this overload it is refused (ConfigError).
OptimizerSummary Minimize(const std::function<double(const std::vector<double>&)>& objective,
                          std::vector<double> x0, const std::vector<double>& lower,
                          const std::vector<double>& upper, const OptimizerOptions& options,
                          const std::atomic<bool>* stop_requested = nullptr);

// The same for an objective that also gives its residuals (value = sum of their squares; empty
// residuals for a failed point, whose value is its penalty). Every algorithm accepts it: the
// NLopt ones use the value, Levenberg-Marquardt the residuals too.
using ResidualObjective = std::function<ResidualValue(const std::vector<double>&)>;
OptimizerSummary Minimize(const ResidualObjective& objective, std::vector<double> x0,
                          const std::vector<double>& lower, const std::vector<double>& upper,
                          const OptimizerOptions& options,
                          const std::atomic<bool>* stop_requested = nullptr);

}  // namespace triaxcal::calibrate
