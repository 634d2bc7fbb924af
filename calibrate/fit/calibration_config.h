// Job files of `triaxcal calibrate`: which tests to fit, what to vary, how to score and search.
// JSON with the unit in every key name; every key validated, unknown keys rejected, errors naming
// key, value and rule (ConfigError, exit code 2). experiments/README.md documents the schema for
// users; this comment is the reference.
//
//   "simulation":  the sections of a `triaxcal run` job (sample, contact, walls, test, servo,
//                  engine; calibrate/job/config.h), parsed by the same code. Per-condition keys are
//                  refused here: test.confining_kPa and test.drainage (they come from each
//                  condition) and, when "densities" is given, sample.porosity (per density).
//                  contact gives the value of every model parameter that "parameters" does not
//                  name. Walls without their own kn_N_per_m / kn_over_ks (shear_modulus_MPa /
//                  poisson_ratio) follow the candidate's.
//   "densities":   [{"name": "loose", "porosity": <parameter>}, ...]; default: one density
//                  "default" at simulation.sample.porosity. A density is one DEM porosity; its
//                  packings are made per (confining pressure, seed).
//   "density_map": instead of "densities" (DensityMap below): {"variable": "void_ratio" |
//                  "relative_density_pct", "reference": x0, "porosity_at_reference": <parameter>,
//                  "porosity_slope": <parameter>}; every condition's DEM porosity is
//                  porosity_at_reference + porosity_slope (x - x0), x its lab test's
//                  void_ratio_initial or relative_density_pct (a synthetic condition gives
//                  "void_ratio" or "relative_density_pct"); conditions name no density.
//   "conditions":  non-empty list, one triaxial test each:
//                  lab:       {"lab_metadata": "<path to a data/lab test .json>", "name"?,
//                              "density"?, "axial_strain_end_pct"?}
//                             (confining pressure and drainage from the metadata; path relative to
//                             the job file's folder; name defaults to "<data_set>_<test_id>")
//                  synthetic: {"confining_kPa": 100, "drainage": "drained", "name"?, "density"?,
//                              "axial_strain_end_pct"?, "void_ratio"? |
//                              "relative_density_pct"?}  (only with "synthetic_reference")
//                  "density" may be left out when there is one density; axial_strain_end_pct
//                  defaults to simulation.test.axial_strain_end_pct. Names are [A-Za-z0-9_.-]+,
//                  unique (they name output folders).
//   "synthetic_reference": present = a twin experiment: the reference curves are simulated by
//                  triaxcal itself and labelled synthetic everywhere. Lab and synthetic conditions
//                  are never mixed in one job.
//                  {"seed": <packing seed, != simulation.sample.seed>,
//                   "parameters": {"friction", "kn_N_per_m", "kn_over_ks", "bond_tensile_N",
//                                  "bond_shear_over_tensile", and those of the law's other
//                                  parameters that "parameters" names}  (numbers; default
//                                  simulation's),
//                   "porosity": {"<density>": n}  (default the density's fixed porosity; required
//                                                  for a density whose porosity is calibrated),
//                   "score_truth": true  (the truth simulated with the calibration's packings
//                                         once at the end; SyntheticReference)}
//   "parameters":  {"friction", "kn_N_per_m", "kn_over_ks", "bond_tensile_N": <parameter>,
//                   "rolling_friction", "shear_modulus_MPa", "poisson_ratio",
//                   "normal_exponent": <parameter>
//                   (optional: named, they become parameters; the last three need
//                   simulation.contact.model "hertz", which leaves kn and kn/ks unread, so they
//                   must stay fixed),
//                   "bond_shear_over_tensile": number > 0 (bond shear strength = this x tensile;
//                   default simulation.contact's ratio, or 1 without bonds)}
//                  <parameter> = a number (fixed) | {"fixed": v} |
//                                {"initial": v, "lower": a, "upper": b, "log": false}
//   "objective":   {"grid_points": 50, "modulus": "E50" | "initial_tangent",
//                   "initial_tangent_strain_pct": 0.1, "failure_penalty": 10,
//                   "weights": {"deviator_nrmse": 1, "peak": 1, "modulus": 1, "volumetric": 0,
//                               "pore_pressure": 0},
//                   "packing_seeds": [simulation.sample.seed]}   (calibrate/fit/objective.h; the
//                   seeds: 1-16 distinct integers, not the synthetic reference's; a candidate's
//                   curves are the mean over their packings)
//   "optimizer":   {"global_algorithm": null, "global_max_evaluations": 1000,
//                   "local_algorithm": "bobyqa", "max_evaluations": 300,
//                   "relative_x_tolerance": 0, "absolute_x_tolerance": 0.001,
//                   "relative_f_tolerance": 0.0001, "stop_value": null, "seed": 1,
//                   "initial_step_fraction": 0.1, "local_restarts": 0, "jacobian_step": 0.02,
//                   "porosity_step_tolerances": 3}
//                  (calibrate/fit/optimizer.h; algorithm names there; null or "none" skips a phase;
//                  x tolerances are in the unit box of calibrate/fit/parameter_space.h;
//                  jacobian_step: levenberg-marquardt only, calibrate/fit/least_squares.h;
//                  porosity_step_tolerances in [0, 20]: calibrate/fit/porosity_steps.h)
//   "identifiability": {"enabled": true, "relative_step": 0.05, "correlation_threshold": 0.9,
//                   "min_output_sensitivity": 0.01, "max_relative_uncertainty": 0.25,
//                   "scatter_seeds": [two seeds after simulation.sample.seed that no other
//                                     packing uses],
//                   "better_neighbour_continuations": 2}
//   "evaluation":  {"workers": 0, "threads_per_run": 0}  (calibrate/evaluation.h BatchOptions;
//                  0 = chosen from the cores, see calibrate/commands/calibrate_command.cpp)
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/evaluation.h"
#include "calibrate/fit/identifiability.h"
#include "calibrate/fit/objective.h"
#include "calibrate/fit/optimizer.h"
#include "calibrate/fit/parameter_space.h"
#include "calibrate/io/checksum.h"
#include "calibrate/job/config.h"
#include "calibrate/lab/lab_data.h"

namespace triaxcal::calibrate {

inline constexpr const char* kCalibrationJobFormat = "triaxcal-calibration-job/1";

// Names of the model parameters, in the order they appear in ParameterSpace (the porosities of
// the densities follow them, "porosity_<density>").
inline constexpr const char* kFrictionName = "friction";
inline constexpr const char* kNormalStiffnessName = "kn_N_per_m";
inline constexpr const char* kStiffnessRatioName = "kn_over_ks";
inline constexpr const char* kBondTensileName = "bond_tensile_N";
// Its index in a candidate's values (and in ParameterSpace): the fourth of the four above.
inline constexpr std::size_t kBondTensileIndex = 3;
// The contact law's other parameters follow the four above, in this order, only when the job's
// "parameters" names them (so that a linear job's history.csv and journal stay as they were).
inline constexpr const char* kRollingFrictionName = "rolling_friction";
inline constexpr const char* kShearModulusName = "shear_modulus_MPa";
inline constexpr const char* kPoissonRatioName = "poisson_ratio";
inline constexpr const char* kNormalExponentName = "normal_exponent";

struct DensitySpec {
  std::string name;
  // Index of its porosity in CalibrationJob::parameters.
  std::size_t porosity_parameter = 0;
};

enum class ReferenceKind { kLab, kSynthetic };

struct ConditionSpec {
  std::string name;
  std::size_t density = 0;  // index into CalibrationJob::densities
  kernel::Drainage drainage = kernel::Drainage::kDrained;
  double confining_stress = 0.0;  // Pa
  double axial_strain_end = 0.0;  // fraction
  // Lab conditions: the path as written, the path resolved against the job's folder, the test.
  std::string lab_metadata;
  std::string lab_metadata_path;
  LabTest lab;
  // With a density map: the lab's value of the map's variable for this test (its void ratio or
  // relative density, %), or conditions[].void_ratio / relative_density_pct of a synthetic one.
  double density_variable = 0.0;
};

// "density_map": the DEM porosity of every condition from its lab density, linear in the lab's
// void ratio e (or relative density Dr, %) with two calibrated coefficients:
//   n_DEM = porosity_at_reference + porosity_slope (x - reference),  x = e or Dr.
// A calibration then gives the porosity for any lab density, not only the fitted ones.
struct DensityMap {
  std::string variable;                 // "void_ratio" or "relative_density_pct"
  double reference = 0.0;               // x at which porosity_at_reference applies
  std::size_t intercept_parameter = 0;  // "porosity_at_reference" in CalibrationJob::parameters
  std::size_t slope_parameter = 0;      // "porosity_slope"
};

struct SyntheticReference {
  // The reference's packing seeds ("seed": one; "seeds": several, whose curves are averaged per
  // condition like a candidate's over objective.packing_seeds). seed == seeds.front().
  std::uint64_t seed = 0;
  std::vector<std::uint64_t> seeds;
  // Values of every parameter of CalibrationJob::parameters (same order).
  std::vector<double> values;
  double bond_shear_over_tensile = 1.0;
  // After the search (and the identifiability analysis), simulate the true parameters with the
  // calibration's packings, one evaluation: a truth scoring below the fit means the search
  // stopped short of a better point; above it, that the fit absorbed the scatter between the
  // reference's packings and the calibration's, so its error is the sample's.
  bool score_truth = true;
};

// "seed 1001" or "seeds 1001, 1002 (curves averaged)", for logs, notes and metadata.
std::string SeedsDescription(const SyntheticReference& reference);

struct CalibrationJob {
  // The simulation settings shared by every condition (confining stress, drainage, strain end and
  // porosity are set per condition).
  RunConfig simulation;
  // Walls take the candidate's kn and kn/ks unless the job's walls section set them.
  bool walls_follow_normal_stiffness = true;
  bool walls_follow_stiffness_ratio = true;
  // Hertz-Mindlin walls take the candidate's G and nu unless the job's walls section set them.
  bool walls_follow_shear_modulus = true;
  bool walls_follow_poisson_ratio = true;
  bool walls_follow_normal_exponent = true;
  // One entry, "density_map", when the job has a density map.
  std::vector<DensitySpec> densities;
  std::optional<DensityMap> density_map;
  std::vector<ConditionSpec> conditions;
  ReferenceKind reference = ReferenceKind::kLab;
  SyntheticReference synthetic;  // used when reference == kSynthetic
  // friction, kn_N_per_m, kn_over_ks, bond_tensile_N, the named ones of rolling_friction,
  // shear_modulus_MPa, poisson_ratio and normal_exponent, porosity_<density>..., in this order.
  ParameterSpace parameters;
  double bond_shear_over_tensile = 1.0;
  ObjectiveOptions objective;
  // objective.packing_seeds: every candidate is simulated with the packings of each of these
  // seeds and its curves averaged per condition before they are compared (calibrate/
  // calibrate/fit/packing_average.h); default {simulation.sample.seed}. More seeds cut the
  // calibration side's sample-to-sample scatter by sqrt(count), at count times the cost.
  std::vector<std::uint64_t> packing_seeds;
  OptimizerOptions optimizer;
  // optimizer.porosity_step_tolerances and, per free coordinate of `parameters`, the
  // finite-difference step it gives a porosity parameter (0 for the others): the Jacobian's
  // least step (in the unit box: optimizer.minimum_jacobian_steps) and the identifiability
  // analysis' step (calibrate/fit/porosity_steps.h).
  double porosity_step_tolerances = 0.0;
  std::vector<double> porosity_steps;
  IdentifiabilityOptions identifiability;
  BatchOptions evaluation;
  // The job with every default filled in (resolved.json), and its fingerprint: a hash of
  // everything that changes an evaluation's result, so that a journal is resumed only by the job
  // that wrote it. Thread counts and the evaluation budgets are left out of it: results do not
  // depend on the former, and raising a budget continues the same deterministic search.
  nlohmann::json resolved;
  std::string fingerprint;
};

// Parses a job document; relative lab paths are resolved against `job_folder`. Loads and checks
// every lab test (calibrate/lab/lab_data.h). Throws ConfigError (see the file comment).
// `evaluate_only`: a job whose parameters are all fixed is taken (a prediction: the calibration
// then evaluates that one point, calibrate/commands/predict_command.cpp); otherwise refused.
CalibrationJob ParseCalibrationJob(const nlohmann::json& document, const std::string& job_folder,
                                   bool evaluate_only = false);

// Reads and parses a job file; messages start with "<path>: ".
CalibrationJob LoadCalibrationJob(const std::string& path);

// The DEM porosity of condition `condition` at `values` (CalibrationJob::parameters order): its
// density's porosity parameter, or the density map at its lab density.
double ConditionPorosity(const CalibrationJob& job, std::size_t condition,
                         const std::vector<double>& values);

// The kernel options of one condition of a candidate: `values` in CalibrationJob::parameters
// order (physical), `seed` the packing seed. The packing itself is set by the caller.
kernel::TriaxialOptions ConditionOptions(const CalibrationJob& job, std::size_t condition,
                                         const std::vector<double>& values,
                                         double bond_shear_over_tensile, std::uint64_t seed);

}  // namespace triaxcal::calibrate
