#include "calibrate/study/sweep.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <system_error>
#include <utility>

#include "calibrate/distributed/ranks.h"
#include "calibrate/distributed/result_codec.h"
#include "calibrate/distributed/task_distribution.h"
#include "calibrate/io/checksum.h"
#include "calibrate/io/input_file.h"
#include "calibrate/io/journal.h"
#include "calibrate/io/output_files.h"
#include "calibrate/output/build_info.h"
#include "calibrate/output/fields_output.h"
#include "calibrate/output/run_outputs.h"
#include "calibrate/study/sweep_sensitivity.h"
#include "kernel/core/error.h"
#include "kernel/protocol/sample_preparation.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

const std::vector<SweepableKey> kSweepableKeys = {
    {"contact.friction", "friction"},
    {"contact.kn_N_per_m", "kn_N_per_m"},
    {"contact.kn_over_ks", "kn_over_ks"},
    {"contact.local_damping", "local_damping"},
    {"contact.normal_damping_ratio", "normal_damping_ratio"},
    {"contact.shear_damping_ratio", "shear_damping_ratio"},
    {"contact.bond_tensile_N", "bond_tensile_N"},
    {"contact.bond_shear_N", "bond_shear_N"},
    {"contact.bond_gap_mm", "bond_gap_mm"},
    {"contact.rolling_friction", "rolling_friction"},
    {"contact.rolling_stiffness_factor", "rolling_stiffness_factor"},
    {"contact.shear_modulus_MPa", "shear_modulus_MPa"},
    {"contact.poisson_ratio", "poisson_ratio"},
    {"contact.normal_exponent", "normal_exponent"},
    {"walls.friction", "wall_friction"},
    {"walls.kn_N_per_m", "wall_kn_N_per_m"},
    {"walls.kn_over_ks", "wall_kn_over_ks"},
    {"walls.rolling_friction", "wall_rolling_friction"},
    {"walls.shear_modulus_MPa", "wall_shear_modulus_MPa"},
    {"walls.poisson_ratio", "wall_poisson_ratio"},
    {"walls.normal_exponent", "wall_normal_exponent"},
    {"sample.porosity", "porosity"},
    {"sample.particle_density_kg_m3", "particle_density_kg_m3"},
    {"sample.radius_min_mm", "radius_min_mm"},
    {"sample.radius_max_mm", "radius_max_mm"},
    {"sample.generation_friction", "generation_friction"},
    {"test.confining_kPa", "confining_kPa"},
    {"test.inertial_number", "inertial_number"},
};

const std::vector<std::string> kResponseNames = {"peak_deviator_kPa",
                                                 "axial_strain_at_peak_pct",
                                                 "E50_MPa",
                                                 "residual_deviator_kPa",
                                                 "max_contraction_pct",
                                                 "final_volumetric_strain_pct",
                                                 "peak_excess_pore_pressure_kPa",
                                                 "coordination_initial",
                                                 "coordination_max",
                                                 "coordination_final",
                                                 "bonds_broken",
                                                 "porosity_consolidated"};

const std::vector<std::string> kTopKeys = {"base", "design", "parameters", "output"};
const std::vector<std::string> kDesignKeys = {"type",   "points", "trajectories",
                                              "levels", "seed",   "share_packings"};
const std::vector<std::string> kParameterKeys = {"key", "values", "min", "max", "levels", "scale"};
const std::vector<std::string> kOutputKeys = {"point_files", "fields"};

constexpr const char* kConfiningKey = "test.confining_kPa";

// At most this many points in a sweep. Each is a DEM run: a quick job's point takes 10-60 s on 2
// cores, so 10,000 points are days of work and paper-size ones months; the largest sweep in
// experiments/sweeps/ has 27. Beyond it a design is a slip (5 parameters of 1,000 levels made a
// grid of 1e15 points, built in memory before anything was written), and the plan holds every
// point's parsed job.
constexpr std::size_t kMaxSweepPoints = 10000;
constexpr const char* kFingerprintFormat = "triaxcal-sweep/1";

// "contact.friction" -> {"contact", "friction"}.
std::pair<std::string, std::string> SplitKey(const std::string& key) {
  const std::size_t dot = key.find('.');
  TRIAXCAL_CHECK(dot != std::string::npos);
  return {key.substr(0, dot), key.substr(dot + 1)};
}

std::string Cell(double value) {
  if (!std::isfinite(value)) return "";
  char text[40];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

std::string ReadText(const std::string& path, const std::string& what) {
  return ReadInputFile(path, what);
}

DesignKind ParseDesignKind(const ConfigSection& s) {
  const json* type = s.Find("type");
  if (type == nullptr) {
    throw ConfigError("design.type: required (\"oat\", \"grid\", \"lhs\" or \"morris\")");
  }
  const std::string name = s.String("type", "");
  for (const DesignKind kind : {DesignKind::kOneAtATime, DesignKind::kGrid,
                                DesignKind::kLatinHypercube, DesignKind::kMorris}) {
    if (name == DesignKindName(kind)) return kind;
  }
  ConfigSection::FailValue(s.KeyPath("type"), *type,
                           "must be \"oat\", \"grid\", \"lhs\" or \"morris\"");
}

// A design key that only some designs read must not be given to another (it would be silently
// ignored).
void RejectUnused(const ConfigSection& s, const std::string& key, DesignKind kind,
                  const std::vector<DesignKind>& users, const std::string& used_by) {
  if (!s.Has(key) || std::find(users.begin(), users.end(), kind) != users.end()) return;
  throw ConfigError(s.KeyPath(key) + ": not used by design type " + DesignKindName(kind) + " (" +
                    used_by + " only)");
}

void ParseDesign(const ConfigSection& s, SweepJob* job) {
  DesignOptions& d = job->design;
  const DesignOptions defaults;
  d.kind = ParseDesignKind(s);
  RejectUnused(s, "points", d.kind, {DesignKind::kLatinHypercube}, "lhs");
  RejectUnused(s, "trajectories", d.kind, {DesignKind::kMorris}, "morris");
  RejectUnused(s, "levels", d.kind, {DesignKind::kMorris},
               "morris; grid and oat levels are per parameter");
  RejectUnused(s, "seed", d.kind, {DesignKind::kLatinHypercube, DesignKind::kMorris},
               "lhs and morris");
  d.points = static_cast<int>(s.Integer("points", defaults.points, 2, kMaxSweepPoints));
  d.trajectories =
      static_cast<int>(s.Integer("trajectories", defaults.trajectories, 2, kMaxSweepPoints));
  d.levels = static_cast<int>(s.Integer("levels", defaults.levels, 2, 1000));
  if (d.levels % 2 != 0) {
    throw ConfigError(s.KeyPath("levels") + " = " + std::to_string(d.levels) +
                      ": must be even (Morris levels p; delta = p / (2 (p - 1)))");
  }
  d.seed = s.Unsigned("seed", defaults.seed);
  job->share_packings = s.Bool("share_packings", true);
}

// The base job's value of `key` (a number), from its resolved form; empty if not a number.
std::optional<double> BaseValue(const RunConfig& base, const std::string& key) {
  const auto [section, name] = SplitKey(key);
  const json resolved = ResolvedJson(base);
  const json& value = resolved.at(section).at(name);
  if (value.is_array() && value.size() == 1 && value[0].is_number()) {
    return value[0].get<double>();
  }
  if (value.is_number()) return value.get<double>();
  return std::nullopt;
}

void ParseParameter(const json& item, std::size_t index, SweepJob* job) {
  const std::string path = "parameters[" + std::to_string(index) + "]";
  const ConfigSection s(&item, path, kParameterKeys);
  const DesignKind kind = job->design.kind;
  const std::string kind_name = DesignKindName(kind);
  SweepParameter p;
  if (!s.Has("key")) throw ConfigError(s.KeyPath("key") + ": required (the job key to move)");
  p.key = s.String("key", "");
  const auto known = std::find_if(kSweepableKeys.begin(), kSweepableKeys.end(),
                                  [&](const SweepableKey& k) { return p.key == k.key; });
  if (known == kSweepableKeys.end()) {
    std::vector<std::string> names;
    for (const SweepableKey& k : kSweepableKeys) names.push_back(k.key);
    ConfigSection::FailValue(s.KeyPath("key"), p.key,
                             "must be one of " + ConfigSection::Join(names));
  }
  for (std::size_t j = 0; j < job->parameters.size(); ++j) {
    if (job->parameters[j].key == p.key) {
      ConfigSection::FailValue(s.KeyPath("key"), p.key,
                               "repeats parameters[" + std::to_string(j) + "].key");
    }
  }
  DesignParameter& d = p.design;
  d.name = known->column;
  const std::string scale = s.String("scale", "linear");
  if (scale == "log") {
    d.scale = ParameterScale::kLog;
  } else if (scale != "linear") {
    ConfigSection::FailValue(s.KeyPath("scale"), scale, "must be \"linear\" or \"log\"");
  }

  const bool by_values = kind == DesignKind::kOneAtATime || kind == DesignKind::kGrid;
  const bool has_range = s.Has("min") || s.Has("max");
  if (has_range && !(s.Has("min") && s.Has("max"))) {
    throw ConfigError(path + ": give both min and max");
  }
  if (has_range) {
    d.min = s.Number("min", 0.0);
    d.max = s.Number("max", 0.0);
    if (!(d.min < d.max)) {
      throw ConfigError(s.KeyPath("min") + " = " + FormatValue(d.min) + ": must be < " +
                        s.KeyPath("max") + " = " + FormatValue(d.max));
    }
    if (d.scale == ParameterScale::kLog && !(d.min > 0.0)) {
      throw ConfigError(s.KeyPath("min") + " = " + FormatValue(d.min) +
                        ": must be > 0 on a log scale");
    }
  }
  if (by_values) {
    if (s.Has("values") == has_range) {
      throw ConfigError(path + ": design type " + kind_name +
                        " needs either \"values\" or \"min\", \"max\" and \"levels\"");
    }
    if (s.Has("values")) {
      if (s.Has("levels")) throw ConfigError(s.KeyPath("levels") + ": not used with values");
      const json& values = *s.Find("values");
      if (!values.is_array() || values.empty() || values.size() > kMaxSweepPoints) {
        ConfigSection::FailValue(
            s.KeyPath("values"), values,
            "must be a list of 1 to " + std::to_string(kMaxSweepPoints) + " numbers");
      }
      for (std::size_t k = 0; k < values.size(); ++k) {
        const std::string name = s.KeyPath("values") + "[" + std::to_string(k) + "]";
        const double v = ConfigSection::NumberOf(name, values[k]);
        for (std::size_t m = 0; m < d.values.size(); ++m) {
          if (d.values[m] == v) {
            throw ConfigError(name + " = " + FormatValue(v) + ": repeats " + s.KeyPath("values") +
                              "[" + std::to_string(m) + "]");
          }
        }
        if (d.scale == ParameterScale::kLog && !(v > 0.0)) {
          throw ConfigError(name + " = " + FormatValue(v) + ": must be > 0 on a log scale");
        }
        d.values.push_back(v);
      }
      d.min = *std::min_element(d.values.begin(), d.values.end());
      d.max = *std::max_element(d.values.begin(), d.values.end());
    } else {
      if (!s.Has("levels")) {
        throw ConfigError(path + ": with min and max, design type " + kind_name +
                          " needs \"levels\" (the number of values)");
      }
      const int levels = static_cast<int>(s.Integer("levels", 0, 2, kMaxSweepPoints));
      d.values = EvenlySpacedValues(d, levels);
    }
  } else {
    if (!has_range) {
      throw ConfigError(path + ": design type " + kind_name + " needs \"min\" and \"max\"");
    }
    for (const char* key : {"values", "levels"}) {
      if (s.Has(key)) {
        throw ConfigError(s.KeyPath(key) + ": not used by design type " + kind_name +
                          " (it samples the range min..max)");
      }
    }
  }
  if (kind == DesignKind::kOneAtATime) {
    const std::optional<double> base = BaseValue(job->base, p.key);
    if (!base) {
      throw ConfigError(s.KeyPath("key") + " = \"" + p.key + "\": design type oat moves away " +
                        "from the base value, and base." + p.key + " is not a number");
    }
    d.base = *base;
    if (std::all_of(d.values.begin(), d.values.end(), [&](double v) { return v == d.base; })) {
      throw ConfigError(path + ": every value equals the base value " + FormatValue(d.base) +
                        " of base." + p.key + ": the parameter would never move");
    }
  }
  job->parameters.push_back(p);
}

// Refuses a design of more than kMaxSweepPoints points, counted from the parsed job before any
// point is made: oat one base point and one per moved value, grid the product of the value
// counts, lhs its points, morris k + 1 per trajectory.
void RequireDesignSize(const SweepJob& job) {
  const DesignOptions& d = job.design;
  double points = 0.0;  // a double: a grid's product may not fit any integer
  std::string how;
  switch (d.kind) {
    case DesignKind::kOneAtATime:
      points = 1.0;
      for (const SweepParameter& p : job.parameters) points += p.design.values.size();
      how = "1 base point and one per value";
      break;
    case DesignKind::kGrid:
      points = 1.0;
      for (const SweepParameter& p : job.parameters) {
        points *= static_cast<double>(p.design.values.size());
        how += (how.empty() ? "" : " x ") + std::to_string(p.design.values.size());
      }
      how += " values";
      break;
    case DesignKind::kLatinHypercube:
      return;  // design.points is bounded where it is read
    case DesignKind::kMorris:
      points = static_cast<double>(d.trajectories) * (job.parameters.size() + 1.0);
      how = std::to_string(d.trajectories) + " trajectories of " +
            std::to_string(job.parameters.size() + 1) + " points";
      break;
  }
  if (points > static_cast<double>(kMaxSweepPoints)) {
    char count[32];
    std::snprintf(count, sizeof count, "%.4g", points);
    throw ConfigError(std::string("design.type = \"") + DesignKindName(d.kind) + "\": " + how +
                      " make " + count + " points; a sweep has at most " +
                      std::to_string(kMaxSweepPoints) + " (each point is a run)");
  }
}

void ParseOutput(const ConfigSection& s, SweepJob* job) {
  job->output.point_files = s.Bool("point_files", true);
  job->output.fields = s.Bool("fields", false);
  if (job->output.fields && !job->output.point_files) {
    throw ConfigError(s.KeyPath("fields") + " = true: needs output.point_files = true (fields " +
                      "are written into each point's folder)");
  }
}

// The sections a packing depends on (kernel::PrepareSample: sample, engine, wall friction and
// dashpots, confining stress, servo), from a point's resolved job. Points with equal keys can
// shear one packing.
std::string PackingKey(const RunConfig& config) {
  json resolved = ResolvedJson(config);
  json engine = resolved["engine"];
  engine.erase("threads");  // results do not depend on it (kernel determinism)
  json walls = resolved["walls"];
  walls.erase("kn_N_per_m");  // preparation gives the walls the particles' stiffness
  walls.erase("kn_over_ks");
  // Packings are made with the point's own law (stiffness, rolling resistance, Hertz moduli)
  // and consolidated with its own friction (kernel::PrepareSample): only points alike in those
  // share one.
  const json& contact = resolved["contact"];
  json key = {{"sample", resolved["sample"]},
              {"engine", engine},
              {"local_damping", contact["local_damping"]},
              {"walls", walls},
              {"servo", resolved["servo"]},
              {"confining_kPa", resolved["test"]["confining_kPa"]}};
  for (const char* law :
       {"kn_N_per_m", "kn_over_ks", "friction", "model", "rolling_friction",
        "rolling_stiffness_factor", "shear_modulus_MPa", "poisson_ratio", "normal_exponent"}) {
    key[law] = contact[law];
  }
  return key.dump();
}

std::string PointLabel(std::size_t index, const std::vector<DesignParameter>& parameters,
                       const std::vector<double>& values) {
  std::string label = "point " + std::to_string(index) + " (";
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    label += (i ? ", " : "") + parameters[i].name + " = " + FormatValue(values[i]);
  }
  return label + ")";
}

std::string PointFolder(std::size_t index, std::size_t points) {
  const int width = std::max<int>(4, static_cast<int>(std::to_string(points - 1).size()));
  char text[40];
  std::snprintf(text, sizeof text, "point_%0*zu", width, index);
  return text;
}

// The journal payload of one finished point: its status and responses.
json PointPayload(const kernel::TriaxialResult& result, const RunConfig& config,
                  std::size_t point) {
  const kernel::TriaxialOptions& o = config.base;
  json responses = json::object();
  for (const std::string& name : kResponseNames) responses[name] = nullptr;
  json notes = json::array();
  if (result.status == kernel::TriaxialStatus::kCompleted) {
    const CurveMetrics m = ComputeCurveMetrics(result.curve, o.drainage, o.confining_stress,
                                               "point " + std::to_string(point));
    auto set = [&](const char* name, const std::optional<double>& v) {
      if (v && std::isfinite(*v)) responses[name] = *v;
    };
    set("peak_deviator_kPa", m.peak_deviator_kPa);
    set("axial_strain_at_peak_pct", m.axial_strain_at_peak_pct);
    set("E50_MPa", m.E50_MPa);
    set("residual_deviator_kPa", m.residual_deviator_kPa);
    set("max_contraction_pct", m.max_contraction_pct);
    set("final_volumetric_strain_pct", m.final_volumetric_strain_pct);
    set("peak_excess_pore_pressure_kPa", m.peak_excess_pore_pressure_kPa);
    set("coordination_initial", m.coordination_initial);
    set("coordination_max", m.coordination_max);
    set("coordination_final", m.coordination_final);
    if (!result.curve.empty()) {
      const kernel::CurvePoint& last = result.curve.back();
      responses["bonds_broken"] = last.bonds_broken_tensile + last.bonds_broken_shear;
    }
    if (result.porosity_consolidated > 0.0) {
      responses["porosity_consolidated"] = result.porosity_consolidated;
    }
    for (const std::string& note : m.notes) notes.push_back(note);
  }
  return json{{"point", point},
              {"status", kernel::TriaxialStatusName(result.status)},
              {"message", result.message},
              {"particles", result.particles},
              {"responses", responses},
              {"notes", notes},
              {"wall_time_s", result.wall_time_s}};
}

// The result of a point whose shared packing could not be prepared: what RunTriaxialTest
// returns when its own preparation fails (kernel/protocol/triaxial_test.cpp, step 1).
kernel::TriaxialResult FailedPreparationResult(const kernel::PreparedSample& prepared) {
  kernel::TriaxialResult result;
  result.preparation_attempts = prepared.attempts;
  result.generation_steps = prepared.total_steps;
  TRIAXCAL_CHECK(prepared.status != kernel::PreparationStatus::kReady &&
                 prepared.status != kernel::PreparationStatus::kStopped);  // the caller's
  result.status = kernel::TriaxialStatusOf(prepared.status);
  // As RunTriaxialTest words it: the porosity message names its cause already.
  result.message = result.status == kernel::TriaxialStatus::kUnreachablePorosity
                       ? prepared.message
                       : "preparation: " + prepared.message;
  return result;
}

std::string DesignCsv(const SweepPlan& plan) {
  std::string out = "point,trajectory,step,changed_parameter,direction";
  for (const DesignParameter& p : plan.parameters) out += "," + p.name;
  out += "\n";
  const bool oat = plan.design.kind == DesignKind::kOneAtATime;
  for (std::size_t n = 0; n < plan.design.points.size(); ++n) {
    const DesignPoint& point = plan.design.points[n];
    out += std::to_string(n) + ",";
    out += point.trajectory >= 0 ? std::to_string(point.trajectory) : "";
    out += ",";
    out += point.step >= 0 ? std::to_string(point.step) : "";
    out += ",";
    if (point.changed >= 0) {
      out += plan.parameters[point.changed].name;
    } else if (oat) {
      out += "base";
    }
    out += ",";
    out += point.direction != 0 ? std::to_string(point.direction) : "";
    for (const double v : point.values) out += "," + Cell(v);
    out += "\n";
  }
  return out;
}

// A design point's journal record, or nullptr while it has none.
const JournalRecord* RecordOf(const Journal& journal, const DesignPoint& point) {
  return journal.Find(point.values);
}

std::string TableCsv(const SweepPlan& plan, const Journal& journal) {
  std::string out = "point";
  for (const DesignParameter& p : plan.parameters) out += "," + p.name;
  for (const std::string& r : kResponseNames) out += "," + r;
  out += ",status,message\n";
  for (std::size_t n = 0; n < plan.design.points.size(); ++n) {
    const DesignPoint& point = plan.design.points[n];
    out += std::to_string(n);
    for (const double v : point.values) out += "," + Cell(v);
    const JournalRecord* record = RecordOf(journal, point);
    for (const std::string& r : kResponseNames) {
      out += ",";
      if (record == nullptr) continue;
      const json& value = record->payload["responses"][r];
      if (value.is_number()) out += Cell(value.get<double>());
    }
    if (record == nullptr) {
      out += ",pending,\n";
      continue;
    }
    const std::string status = record->payload["status"].get<std::string>();
    out += "," + status + ",";
    if (status != "completed") out += CsvTextCell(record->payload["message"].get<std::string>());
    out += "\n";
  }
  return out;
}

std::vector<std::vector<double>> ResponseMatrix(const SweepPlan& plan, const Journal& journal) {
  std::vector<std::vector<double>> matrix;
  for (const DesignPoint& point : plan.design.points) {
    std::vector<double> row(kResponseNames.size(), std::numeric_limits<double>::quiet_NaN());
    if (const JournalRecord* record = RecordOf(journal, point)) {
      for (std::size_t j = 0; j < kResponseNames.size(); ++j) {
        const json& value = record->payload["responses"][kResponseNames[j]];
        if (value.is_number()) row[j] = value.get<double>();
      }
    }
    matrix.push_back(row);
  }
  return matrix;
}

ordered_json SummaryDefinitions() {
  return ordered_json{
      {"table.csv",
       "one row per design point: its parameter values, the responses "
       "(calibrate/output/run_outputs.h "
       "definitions; bonds_broken = tensile + shear breaks by the end; porosity_consolidated "
       "before shearing), status and, for a failed run, its message; responses are empty "
       "unless status is completed"},
      {"sensitivity.csv",
       "oat: oat_slope (least squares of the response on the parameter over the base and the "
       "points moving it) and oat_slope_normalised = oat_slope p0 / R0; morris: elementary "
       "effects EE = d (R_after - R_before) / delta in unit-range coordinates, morris_mu = "
       "mean EE, morris_mu_star = mean |EE|, morris_sigma = sample std of EE"},
      {"runs", "distinct points (a Morris design may visit one point twice; it runs once)"},
      {"shared_packings",
       "packings prepared once and sheared by several points (design.share_packings)"}};
}

}  // namespace

const std::vector<SweepableKey>& SweepableKeys() { return kSweepableKeys; }
const std::vector<std::string>& SweepResponseNames() { return kResponseNames; }

SweepJob ParseSweepJob(const json& document, const std::string& job_dir) {
  const ConfigSection top(&document, "", kTopKeys);
  SweepJob job;
  const json* base = top.Find("base");
  if (base == nullptr) {
    throw ConfigError("base: required (a triaxcal run job, or the path of one)");
  }
  if (base->is_string()) {
    fs::path path(base->get<std::string>());
    if (path.is_relative()) path = fs::path(job_dir) / path;
    try {
      job.base_document = ParseJobText(ReadText(path.string(), "base job"));
    } catch (const ConfigError& error) {
      throw ConfigError("base = " + CutForMessage(base->dump()) + ": " + error.what());
    }
  } else if (base->is_object()) {
    job.base_document = *base;
  } else {
    ConfigSection::FailValue("base", *base, "must be a triaxcal run job (an object) or its path");
  }
  job.base = ParseRunConfig(job.base_document, "base");

  if (!top.Has("design")) {
    throw ConfigError("design: required (an object with \"type\": oat, grid, lhs or morris)");
  }
  ParseDesign(top.Child("design", kDesignKeys), &job);

  const json* parameters = top.Find("parameters");
  if (parameters == nullptr || !parameters->is_array() || parameters->empty()) {
    throw ConfigError("parameters" +
                      (parameters == nullptr ? std::string(": required")
                                             : " = " + CutForMessage(parameters->dump())) +
                      ": must be a non-empty list of parameter objects");
  }
  for (std::size_t i = 0; i < parameters->size(); ++i) {
    ParseParameter((*parameters)[i], i, &job);
  }
  RequireDesignSize(job);

  const bool confining_swept =
      std::any_of(job.parameters.begin(), job.parameters.end(),
                  [](const SweepParameter& p) { return p.key == kConfiningKey; });
  if (!confining_swept && job.base.confining_stresses.size() != 1) {
    throw ConfigError(
        "base.test.confining_kPa: " + std::to_string(job.base.confining_stresses.size()) +
        " pressures; a sweep point runs at one (give one, or sweep test.confining_kPa "
        "as a parameter)");
  }
  ParseOutput(top.Child("output", kOutputKeys), &job);
  return job;
}

SweepJob LoadSweepJob(const std::string& path) {
  try {
    const std::string dir = fs::path(path).parent_path().string();
    return ParseSweepJob(ParseJobText(ReadText(path, "sweep file")), dir.empty() ? "." : dir);
  } catch (const ConfigError& error) {
    throw ConfigError(path + ": " + error.what());
  }
}

json ResolvedSweepJson(const SweepJob& job) {
  const DesignOptions& d = job.design;
  json design = {{"type", DesignKindName(d.kind)}, {"share_packings", job.share_packings}};
  if (d.kind == DesignKind::kLatinHypercube) design["points"] = d.points;
  if (d.kind == DesignKind::kMorris) {
    design["trajectories"] = d.trajectories;
    design["levels"] = d.levels;
  }
  if (d.kind == DesignKind::kLatinHypercube || d.kind == DesignKind::kMorris) {
    design["seed"] = d.seed;
  }
  json parameters = json::array();
  for (const SweepParameter& p : job.parameters) {
    json item = {{"key", p.key},
                 {"scale", p.design.scale == ParameterScale::kLog ? "log" : "linear"}};
    if (d.kind == DesignKind::kOneAtATime || d.kind == DesignKind::kGrid) {
      item["values"] = p.design.values;
    } else {
      item["min"] = p.design.min;
      item["max"] = p.design.max;
    }
    parameters.push_back(item);
  }
  return json{{"base", job.base_document},
              {"design", design},
              {"parameters", parameters},
              {"output", {{"point_files", job.output.point_files}, {"fields", job.output.fields}}}};
}

SweepPlan PlanSweep(const SweepJob& job) {
  SweepPlan plan;
  for (const SweepParameter& p : job.parameters) plan.parameters.push_back(p.design);
  plan.design = MakeDesign(job.design, plan.parameters);
  for (std::size_t n = 0; n < plan.design.points.size(); ++n) {
    const std::vector<double>& values = plan.design.points[n].values;
    json document = job.base_document;
    for (std::size_t i = 0; i < job.parameters.size(); ++i) {
      const auto [section, name] = SplitKey(job.parameters[i].key);
      if (!document.contains(section) || !document[section].is_object()) {
        document[section] = json::object();
      }
      document[section][name] = values[i];
    }
    try {
      RunConfig config = ParseRunConfig(document, "base");
      try {
        OptionsForConfining(config, 0).Validate();
      } catch (const ConfigError& error) {
        throw ConfigError(std::string("the kernel refuses the options: ") + error.what());
      }
      plan.configs.push_back(std::move(config));
    } catch (const ConfigError& error) {
      throw ConfigError(PointLabel(n, plan.parameters, values) + ": " + error.what());
    }
  }
  json base = job.base_document;
  if (base.contains("engine") && base["engine"].is_object()) base["engine"].erase("threads");
  std::string text = std::string(kFingerprintFormat) + "\n" + base.dump() + "\n";
  for (const SweepParameter& p : job.parameters) text += p.key + "\n";
  // A base without the key meant this tolerance before the key existed, and another one since:
  // the tolerance in force enters unless it is the old one (so those journals resume).
  const double tolerance = job.base.base.sample.porosity_tolerance;
  if (tolerance != kPorosityToleranceOfOlderJobs) {
    text += "sample.porosity_tolerance " + json(tolerance).dump() + "\n";
  }
  plan.fingerprint = std::string(kFingerprintFormat) + ":" + Fnv1a64Hex(text);
  return plan;
}

SweepOutcome RunSweep(const SweepJob& job, const std::string& out_dir,
                      const SweepRunOptions& options) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  auto keep_going = [&]() { return !options.keep_going || options.keep_going(); };

  // 1. Everything that can be refused, before anything is written.
  const SweepPlan plan = PlanSweep(job);
  const std::size_t points = plan.design.points.size();
  const fs::path out(out_dir);
  const fs::path journal_path = out / "journal.jsonl";
  std::error_code error;
  if (fs::exists(out)) {
    if (!fs::is_directory(out)) {
      throw ConfigError("sweep --out " + out_dir + ": exists and is not a directory");
    }
    if (!fs::is_empty(out, error) && !fs::exists(journal_path)) {
      throw ConfigError("sweep --out " + out_dir +
                        ": directory is not empty and holds no sweep journal (journal.jsonl): "
                        "choose a new one, or the folder of the sweep to resume");
    }
    RefuseSymbolicLinksInside("sweep", out_dir);
  }
  distributed::Barrier();  // every rank has looked at --out before rank 0 writes into it
  fs::create_directories(out, error);
  if (error) throw ConfigError("sweep --out " + out_dir + ": cannot create: " + error.message());
  Journal journal = Journal::Open(journal_path.string(), plan.fingerprint);
  WriteFilesAtomically(
      {{(out / "resolved.json").string(), ResolvedSweepJson(job).dump(2) + "\n"},
       {(out / "base_resolved.json").string(), ResolvedJson(job.base).dump(2) + "\n"},
       {(out / "design.csv").string(), DesignCsv(plan)}});

  // 2. The distinct points not yet journaled.
  SweepOutcome outcome;
  outcome.points = points;
  std::vector<std::size_t> first_of_run;  // the first design point of each distinct point
  {
    std::set<std::vector<double>> seen;
    for (std::size_t n = 0; n < points; ++n) {
      if (seen.insert(plan.design.points[n].values).second) first_of_run.push_back(n);
    }
  }
  outcome.runs = first_of_run.size();
  std::vector<std::size_t> pending;  // design point indices
  for (const std::size_t n : first_of_run) {
    if (RecordOf(journal, plan.design.points[n]) != nullptr) {
      ++outcome.replayed;
    } else {
      pending.push_back(n);
    }
  }
  if (outcome.replayed > 0) {
    log("resuming: " + std::to_string(outcome.replayed) + " of " + std::to_string(outcome.runs) +
        " points are in the journal");
  }

  // 3. One run per pending point.
  auto point_dir = [&](std::size_t n) { return out / "points" / PointFolder(n, points); };
  std::vector<kernel::TriaxialOptions> runs;
  for (const std::size_t n : pending) {
    kernel::TriaxialOptions run = OptionsForConfining(plan.configs[n], 0);
    run.on_snapshot = nullptr;
    if (job.output.point_files && job.output.fields && !run.snapshot_strains.empty()) {
      run.on_snapshot = FieldSnapshotWriter((point_dir(n) / "fields").string(),
                                            run.snapshot_strains, plan.configs[n].field_formats);
    } else {
      run.snapshot_strains.clear();
    }
    runs.push_back(std::move(run));
  }

  auto record = [&](std::size_t run_index, const kernel::TriaxialResult& result) {
    const std::size_t n = pending[run_index];
    const RunConfig& config = plan.configs[n];
    if (job.output.point_files) {
      const fs::path dir = point_dir(n);
      WriteRunFiles(dir.string(), result, config.base.drainage, config.base.confining_stress);
      WriteFilesAtomically(
          {{(dir / "resolved.json").string(), ResolvedJson(config).dump(2) + "\n"}});
    }
    EvaluationOutcome evaluation;
    evaluation.status = kernel::TriaxialStatusName(result.status);
    evaluation.payload = PointPayload(result, config, n);
    journal.Append(plan.design.points[n].values, evaluation, result.wall_time_s);
    ++outcome.computed;
    std::string line = "[" + std::to_string(outcome.replayed + outcome.computed) + "/" +
                       std::to_string(outcome.runs) + "] " +
                       PointLabel(n, plan.parameters, plan.design.points[n].values) + ": " +
                       evaluation.status;
    const json& peak = evaluation.payload["responses"]["peak_deviator_kPa"];
    if (peak.is_number()) line += ", peak " + Cell(peak.get<double>()) + " kPa";
    if (result.status != kernel::TriaxialStatus::kCompleted) line += ": " + result.message;
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, " (%.1f s)", result.wall_time_s);
    log(line + seconds);
  };

  // Shared packings: one preparation per group of pending points with the same packing inputs.
  std::vector<bool> done(runs.size(), false);  // recorded without a batch run
  std::size_t shared_packings = 0;
  if (job.share_packings) {
    std::map<std::string, std::vector<std::size_t>> groups;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      groups[PackingKey(plan.configs[pending[k]])].push_back(k);
    }
    std::vector<const std::vector<std::size_t>*> shared;
    for (const auto& [key, members] : groups) {
      if (members.size() >= 2) shared.push_back(&members);
    }
    // Several at once with the batch's split of the cores (BatchOptions): one preparation at a
    // time on every core would be slower on a shared machine, where a multi-threaded run whose
    // threads wait for a busy core is several times slower than a single-threaded one
    // (measured: a run of experiments/quick.json takes 6.3 s on 1 thread, 21 s on 2 threads
    // while another job holds one of the 2 cores).
    const BatchSplit split = ResolveBatchSplit(options.batch, shared.size());
    std::vector<kernel::PreparedSample> prepared(shared.size());
    for (kernel::PreparedSample& p : prepared) p.status = kernel::PreparationStatus::kStopped;
    std::mutex lock;  // keep_going and log are called by one worker at a time, as in a batch
    const std::function<bool()> proceed = [&] {
      std::lock_guard<std::mutex> guard(lock);
      return keep_going();
    };
    const auto prepare = [&](std::size_t g) {
      if (!proceed()) return;
      const kernel::TriaxialOptions& first = runs[shared[g]->front()];
      kernel::EngineOptions engine = first.engine;
      engine.threads = split.threads_per_run;
      {
        std::lock_guard<std::mutex> guard(lock);
        log("preparing one packing for " + std::to_string(shared[g]->size()) +
            " points (porosity " + FormatValue(first.sample.porosity) + ", confining " +
            FormatValue(first.confining_stress / 1000.0) + " kPa)");
      }
      prepared[g] = kernel::PrepareSample(first.sample, engine, first.contact.linear,
                                          first.wall_contact, first.confining_stress, first.servo,
                                          kernel::PreparationStart(), proceed);
    };
    if (distributed::Distributed()) {
      // Over the ranks of an MPI job; every rank receives every packing.
      distributed::DistributeTasks(
          shared.size(), split.workers,
          [&](std::size_t g) {
            prepare(g);
            return distributed::EncodePreparedSample(prepared[g]);
          },
          [&](std::size_t g, const std::string& bytes) {
            prepared[g] = distributed::DecodePreparedSample(bytes);
          },
          nullptr, {});
    } else {
      ForEachConcurrently(shared.size(), split.workers, prepare);
    }
    for (std::size_t g = 0; g < shared.size(); ++g) {
      const std::vector<std::size_t>& members = *shared[g];
      // Not started or stopped: the batch below meets the stop too.
      if (prepared[g].status == kernel::PreparationStatus::kStopped) continue;
      if (prepared[g].status == kernel::PreparationStatus::kReady) {
        const auto packing = std::make_shared<const kernel::Packing>(prepared[g].packing);
        for (const std::size_t k : members) runs[k].packing = packing;
        ++shared_packings;
        continue;
      }
      const kernel::TriaxialResult failed = FailedPreparationResult(prepared[g]);
      for (const std::size_t k : members) {
        record(k, failed);
        done[k] = true;
      }
    }
  }

  // 4. The batch.
  std::vector<kernel::TriaxialOptions> batch;
  std::vector<std::size_t> batch_run;  // index into runs
  for (std::size_t k = 0; k < runs.size(); ++k) {
    if (done[k]) continue;
    batch.push_back(runs[k]);
    batch_run.push_back(k);
  }
  if (keep_going() && !batch.empty()) {
    RunTriaxialBatch(
        batch, options.batch,
        [&](std::size_t index, const kernel::TriaxialResult& result) {
          // A run stopped on request is not a result: it runs again on resume.
          if (result.status == kernel::TriaxialStatus::kStopped) return;
          if (result.status != kernel::TriaxialStatus::kCompleted && !keep_going()) return;
          record(batch_run[index], result);
        },
        options.keep_going ? std::function<bool()>(keep_going) : std::function<bool()>());
  }

  // 5. The tables, from the journal alone.
  std::vector<std::string> notes;
  std::vector<OutputFile> files = {{(out / "table.csv").string(), TableCsv(plan, journal)}};
  if (plan.design.kind == DesignKind::kOneAtATime || plan.design.kind == DesignKind::kMorris) {
    const std::vector<SensitivityRow> rows = ComputeSensitivity(
        plan.design, plan.parameters, kResponseNames, ResponseMatrix(plan, journal), &notes);
    files.push_back({(out / "sensitivity.csv").string(), SensitivityCsv(rows)});
  }
  std::map<std::string, std::size_t> status_counts;
  double run_time_s = 0.0;
  std::size_t with_result = 0;
  for (const DesignPoint& point : plan.design.points) {
    const JournalRecord* r = RecordOf(journal, point);
    if (r == nullptr) continue;
    ++with_result;
    ++status_counts[r->status];
    if (r->status == "completed") {
      ++outcome.completed;
    } else {
      ++outcome.failed;
    }
  }
  for (const JournalRecord& r : journal.records()) run_time_s += r.wall_time_s;
  outcome.complete = with_result == points;
  outcome.stopped = !outcome.complete && !keep_going();
  outcome.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  ordered_json counts = ordered_json::object();
  for (const auto& [status, count] : status_counts) counts[status] = count;
  const ordered_json summary = {{"format", kSweepSummaryFormat},
                                {kBuildInfoKey, BuildInfoJson()},
                                {"design", DesignKindName(plan.design.kind)},
                                {"complete", outcome.complete},
                                {"stopped", outcome.stopped},
                                {"points", points},
                                {"runs", outcome.runs},
                                {"completed_points", outcome.completed},
                                {"failed_points", outcome.failed},
                                {"pending_points", points - with_result},
                                {"status_counts", counts},
                                {"replayed_runs", outcome.replayed},
                                {"computed_runs", outcome.computed},
                                {"shared_packings", shared_packings},
                                {"wall_time_s", outcome.wall_time_s},
                                {"run_time_s_total", run_time_s},
                                {"fingerprint", plan.fingerprint},
                                {"morris_delta", plan.design.kind == DesignKind::kMorris
                                                     ? ordered_json(plan.design.morris_delta)
                                                     : ordered_json()},
                                {"definitions", SummaryDefinitions()},
                                {"notes", notes}};
  files.push_back({(out / "sweep_summary.json").string(), summary.dump(2) + "\n"});
  WriteFilesAtomically(files);
  return outcome;
}

}  // namespace triaxcal::calibrate
