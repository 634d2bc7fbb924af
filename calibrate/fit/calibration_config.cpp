#include "calibrate/fit/calibration_config.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <utility>

#include "calibrate/fit/objective.h"
#include "calibrate/fit/porosity_steps.h"
#include "calibrate/io/input_file.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const std::vector<std::string> kTopKeys = {
    "format",     "simulation", "densities", "density_map",     "conditions", "synthetic_reference",
    "parameters", "objective",  "optimizer", "identifiability", "evaluation"};
const std::vector<std::string> kDensityMapKeys = {"variable", "reference", "porosity_at_reference",
                                                  "porosity_slope"};
constexpr const char* kVoidRatio = "void_ratio";
constexpr const char* kRelativeDensity = "relative_density_pct";
constexpr const char* kMapDensityName = "density_map";
const std::vector<std::string> kDensityKeys = {"name", "porosity"};
const std::vector<std::string> kLabConditionKeys = {"name", "lab_metadata", "density",
                                                    "axial_strain_end_pct"};
const std::vector<std::string> kSyntheticConditionKeys = {"name",
                                                          "density",
                                                          "confining_kPa",
                                                          "drainage",
                                                          "axial_strain_end_pct",
                                                          "void_ratio",
                                                          "relative_density_pct"};
const std::vector<std::string> kSyntheticKeys = {"seed", "seeds", "parameters", "porosity",
                                                 "score_truth"};
const std::vector<std::string> kModelParameterKeys = {
    kFrictionName,     kNormalStiffnessName, kStiffnessRatioName,
    kBondTensileName,  kRollingFrictionName, kShearModulusName,
    kPoissonRatioName, kNormalExponentName,  "bond_shear_over_tensile"};
// The number of model parameters every job has (friction, kn, kn/ks, bond tensile); the law's
// other ones follow them when named.
constexpr std::size_t kAlwaysModelParameters = 4;
const std::vector<std::string> kFreeParameterKeys = {"initial", "lower", "upper", "log"};
const std::vector<std::string> kObjectiveKeys = {
    "grid_points",     "modulus", "initial_tangent_strain_pct",
    "failure_penalty", "weights", "packing_seeds"};
// At most this many packings per condition and candidate: each costs a full run.
constexpr std::size_t kMaxPackingSeeds = 16;
const std::vector<std::string> kWeightKeys = {"deviator_nrmse", "peak", "modulus", "volumetric",
                                              "pore_pressure"};
const std::vector<std::string> kOptimizerKeys = {"global_algorithm",
                                                 "global_max_evaluations",
                                                 "local_algorithm",
                                                 "max_evaluations",
                                                 "relative_x_tolerance",
                                                 "absolute_x_tolerance",
                                                 "relative_f_tolerance",
                                                 "stop_value",
                                                 "seed",
                                                 "initial_step_fraction",
                                                 "local_restarts",
                                                 "jacobian_step",
                                                 "porosity_step_tolerances"};
const std::vector<std::string> kIdentifiabilityKeys = {"enabled",
                                                       "relative_step",
                                                       "correlation_threshold",
                                                       "min_output_sensitivity",
                                                       "max_relative_uncertainty",
                                                       "scatter_seeds",
                                                       "better_neighbour_continuations"};
// Extra packing seeds for the sample-scatter uncertainty when the job names none: two, enough
// for an order of magnitude at the cost of two evaluations.
constexpr int kDefaultScatterSeeds = 2;
const std::vector<std::string> kEvaluationKeys = {"workers", "threads_per_run"};

// Calibration defaults that differ from OptimizerOptions': the optimiser works in the unit box
// (parameter_space.h), where a relative x tolerance means nothing near u = 0; 1e-3 of the box is
// below the resolution any DEM objective has (its noise moves the optimum by more), and a 1e-4
// relative change of the objective is below its noise too.
constexpr double kDefaultAbsoluteXTolerance = 1e-3;
constexpr double kDefaultRelativeXTolerance = 0.0;
constexpr double kDefaultRelativeFTolerance = 1e-4;

std::string ReadText(const std::string& path, const std::string& what) {
  return ReadInputFile(path, what);
}

bool ValidName(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.size() > kMaxNameLength) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

std::string RequireName(const ConfigSection& s, const std::string& key,
                        const std::string& default_name) {
  const json* value = s.Find(key);
  if (value != nullptr && !value->is_string()) {
    ConfigSection::FailValue(s.KeyPath(key), *value, "must be a string");
  }
  const std::string name = value == nullptr ? default_name : value->get<std::string>();
  if (!ValidName(name)) {
    ConfigSection::FailValue(s.KeyPath(key), json(name),
                             "must be a name of 1 to " + std::to_string(kMaxNameLength) +
                                 " letters, digits, '_', '-' and '.' (it names an output folder)");
  }
  return name;
}

// A <parameter>: number (fixed) | {"fixed": v} | {"initial", "lower", "upper", "log"}.
ParameterSpec ParseParameter(const json& value, const std::string& key, const std::string& name,
                             ParameterKind kind) {
  ParameterSpec spec;
  spec.name = name;
  spec.kind = kind;
  if (value.is_number()) {
    spec.fixed = true;
    spec.value = ConfigSection::NumberOf(key, value);
    return spec;
  }
  if (!value.is_object()) {
    ConfigSection::FailValue(key, value,
                             "must be a number (fixed), {\"fixed\": value} or {\"initial\", "
                             "\"lower\", \"upper\", \"log\"}");
  }
  if (value.contains("fixed")) {
    const ConfigSection s(&value, key, {"fixed"});
    spec.fixed = true;
    spec.value = ConfigSection::NumberOf(s.KeyPath("fixed"), value.at("fixed"));
    return spec;
  }
  const ConfigSection s(&value, key, kFreeParameterKeys);
  for (const char* required : {"initial", "lower", "upper"}) {
    if (!s.Has(required)) {
      throw ConfigError(s.KeyPath(required) +
                        ": required for a calibrated parameter (or give "
                        "{\"fixed\": value})");
    }
  }
  spec.fixed = false;
  spec.value = s.Number("initial", 0.0);
  spec.lower = s.Number("lower", 0.0);
  spec.upper = s.Number("upper", 0.0);
  spec.log_scale = s.Bool("log", false);
  return spec;
}

json ParameterJson(const ParameterSpec& spec) {
  if (spec.fixed) return json{{"fixed", spec.value}};
  return json{{"initial", spec.value},
              {"lower", spec.lower},
              {"upper", spec.upper},
              {"log", spec.log_scale}};
}

kernel::Drainage ParseDrainage(const ConfigSection& s, const std::string& key) {
  const json* value = s.Find(key);
  if (value == nullptr)
    throw ConfigError(s.KeyPath(key) + ": required (\"drained\" or \"undrained\")");
  if (*value == "drained") return kernel::Drainage::kDrained;
  if (*value == "undrained") return kernel::Drainage::kUndrained;
  ConfigSection::FailValue(s.KeyPath(key), *value, "must be \"drained\" or \"undrained\"");
}

const char* DrainageText(kernel::Drainage drainage) {
  return drainage == kernel::Drainage::kDrained ? "drained" : "undrained";
}

std::optional<OptimizerAlgorithm> ParseAlgorithm(const ConfigSection& s, const std::string& key,
                                                 std::optional<OptimizerAlgorithm> fallback) {
  const json* value = s.Find(key);
  if (value == nullptr) return fallback;
  if (value->is_null() || *value == "none") return std::nullopt;
  if (!value->is_string()) {
    ConfigSection::FailValue(s.KeyPath(key), *value, "must be an algorithm name, \"none\" or null");
  }
  return ParseOptimizerAlgorithm(s.KeyPath(key), value->get<std::string>());
}

json AlgorithmJson(const std::optional<OptimizerAlgorithm>& algorithm) {
  return algorithm ? json(OptimizerAlgorithmName(*algorithm)) : json();
}

void ParseOptimizer(const ConfigSection& s, OptimizerOptions* o) {
  const OptimizerOptions d;
  o->global_algorithm = ParseAlgorithm(s, "global_algorithm", d.global_algorithm);
  o->local_algorithm = ParseAlgorithm(s, "local_algorithm", d.local_algorithm);
  o->global_max_evaluations =
      static_cast<int>(s.Integer("global_max_evaluations", d.global_max_evaluations, 1, 1000000));
  o->max_evaluations =
      static_cast<int>(s.Integer("max_evaluations", d.max_evaluations, 1, 1000000));
  o->relative_x_tolerance = s.Number("relative_x_tolerance", kDefaultRelativeXTolerance);
  o->absolute_x_tolerance = s.Number("absolute_x_tolerance", kDefaultAbsoluteXTolerance);
  o->relative_f_tolerance = s.Number("relative_f_tolerance", kDefaultRelativeFTolerance);
  const json* stop = s.Find("stop_value");
  if (stop != nullptr && !stop->is_null()) {
    o->stop_value = ConfigSection::NumberOf(s.KeyPath("stop_value"), *stop);
  }
  o->seed = s.Unsigned("seed", d.seed);
  o->initial_step_fraction = s.Number("initial_step_fraction", d.initial_step_fraction);
  o->local_restarts = static_cast<int>(s.Integer("local_restarts", d.local_restarts, 0, 100));
  o->jacobian_step = s.Number("jacobian_step", d.jacobian_step);
  o->Validate();  // its messages use the job's key names ("optimizer.max_evaluations = 0: ...")
}

void ParseObjective(const ConfigSection& s, ObjectiveOptions* o) {
  const ObjectiveOptions d;
  o->grid_points = static_cast<int>(s.Integer("grid_points", d.grid_points, 5, 10000));
  const std::string modulus = s.String("modulus", ModulusKindName(d.modulus));
  if (modulus == "E50") {
    o->modulus = ModulusKind::kE50;
  } else if (modulus == "initial_tangent") {
    o->modulus = ModulusKind::kInitialTangent;
  } else {
    ConfigSection::FailValue(s.KeyPath("modulus"), json(modulus),
                             "must be \"E50\" or \"initial_tangent\"");
  }
  o->initial_tangent_strain_pct =
      s.Number("initial_tangent_strain_pct", d.initial_tangent_strain_pct);
  o->failure_penalty = s.Number("failure_penalty", d.failure_penalty);
  const ConfigSection w = s.Child("weights", kWeightKeys);
  o->deviator_weight = w.Number("deviator_nrmse", d.deviator_weight);
  o->peak_weight = w.Number("peak", d.peak_weight);
  o->modulus_weight = w.Number("modulus", d.modulus_weight);
  o->volumetric_weight = w.Number("volumetric", d.volumetric_weight);
  o->pore_pressure_weight = w.Number("pore_pressure", d.pore_pressure_weight);
  o->Validate();
}

// A list of 1 to kMaxPackingSeeds distinct integer seeds at `key` of `s` (`what` says what
// their mean is), none of them in `forbidden` (whose owner `forbidden_name` names).
std::vector<std::uint64_t> ParseSeedList(const ConfigSection& s, const std::string& name,
                                         const std::string& what,
                                         const std::vector<std::uint64_t>& forbidden,
                                         const std::string& forbidden_name) {
  const json* seeds = s.Find(name);
  TRIAXCAL_CHECK(seeds != nullptr);
  const std::string key = s.KeyPath(name);
  if (!seeds->is_array() || seeds->empty() || seeds->size() > kMaxPackingSeeds) {
    ConfigSection::FailValue(key, *seeds,
                             "must be a list of 1 to " + std::to_string(kMaxPackingSeeds) +
                                 " packing seeds (" + what + ")");
  }
  std::vector<std::uint64_t> out;
  for (std::size_t i = 0; i < seeds->size(); ++i) {
    const std::string item_key = key + "[" + std::to_string(i) + "]";
    const std::uint64_t seed = ConfigSection::UnsignedOf(item_key, (*seeds)[i]);
    if (std::find(out.begin(), out.end(), seed) != out.end()) {
      throw ConfigError(item_key + " = " + std::to_string(seed) + ": repeats another seed");
    }
    if (std::find(forbidden.begin(), forbidden.end(), seed) != forbidden.end()) {
      throw ConfigError(item_key + " = " + std::to_string(seed) + ": must differ from " +
                        forbidden_name +
                        " (the reference must not share the calibration's "
                        "packings)");
    }
    out.push_back(seed);
  }
  return out;
}

// objective.packing_seeds: a non-empty list of distinct integer seeds (default: the one
// simulation.sample.seed), none of them the synthetic reference's.
std::vector<std::uint64_t> ParsePackingSeeds(const ConfigSection& s, std::uint64_t sample_seed,
                                             const std::vector<std::uint64_t>& reference_seeds) {
  if (!s.Has("packing_seeds")) return {sample_seed};
  return ParseSeedList(s, "packing_seeds", "the simulated curves of a candidate are their mean",
                       reference_seeds, "synthetic_reference's seeds");
}

// `taken`: the seeds the calibration (and a twin's reference) already use.
void ParseIdentifiability(const ConfigSection& s, const std::vector<std::uint64_t>& taken,
                          IdentifiabilityOptions* o) {
  const IdentifiabilityOptions d;
  auto is_taken = [&](std::uint64_t seed) {
    return std::find(taken.begin(), taken.end(), seed) != taken.end();
  };
  o->scatter_seeds.clear();
  const json* seeds = s.Find("scatter_seeds");
  if (seeds == nullptr) {
    for (std::uint64_t seed = taken.front() + 1;
         static_cast<int>(o->scatter_seeds.size()) < kDefaultScatterSeeds; ++seed) {
      if (!is_taken(seed)) o->scatter_seeds.push_back(seed);
    }
  } else {
    if (!seeds->is_array() || seeds->size() > kMaxPackingSeeds) {
      ConfigSection::FailValue(s.KeyPath("scatter_seeds"), *seeds,
                               "must be a list of at most " + std::to_string(kMaxPackingSeeds) +
                                   " packing seeds ([] = no scatter estimate)");
    }
    for (std::size_t i = 0; i < seeds->size(); ++i) {
      const std::string key = s.KeyPath("scatter_seeds") + "[" + std::to_string(i) + "]";
      const std::uint64_t seed = ConfigSection::UnsignedOf(key, (*seeds)[i]);
      if (is_taken(seed)) {
        throw ConfigError(key + " = " + std::to_string(seed) +
                          ": must differ from the calibration's packing seed" +
                          (taken.size() > 1 ? " and the synthetic reference's" : std::string()));
      }
      o->scatter_seeds.push_back(seed);
    }
  }
  o->enabled = s.Bool("enabled", d.enabled);
  o->relative_step = s.Number("relative_step", d.relative_step);
  o->correlation_threshold = s.Number("correlation_threshold", d.correlation_threshold);
  o->min_output_sensitivity = s.Number("min_output_sensitivity", d.min_output_sensitivity);
  o->max_relative_uncertainty = s.Number("max_relative_uncertainty", d.max_relative_uncertainty);
  o->better_neighbour_continuations = static_cast<int>(
      s.Integer("better_neighbour_continuations", d.better_neighbour_continuations, 0, 20));
  o->Validate();
}

// Keys a calibration sets per condition or per density, refused in the shared simulation.
void RejectPerConditionKeys(const json* simulation, bool densities_given, bool map_given) {
  if (simulation == nullptr || !simulation->is_object()) return;
  auto refuse = [&](const char* section, const char* key, const std::string& why) {
    const auto it = simulation->find(section);
    if (it != simulation->end() && it->is_object() && it->contains(key)) {
      throw ConfigError(std::string("simulation.") + section + "." + key + ": " + why);
    }
  };
  refuse("test", "confining_kPa",
         "set per condition (a lab test's metadata or conditions[].confining_kPa)");
  refuse("test", "drainage", "set per condition (a lab test's metadata or conditions[].drainage)");
  if (densities_given) refuse("sample", "porosity", "set per density in densities[].porosity");
  if (map_given) refuse("sample", "porosity", "set per condition by the density_map");
  const std::string no_fields =
      "a calibration writes no field snapshots (run the best parameters with `triaxcal run` "
      "for those)";
  refuse("test", "snapshot_strains_pct", no_fields);
  refuse("test", "field_formats", no_fields);
}

bool SimulationSets(const json* simulation, const char* section, const char* key) {
  if (simulation == nullptr || !simulation->is_object()) return false;
  const auto it = simulation->find(section);
  return it != simulation->end() && it->is_object() && it->contains(key);
}

// The resolved "simulation": run's resolved job without the per-condition keys.
json ResolvedSimulation(const RunConfig& config, bool densities_given) {
  json simulation = ResolvedJson(config);
  simulation["test"].erase("confining_kPa");
  simulation["test"].erase("drainage");
  simulation["test"].erase("snapshot_strains_pct");
  simulation["test"].erase("field_formats");
  if (densities_given) simulation["sample"].erase("porosity");
  return simulation;
}

std::string ResolveAgainst(const std::string& folder, const std::string& path) {
  const fs::path p(path);
  if (p.is_absolute() || folder.empty()) return p.lexically_normal().string();
  return (fs::path(folder) / p).lexically_normal().string();
}

double StiffnessRatioOf(const kernel::LinearContactParams& p) {
  return p.normal_stiffness / p.shear_stiffness;
}

// A parameter of the contact law besides the four every job has, with the simulation's value in
// the job's units.
struct LawParameter {
  const char* name;
  ParameterKind kind;
  double simulation_value;
};

std::vector<LawParameter> LawParameters(const kernel::LinearContactParams& contact) {
  return {{kRollingFrictionName, ParameterKind::kRollingFriction, contact.rolling_friction},
          {kShearModulusName, ParameterKind::kShearModulus,
           PascalsToMegapascals(contact.shear_modulus)},
          {kPoissonRatioName, ParameterKind::kPoissonRatio, contact.poisson_ratio},
          {kNormalExponentName, ParameterKind::kNormalExponent, contact.normal_exponent}};
}

// A free parameter the job's law does not read would move the optimiser through a flat valley
// (and a named Hertz modulus on the linear law is a job that meant "hertz").
void RequireReadByTheLaw(const std::vector<ParameterSpec>& specs,
                         const kernel::LinearContactParams& contact, const ConfigSection& params) {
  for (const ParameterSpec& spec : specs) {
    const bool hertz_only = spec.kind == ParameterKind::kShearModulus ||
                            spec.kind == ParameterKind::kPoissonRatio ||
                            spec.kind == ParameterKind::kNormalExponent;
    const bool linear_only =
        spec.kind == ParameterKind::kNormalStiffness || spec.kind == ParameterKind::kStiffnessRatio;
    if (hertz_only && !contact.hertz()) {
      throw ConfigError(params.KeyPath(spec.name) +
                        ": only the Hertz-Mindlin law reads it, and simulation.contact.model is "
                        "\"linear\" (set it to \"hertz\")");
    }
    if (linear_only && contact.hertz() && !spec.fixed) {
      throw ConfigError(params.KeyPath(spec.name) +
                        ": simulation.contact.model \"hertz\" does not read it (its stiffness "
                        "comes from shear_modulus_MPa and poisson_ratio): it must be fixed");
    }
  }
}

}  // namespace

std::string SeedsDescription(const SyntheticReference& reference) {
  const std::vector<std::uint64_t>& seeds = reference.seeds;
  std::string out = seeds.size() == 1 ? "seed " : "seeds ";
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    out += (i > 0 ? ", " : "") + std::to_string(seeds[i]);
  }
  return seeds.size() == 1 ? out : out + " (curves averaged)";
}

CalibrationJob ParseCalibrationJob(const json& document, const std::string& job_folder,
                                   bool evaluate_only) {
  const ConfigSection top(&document, "", kTopKeys);
  if (top.Has("format") && *top.Find("format") != kCalibrationJobFormat) {
    ConfigSection::FailValue("format", *top.Find("format"),
                             std::string("must be \"") + kCalibrationJobFormat + "\"");
  }
  CalibrationJob job;
  json resolved;
  resolved["format"] = kCalibrationJobFormat;

  // --- simulation ---------------------------------------------------------------------------
  const json* simulation = top.Find("simulation");
  const json* densities = top.Find("densities");
  RejectPerConditionKeys(simulation, densities != nullptr, top.Find("density_map") != nullptr);
  job.simulation =
      ParseRunConfig(simulation != nullptr ? *simulation : json::object(), "simulation");
  job.walls_follow_normal_stiffness = !SimulationSets(simulation, "walls", "kn_N_per_m");
  job.walls_follow_stiffness_ratio = !SimulationSets(simulation, "walls", "kn_over_ks");
  job.walls_follow_shear_modulus = !SimulationSets(simulation, "walls", "shear_modulus_MPa");
  job.walls_follow_poisson_ratio = !SimulationSets(simulation, "walls", "poisson_ratio");
  job.walls_follow_normal_exponent = !SimulationSets(simulation, "walls", "normal_exponent");
  const kernel::TriaxialOptions& base = job.simulation.base;

  // --- parameters (model) ----------------------------------------------------------------------
  const ConfigSection params = top.Child("parameters", kModelParameterKeys);
  std::vector<ParameterSpec> specs;
  auto model_parameter = [&](const char* name, ParameterKind kind, double simulation_value) {
    const json* value = params.Find(name);
    if (value == nullptr) {
      ParameterSpec spec;
      spec.name = name;
      spec.kind = kind;
      spec.fixed = true;
      spec.value = simulation_value;
      specs.push_back(spec);
    } else {
      specs.push_back(ParseParameter(*value, params.KeyPath(name), name, kind));
    }
  };
  model_parameter(kFrictionName, ParameterKind::kFriction, base.contact.linear.friction);
  model_parameter(kNormalStiffnessName, ParameterKind::kNormalStiffness,
                  base.contact.linear.normal_stiffness);
  model_parameter(kStiffnessRatioName, ParameterKind::kStiffnessRatio,
                  StiffnessRatioOf(base.contact.linear));
  model_parameter(kBondTensileName, ParameterKind::kBondTensile, base.contact.bond.tensile);
  for (const LawParameter& law : LawParameters(base.contact.linear)) {
    if (params.Has(law.name)) model_parameter(law.name, law.kind, law.simulation_value);
  }
  RequireReadByTheLaw(specs, base.contact.linear, params);
  const double simulation_ratio =
      base.contact.bond.tensile > 0.0 ? base.contact.bond.shear / base.contact.bond.tensile : 1.0;
  job.bond_shear_over_tensile = params.Number("bond_shear_over_tensile", simulation_ratio);
  RequirePositive(params.KeyPath("bond_shear_over_tensile"), job.bond_shear_over_tensile);

  // --- densities -------------------------------------------------------------------------------
  json resolved_densities = json::array();
  const json* map = top.Find("density_map");
  json resolved_map;
  if (map != nullptr && densities != nullptr) {
    throw ConfigError(
        "density_map: give either \"densities\" (one porosity per density) or "
        "\"density_map\" (the porosity from each test's lab density), not both");
  }
  if (map != nullptr) {
    const ConfigSection m(map, "density_map", kDensityMapKeys);
    for (const char* required :
         {"variable", "reference", "porosity_at_reference", "porosity_slope"}) {
      if (!m.Has(required)) throw ConfigError(m.KeyPath(required) + ": required");
    }
    DensityMap density_map;
    density_map.variable = m.String("variable", "");
    if (density_map.variable != kVoidRatio && density_map.variable != kRelativeDensity) {
      ConfigSection::FailValue(m.KeyPath("variable"), json(density_map.variable),
                               "must be \"void_ratio\" or \"relative_density_pct\"");
    }
    density_map.reference = m.Number("reference", 0.0);
    if (density_map.variable == kVoidRatio) {
      RequireInRange(m.KeyPath("reference"), density_map.reference, 0.05, 5.0);
    } else {
      RequireInRange(m.KeyPath("reference"), density_map.reference, -50.0, 150.0);
    }
    resolved_map = {{"variable", density_map.variable}, {"reference", density_map.reference}};
    const std::pair<const char*, ParameterKind> coefficients[] = {
        {"porosity_at_reference", ParameterKind::kPorosity},
        {"porosity_slope", ParameterKind::kPorositySlope}};
    for (const auto& [name, kind] : coefficients) {
      ParameterSpec spec = ParseParameter(*m.Find(name), m.KeyPath(name), name, kind);
      spec.density = kMapDensityName;
      spec.Validate(m.KeyPath(name));
      resolved_map[name] = ParameterJson(spec);
      specs.push_back(spec);
    }
    density_map.intercept_parameter = specs.size() - 2;
    density_map.slope_parameter = specs.size() - 1;
    job.densities.push_back({kMapDensityName, density_map.intercept_parameter});
    job.density_map = density_map;
  } else if (densities == nullptr) {
    ParameterSpec spec;
    spec.name = "porosity_default";
    spec.kind = ParameterKind::kPorosity;
    spec.density = "default";
    spec.value = base.sample.porosity;
    job.densities.push_back({"default", specs.size()});
    specs.push_back(spec);
  } else {
    if (!densities->is_array() || densities->empty() || densities->size() > kMaxRunsInAList) {
      ConfigSection::FailValue("densities", *densities,
                               "must be a list of 1 to " + std::to_string(kMaxRunsInAList) +
                                   " {\"name\", \"porosity\"}");
    }
    for (std::size_t i = 0; i < densities->size(); ++i) {
      const std::string key = "densities[" + std::to_string(i) + "]";
      const ConfigSection d(&(*densities)[i], key, kDensityKeys);
      if (!d.Has("name")) throw ConfigError(d.KeyPath("name") + ": required");
      if (!d.Has("porosity")) throw ConfigError(d.KeyPath("porosity") + ": required");
      const std::string name = RequireName(d, "name", "");
      for (const DensitySpec& other : job.densities) {
        if (other.name == name) {
          ConfigSection::FailValue(d.KeyPath("name"), json(name), "repeats another density's name");
        }
      }
      ParameterSpec spec = ParseParameter(*d.Find("porosity"), d.KeyPath("porosity"),
                                          "porosity_" + name, ParameterKind::kPorosity);
      spec.density = name;
      spec.Validate(d.KeyPath("porosity"));
      job.densities.push_back({name, specs.size()});
      specs.push_back(spec);
    }
  }
  job.parameters = ParameterSpace(specs);
  if (job.parameters.dimension() == 0 && !evaluate_only) {
    throw ConfigError(
        "parameters: every parameter is fixed: give at least one {\"initial\", "
        "\"lower\", \"upper\"} (in parameters or densities[].porosity)");
  }
  json resolved_parameters = json::object();
  for (const ParameterSpec& spec : job.parameters.parameters()) {
    if (spec.kind != ParameterKind::kPorosity && spec.kind != ParameterKind::kPorositySlope) {
      resolved_parameters[spec.name] = ParameterJson(spec);
    }
  }
  resolved_parameters["bond_shear_over_tensile"] = job.bond_shear_over_tensile;
  for (const DensitySpec& density : job.densities) {
    if (job.density_map) break;
    resolved_densities.push_back(
        {{"name", density.name},
         {"porosity", ParameterJson(job.parameters.parameters()[density.porosity_parameter])}});
  }

  // --- conditions ------------------------------------------------------------------------------
  const json* synthetic = top.Find("synthetic_reference");
  job.reference = synthetic != nullptr ? ReferenceKind::kSynthetic : ReferenceKind::kLab;
  const json* conditions = top.Find("conditions");
  if (conditions == nullptr) throw ConfigError("conditions: required (a non-empty list)");
  if (!conditions->is_array() || conditions->empty() || conditions->size() > kMaxRunsInAList) {
    ConfigSection::FailValue("conditions", *conditions,
                             "must be a list of 1 to " + std::to_string(kMaxRunsInAList) +
                                 " conditions (each one run per evaluation)");
  }
  json resolved_conditions = json::array();
  std::set<std::string> names;
  for (std::size_t i = 0; i < conditions->size(); ++i) {
    const std::string key = "conditions[" + std::to_string(i) + "]";
    const json& item = (*conditions)[i];
    const bool lab = item.is_object() && item.contains("lab_metadata");
    if (job.reference == ReferenceKind::kSynthetic && lab) {
      throw ConfigError(key +
                        ".lab_metadata: this job has a synthetic_reference, so its "
                        "conditions are synthetic; lab data and synthetic references are never "
                        "mixed in one job");
    }
    if (job.reference == ReferenceKind::kLab && item.is_object() && !lab) {
      throw ConfigError(key +
                        ".lab_metadata: required (a lab test's metadata JSON, e.g. "
                        "data/lab/fundao/TX-18.json), or give the job a synthetic_reference");
    }
    const ConfigSection c(&item, key, lab ? kLabConditionKeys : kSyntheticConditionKeys);
    ConditionSpec condition;
    json resolved_condition;
    std::string default_name;
    if (lab) {
      const json& path = *c.Find("lab_metadata");
      if (!path.is_string() || path.get<std::string>().empty()) {
        ConfigSection::FailValue(c.KeyPath("lab_metadata"), path, "must be a non-empty path");
      }
      condition.lab_metadata = path.get<std::string>();
      condition.lab_metadata_path = ResolveAgainst(job_folder, condition.lab_metadata);
      try {
        condition.lab = LoadLabTest(condition.lab_metadata_path);
      } catch (const ConfigError& error) {
        throw ConfigError(c.KeyPath("lab_metadata") + ": " + error.what());
      }
      condition.drainage = condition.lab.drainage == Drainage::kDrained
                               ? kernel::Drainage::kDrained
                               : kernel::Drainage::kUndrained;
      condition.confining_stress = condition.lab.confining_kPa * 1000.0;
      default_name = condition.lab.data_set + "_" + condition.lab.test_id;
      resolved_condition["lab_metadata"] = condition.lab_metadata;
      // The lab files' bytes enter the fingerprint: an edited lab curve is a different job.
      resolved_condition["lab_content_fnv1a64"] =
          Fnv1a64Hex(ReadText(condition.lab_metadata_path, "lab metadata") +
                     ReadText(condition.lab.curve_path, "lab curve"));
    } else {
      if (!c.Has("confining_kPa")) throw ConfigError(c.KeyPath("confining_kPa") + ": required");
      const double kpa = c.Number("confining_kPa", 0.0);
      RequireWithin(c.KeyPath("confining_kPa"), kpa, kConfiningRangeKPa);
      condition.confining_stress = kpa * 1000.0;
      condition.drainage = ParseDrainage(c, "drainage");
      char text[64];
      std::snprintf(text, sizeof text, "%.12gkPa", kpa);
      default_name = std::string(DrainageText(condition.drainage)) + "_" + text;
      resolved_condition["confining_kPa"] = kpa;
      resolved_condition["drainage"] = DrainageText(condition.drainage);
    }
    // Density.
    const json* density = c.Find("density");
    for (const char* variable : {kVoidRatio, kRelativeDensity}) {
      if (c.Has(variable) && (!job.density_map || job.density_map->variable != variable)) {
        throw ConfigError(c.KeyPath(variable) +
                          ": read only by a density_map whose variable is \"" + variable + "\"");
      }
    }
    if (job.density_map) {
      if (density != nullptr) {
        throw ConfigError(c.KeyPath("density") +
                          ": the density_map sets every condition's porosity from its lab "
                          "density: leave it out");
      }
      const std::string& variable = job.density_map->variable;
      if (lab) {
        const std::optional<double>& x = variable == kVoidRatio
                                             ? condition.lab.void_ratio_initial
                                             : condition.lab.relative_density_pct;
        if (!x) {
          throw ConfigError(c.KeyPath("lab_metadata") + ": " + condition.lab_metadata +
                            " gives no " +
                            (variable == kVoidRatio ? "void_ratio_initial" : kRelativeDensity) +
                            ", which density_map.variable \"" + variable + "\" needs");
        }
        condition.density_variable = *x;
      } else {
        if (!c.Has(variable)) {
          throw ConfigError(c.KeyPath(variable) + ": required by the density_map");
        }
        condition.density_variable = c.Number(variable, 0.0);
        // The ranges density_map.reference takes.
        if (variable == kVoidRatio) {
          RequireInRange(c.KeyPath(variable), condition.density_variable, 0.05, 5.0);
        } else {
          RequireInRange(c.KeyPath(variable), condition.density_variable, -50.0, 150.0);
        }
        resolved_condition[variable] = condition.density_variable;
      }
      condition.density = 0;
    } else if (density == nullptr) {
      if (job.densities.size() != 1) {
        throw ConfigError(c.KeyPath("density") + ": required when the job has " +
                          std::to_string(job.densities.size()) + " densities");
      }
      condition.density = 0;
    } else {
      bool found = false;
      for (std::size_t d = 0; d < job.densities.size(); ++d) {
        if (*density == job.densities[d].name) {
          condition.density = d;
          found = true;
        }
      }
      if (!found) {
        std::vector<std::string> known;
        for (const DensitySpec& d : job.densities) known.push_back(d.name);
        ConfigSection::FailValue(c.KeyPath("density"), *density,
                                 "must be one of the densities: " + ConfigSection::Join(known));
      }
    }
    if (job.densities.size() > 1 && !lab)
      default_name = job.densities[condition.density].name + "_" + default_name;
    condition.name = RequireName(c, "name", default_name);
    if (!names.insert(condition.name).second) {
      throw ConfigError(c.KeyPath("name") + " = \"" + condition.name +
                        "\": repeats another condition's name (names must be unique; give "
                        "\"name\" explicitly)");
    }
    const double end_pct = c.Number("axial_strain_end_pct", base.axial_strain_end * 100.0);
    RequireInRange(c.KeyPath("axial_strain_end_pct"), end_pct, 1e-4, 50.0);
    condition.axial_strain_end = end_pct / 100.0;
    if (lab && !(condition.lab.axial_strain_pct.back() > 0.0)) {
      throw ConfigError(c.KeyPath("lab_metadata") + ": the lab curve ends at axial strain " +
                        FormatValue(condition.lab.axial_strain_pct.back()) + " %: must be > 0");
    }
    resolved_condition["name"] = condition.name;
    if (!job.density_map) resolved_condition["density"] = job.densities[condition.density].name;
    resolved_condition["axial_strain_end_pct"] = end_pct;
    resolved_conditions.push_back(resolved_condition);
    job.conditions.push_back(std::move(condition));
  }

  // --- synthetic reference -------------------------------------------------------------------
  json resolved_synthetic;
  if (synthetic != nullptr) {
    const ConfigSection s(synthetic, "synthetic_reference", kSyntheticKeys);
    if (s.Has("seed") == s.Has("seeds")) {
      throw ConfigError(
          "synthetic_reference: exactly one of 'seed' (a packing seed) or 'seeds' (a list of "
          "them, whose curves are averaged) is required, each different from "
          "simulation.sample.seed, so the fit faces sample-to-sample scatter");
    }
    if (s.Has("seed")) {
      job.synthetic.seeds = {s.Unsigned("seed", 0)};
      if (job.synthetic.seeds.front() == base.sample.seed) {
        throw ConfigError(
            "synthetic_reference.seed = " + std::to_string(job.synthetic.seeds.front()) +
            ": must differ from simulation.sample.seed = " + std::to_string(base.sample.seed) +
            " (the reference must not share the calibration's packings)");
      }
    } else {
      job.synthetic.seeds =
          ParseSeedList(s, "seeds", "the reference curves are their mean", {base.sample.seed},
                        "simulation.sample.seed = " + std::to_string(base.sample.seed));
    }
    job.synthetic.seed = job.synthetic.seeds.front();
    const ConfigSection p = s.Child("parameters", kModelParameterKeys);
    const std::vector<ParameterSpec>& all = job.parameters.parameters();
    job.synthetic.values.resize(all.size());
    json resolved_values = json::object();
    std::vector<double> fallback = {
        base.contact.linear.friction, base.contact.linear.normal_stiffness,
        StiffnessRatioOf(base.contact.linear), base.contact.bond.tensile};
    for (const LawParameter& law : LawParameters(base.contact.linear)) {
      if (job.parameters.Find(law.name) < all.size()) fallback.push_back(law.simulation_value);
      if (p.Has(law.name) && job.parameters.Find(law.name) == all.size()) {
        throw ConfigError(p.KeyPath(law.name) + ": parameters." + law.name +
                          " is not a parameter of this job (name it in \"parameters\" to vary "
                          "it; otherwise the twin's truth takes simulation.contact's value)");
      }
    }
    for (std::size_t i = 0; i < fallback.size(); ++i) {
      job.synthetic.values[i] = p.Number(all[i].name, fallback[i]);
      ParameterSpec check = all[i];
      check.fixed = true;
      check.value = job.synthetic.values[i];
      check.Validate(p.KeyPath(all[i].name));
      resolved_values[all[i].name] = job.synthetic.values[i];
    }
    job.synthetic.bond_shear_over_tensile = p.Number("bond_shear_over_tensile", simulation_ratio);
    RequirePositive(p.KeyPath("bond_shear_over_tensile"), job.synthetic.bond_shear_over_tensile);
    resolved_values["bond_shear_over_tensile"] = job.synthetic.bond_shear_over_tensile;
    const json* porosity = s.Find("porosity");
    if (porosity != nullptr && !porosity->is_object()) {
      ConfigSection::FailValue(s.KeyPath("porosity"), *porosity,
                               "must be an object {\"<density>\": porosity}");
    }
    // The true porosity parameters: each density's, or the density map's two coefficients.
    struct TruePorosity {
      std::string name;
      std::size_t parameter;
      double lo, hi;
    };
    std::vector<TruePorosity> truths;
    if (job.density_map) {
      truths.push_back({"porosity_at_reference", job.density_map->intercept_parameter, 0.2, 0.9});
      truths.push_back({"porosity_slope", job.density_map->slope_parameter, -10.0, 10.0});
    } else {
      for (const DensitySpec& density : job.densities) {
        truths.push_back({density.name, density.porosity_parameter, 0.2, 0.9});
      }
    }
    json resolved_porosity = json::object();
    for (const TruePorosity& truth : truths) {
      const ParameterSpec& spec = all[truth.parameter];
      const std::string key = s.KeyPath("porosity") + "." + truth.name;
      double value = spec.value;
      if (porosity != nullptr && porosity->contains(truth.name)) {
        value = ConfigSection::NumberOf(key, porosity->at(truth.name));
      } else if (!spec.fixed) {
        throw ConfigError(key + ": required, since the porosity parameter '" + truth.name +
                          "' is calibrated (the twin needs its true value)");
      }
      RequireInRange(key, value, truth.lo, truth.hi);
      job.synthetic.values[truth.parameter] = value;
      resolved_porosity[truth.name] = value;
    }
    if (porosity != nullptr) {
      for (const auto& item : porosity->items()) {
        bool known = false;
        for (const TruePorosity& truth : truths) known |= truth.name == item.key();
        if (!known) {
          throw ConfigError("unknown key '" + s.KeyPath("porosity") + "." +
                            CutForMessage(item.key()) +
                            (job.density_map ? "' (the density map's are porosity_at_reference "
                                               "and porosity_slope)"
                                             : "' (not a density of this job)"));
        }
      }
    }
    job.synthetic.score_truth = s.Bool("score_truth", true);
    resolved_synthetic = {{"parameters", resolved_values},
                          {"porosity", resolved_porosity},
                          {"score_truth", job.synthetic.score_truth}};
    // One seed stays "seed", as jobs before "seeds" wrote it (their journals resume).
    if (job.synthetic.seeds.size() == 1) {
      resolved_synthetic["seed"] = job.synthetic.seed;
    } else {
      resolved_synthetic["seeds"] = job.synthetic.seeds;
    }
  }

  // --- objective, optimizer, identifiability, evaluation -----------------------------------------
  ParseObjective(top.Child("objective", kObjectiveKeys), &job.objective);
  job.packing_seeds =
      ParsePackingSeeds(top.Child("objective", kObjectiveKeys), base.sample.seed,
                        synthetic != nullptr ? job.synthetic.seeds : std::vector<std::uint64_t>{});
  const ConfigSection optimizer = top.Child("optimizer", kOptimizerKeys);
  ParseOptimizer(optimizer, &job.optimizer);
  job.porosity_step_tolerances =
      optimizer.Number("porosity_step_tolerances", kDefaultPorosityStepTolerances);
  RequireInRange(optimizer.KeyPath("porosity_step_tolerances"), job.porosity_step_tolerances, 0.0,
                 20.0);
  job.porosity_steps = PorosityDifferenceSteps(job);
  job.optimizer.minimum_jacobian_steps = UnitDifferenceSteps(job.parameters, job.porosity_steps);
  std::vector<std::uint64_t> taken = job.packing_seeds;
  if (synthetic != nullptr) {
    taken.insert(taken.end(), job.synthetic.seeds.begin(), job.synthetic.seeds.end());
  }
  ParseIdentifiability(top.Child("identifiability", kIdentifiabilityKeys), taken,
                       &job.identifiability);
  const ConfigSection e = top.Child("evaluation", kEvaluationKeys);
  job.evaluation.workers = static_cast<int>(e.Integer("workers", 0, 0, 1024));
  job.evaluation.threads_per_run = static_cast<int>(e.Integer("threads_per_run", 0, 0, 1024));

  // A condition must be a valid kernel run at its start values (catches e.g. a measurement
  // sphere too large for the sample before any simulation).
  for (std::size_t i = 0; i < job.conditions.size(); ++i) {
    try {
      ConditionOptions(
          job, i,
          [&] {
            std::vector<double> values;
            for (const ParameterSpec& spec : job.parameters.parameters())
              values.push_back(spec.value);
            return values;
          }(),
          job.bond_shear_over_tensile, base.sample.seed)
          .Validate();
    } catch (const ConfigError& error) {
      throw ConfigError("conditions[" + std::to_string(i) + "] (" + job.conditions[i].name +
                        "): the kernel rejects its options: " + error.what());
    }
  }

  // A lab condition's reference curve, peak and modulus, made now as the calibration will make
  // them, so that a lab curve the objective cannot use (no positive peak, too short for the
  // modulus) is refused before anything is written.
  for (std::size_t i = 0; i < job.conditions.size() && job.reference == ReferenceKind::kLab; ++i) {
    const ConditionSpec& condition = job.conditions[i];
    try {
      MakeReferenceCurve(condition.lab, condition.axial_strain_end * 100.0, job.objective,
                         condition.name);
    } catch (const ConfigError& error) {
      throw ConfigError("conditions[" + std::to_string(i) + "].lab_metadata: " + error.what());
    }
  }

  // --- resolved job and fingerprint
  // ----------------------------------------------------------------
  const ObjectiveOptions& o = job.objective;
  const OptimizerOptions& opt = job.optimizer;
  const IdentifiabilityOptions& id = job.identifiability;
  resolved["simulation"] =
      ResolvedSimulation(job.simulation, densities != nullptr || job.density_map.has_value());
  if (job.density_map) {
    resolved["density_map"] = resolved_map;
  } else {
    resolved["densities"] = resolved_densities;
  }
  resolved["conditions"] = resolved_conditions;
  if (synthetic != nullptr) resolved["synthetic_reference"] = resolved_synthetic;
  resolved["parameters"] = resolved_parameters;
  resolved["objective"] = {{"grid_points", o.grid_points},
                           {"modulus", ModulusKindName(o.modulus)},
                           {"initial_tangent_strain_pct", o.initial_tangent_strain_pct},
                           {"failure_penalty", o.failure_penalty},
                           {"weights",
                            {{"deviator_nrmse", o.deviator_weight},
                             {"peak", o.peak_weight},
                             {"modulus", o.modulus_weight},
                             {"volumetric", o.volumetric_weight},
                             {"pore_pressure", o.pore_pressure_weight}}},
                           {"packing_seeds", job.packing_seeds}};
  resolved["optimizer"] = {{"global_algorithm", AlgorithmJson(opt.global_algorithm)},
                           {"global_max_evaluations", opt.global_max_evaluations},
                           {"local_algorithm", AlgorithmJson(opt.local_algorithm)},
                           {"max_evaluations", opt.max_evaluations},
                           {"relative_x_tolerance", opt.relative_x_tolerance},
                           {"absolute_x_tolerance", opt.absolute_x_tolerance},
                           {"relative_f_tolerance", opt.relative_f_tolerance},
                           {"stop_value", opt.stop_value ? json(*opt.stop_value) : json()},
                           {"seed", opt.seed},
                           {"initial_step_fraction", opt.initial_step_fraction},
                           {"local_restarts", opt.local_restarts},
                           {"jacobian_step", opt.jacobian_step},
                           {"porosity_step_tolerances", job.porosity_step_tolerances}};
  resolved["identifiability"] = {
      {"enabled", id.enabled},
      {"relative_step", id.relative_step},
      {"correlation_threshold", id.correlation_threshold},
      {"min_output_sensitivity", id.min_output_sensitivity},
      {"max_relative_uncertainty", id.max_relative_uncertainty},
      {"scatter_seeds", id.scatter_seeds},
      {"better_neighbour_continuations", id.better_neighbour_continuations}};
  resolved["evaluation"] = {{"workers", job.evaluation.workers},
                            {"threads_per_run", job.evaluation.threads_per_run}};
  job.resolved = resolved;

  json fingerprinted = resolved;
  fingerprinted["simulation"]["engine"].erase("threads");
  // Off is what jobs without the key did: their journals resume.
  if (job.simulation.base.time_step_limit_fraction == 0.0) {
    fingerprinted["simulation"]["engine"].erase("time_step_limit_fraction");
  }
  EraseKeysOlderJobsLacked(base.sample, &fingerprinted["simulation"]["sample"]);
  EraseLawKeysOlderJobsLacked(&fingerprinted["simulation"]["contact"]);
  EraseLawKeysOlderJobsLacked(&fingerprinted["simulation"]["walls"]);
  fingerprinted.erase("evaluation");
  fingerprinted["optimizer"].erase("max_evaluations");
  fingerprinted["optimizer"].erase("global_max_evaluations");
  // Restarts only append evaluations to the same deterministic search, like a larger budget.
  fingerprinted["optimizer"].erase("local_restarts");
  // So do continuations from a better finite-difference point (and older journals lack them).
  fingerprinted["identifiability"].erase("better_neighbour_continuations");
  // The truth's scoring appends one evaluation after everything else.
  if (fingerprinted.contains("synthetic_reference")) {
    fingerprinted["synthetic_reference"].erase("score_truth");
  }
  // The Jacobian step changes only a Levenberg-Marquardt search (and older journals lack it).
  if (!(opt.local_algorithm && NeedsResiduals(*opt.local_algorithm))) {
    fingerprinted["optimizer"].erase("jacobian_step");
  }
  // Without a porosity step (no free porosity, or the floor off as in jobs before the key) no
  // difference step changes.
  if (std::all_of(job.porosity_steps.begin(), job.porosity_steps.end(),
                  [](double step) { return step == 0.0; })) {
    fingerprinted["optimizer"].erase("porosity_step_tolerances");
  }
  // One packing seed, the sample's, is what jobs without the key did: their journals resume.
  if (job.packing_seeds == std::vector<std::uint64_t>{base.sample.seed}) {
    fingerprinted["objective"].erase("packing_seeds");
  }
  // The identifiability thresholds change only the report, not any evaluation.
  fingerprinted["identifiability"].erase("correlation_threshold");
  fingerprinted["identifiability"].erase("min_output_sensitivity");
  fingerprinted["identifiability"].erase("max_relative_uncertainty");
  // The scatter seeds add evaluations at other points; they change none.
  fingerprinted["identifiability"].erase("scatter_seeds");
  // The sample preparation is part of what a journal's numbers mean: since packings are made
  // with each candidate's contacts, a journal of the earlier pipeline (packings made at a fixed
  // stiffness, re-consolidated by every candidate) must not resume into this one; nor one whose
  // candidates took their packings by other rules (DemSimulator: the packing the nearest
  // journaled candidate sheared, its run's contacts in the journal); nor one whose fresh runs
  // used the shared compaction start from memory, with the shear springs its file lacks (a
  // resume read the file, so such a journal's evaluations mix both).
  fingerprinted["preparation"] = "candidate_contacts_nearest_candidate_packing_start_from_file";
  job.fingerprint = "triaxcal-calibration/1:" + Fnv1a64Hex(fingerprinted.dump());
  return job;
}

CalibrationJob LoadCalibrationJob(const std::string& path) {
  const std::string text = ReadText(path, "job file");
  try {
    return ParseCalibrationJob(ParseJobText(text), fs::path(path).parent_path().string());
  } catch (const ConfigError& error) {
    throw ConfigError(path + ": " + error.what());
  }
}

double ConditionPorosity(const CalibrationJob& job, std::size_t condition,
                         const std::vector<double>& values) {
  TRIAXCAL_CHECK(condition < job.conditions.size());
  const ConditionSpec& c = job.conditions[condition];
  if (job.density_map) {
    const DensityMap& map = *job.density_map;
    return values[map.intercept_parameter] +
           values[map.slope_parameter] * (c.density_variable - map.reference);
  }
  return values[job.densities[c.density].porosity_parameter];
}

kernel::TriaxialOptions ConditionOptions(const CalibrationJob& job, std::size_t condition,
                                         const std::vector<double>& values,
                                         double bond_shear_over_tensile, std::uint64_t seed) {
  TRIAXCAL_CHECK(condition < job.conditions.size());
  TRIAXCAL_CHECK(values.size() == job.parameters.parameters().size());
  const ConditionSpec& c = job.conditions[condition];
  kernel::TriaxialOptions o = job.simulation.base;
  // Parameters in CalibrationJob::parameters order: friction, kn, kn/ks, bond tensile, the named
  // ones of the law's others, then the densities' porosities.
  o.contact.linear.friction = values[0];
  o.contact.linear.normal_stiffness = values[1];
  o.contact.linear.shear_stiffness = values[1] / values[2];
  o.contact.bond.tensile = values[kBondTensileIndex];
  o.contact.bond.shear = values[kBondTensileIndex] * bond_shear_over_tensile;
  if (job.walls_follow_normal_stiffness) o.wall_contact.normal_stiffness = values[1];
  const double wall_ratio = job.walls_follow_stiffness_ratio
                                ? values[2]
                                : job.simulation.base.wall_contact.normal_stiffness /
                                      job.simulation.base.wall_contact.shear_stiffness;
  o.wall_contact.shear_stiffness = o.wall_contact.normal_stiffness / wall_ratio;
  const std::vector<ParameterSpec>& specs = job.parameters.parameters();
  for (std::size_t i = kAlwaysModelParameters; i < specs.size(); ++i) {
    switch (specs[i].kind) {
      case ParameterKind::kRollingFriction:
        // Walls keep their own (default 0: platens and membrane let grains roll).
        o.contact.linear.rolling_friction = values[i];
        break;
      case ParameterKind::kShearModulus:
        o.contact.linear.shear_modulus = MegapascalsToPascals(values[i]);
        if (job.walls_follow_shear_modulus)
          o.wall_contact.shear_modulus = o.contact.linear.shear_modulus;
        break;
      case ParameterKind::kPoissonRatio:
        o.contact.linear.poisson_ratio = values[i];
        if (job.walls_follow_poisson_ratio) o.wall_contact.poisson_ratio = values[i];
        break;
      case ParameterKind::kNormalExponent:
        o.contact.linear.normal_exponent = values[i];
        if (job.walls_follow_normal_exponent) o.wall_contact.normal_exponent = values[i];
        break;
      default:
        break;
    }
  }
  o.sample.porosity = ConditionPorosity(job, condition, values);
  o.sample.seed = seed;
  o.drainage = c.drainage;
  o.confining_stress = c.confining_stress;
  o.axial_strain_end = c.axial_strain_end;
  // No field snapshots of the run job's defaults: the simulator sets its own force samples.
  o.snapshot_strains.clear();
  o.on_snapshot = nullptr;
  return o;
}

}  // namespace triaxcal::calibrate
