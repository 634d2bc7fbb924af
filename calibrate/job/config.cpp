#include "calibrate/job/config.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include "calibrate/io/input_file.h"
#include "kernel/core/constants.h"
#include "kernel/core/error.h"
#include "kernel/measure/stability.h"

namespace triaxcal::calibrate {
namespace {

using nlohmann::json;

// --- Unit conversions: the only ones on the input side. ---------------------------------------
// Each is a single correctly rounded operation, hence monotonic, so ShortestPreimage() can find a
// config value that converts back to a given SI value exactly.
double MillimetresToMetres(double mm) { return mm / 1000.0; }
double KilopascalsToPascals(double kpa) { return kpa * 1000.0; }
double PercentToFraction(double pct) { return pct / 100.0; }

// The shortest decimal u near `guess` with forward(u) == target exactly, so that the resolved job
// both reads well (39.1, not 39.100000000000001) and parses back to the same double. Falls back
// to a search over neighbouring doubles, then to `guess` (only for targets no config value
// produces, which ParseRunConfig never stores).
template <typename Forward>
double ShortestPreimage(double target, double guess, Forward forward) {
  for (int precision = 1; precision <= 17; ++precision) {
    char text[64];
    std::snprintf(text, sizeof text, "%.*g", precision, guess);
    const double candidate = std::strtod(text, nullptr);
    if (forward(candidate) == target) return candidate;
  }
  double up = guess, down = guess;
  for (int step = 0; step < 64; ++step) {
    up = std::nextafter(up, std::numeric_limits<double>::infinity());
    down = std::nextafter(down, -std::numeric_limits<double>::infinity());
    if (forward(up) == target) return up;
    if (forward(down) == target) return down;
  }
  return guess;
}

}  // namespace

double MegapascalsToPascals(double mpa) { return mpa * 1e6; }
double PascalsToMegapascals(double pa) {
  return ShortestPreimage(pa, pa / 1e6, MegapascalsToPascals);
}

namespace {

double MetresToMillimetres(double m) {
  return ShortestPreimage(m, m * 1000.0, MillimetresToMetres);
}
double PascalsToKilopascals(double pa) {
  return ShortestPreimage(pa, pa / 1000.0, KilopascalsToPascals);
}
double FractionToPercent(double f) { return ShortestPreimage(f, f * 100.0, PercentToFraction); }
// kn / ks as written in the job, given the stored kn and ks = kn / ratio.
double StiffnessRatio(double kn, double ks) {
  return ShortestPreimage(ks, kn / ks, [kn](double ratio) { return kn / ratio; });
}

// --- Messages. ---------------------------------------------------------------------------------

[[noreturn]] void FailValue(const std::string& key, const json& value, const std::string& rule) {
  throw ConfigError(key + " = " + CutForMessage(value.dump()) + ": " + rule);
}

[[noreturn]] void Fail(const std::string& key, double value, const std::string& rule) {
  throw ConfigError(key + " = " + FormatValue(value) + ": " + rule);
}

void RequireBelow(const std::string& key, double value, double hi, const std::string& what) {
  if (!(value < hi)) Fail(key, value, "must be < " + FormatValue(hi) + what);
}

void RequireAtMost(const std::string& key, double value, double hi, const std::string& what) {
  if (!(value <= hi)) Fail(key, value, "must be <= " + FormatValue(hi) + what);
}

// (lo, hi]
void RequireInOpenClosedRange(const std::string& key, double value, double lo, double hi) {
  if (!(value > lo && value <= hi)) {
    Fail(key, value, "must be in (" + FormatValue(lo) + ", " + FormatValue(hi) + "]");
  }
}

// --- Reading one JSON object of the job, with its dotted key path. ----------------------------

using Section = ConfigSection;

// sample.max_generation_friction: "model" (the default) stops the density search at the model's
// friction; a number in (0, 1] lets it prepare with up to that much, above the model's friction
// too (kernel::SampleOptions::generation_friction_above_model): looser packings, for soils whose
// loose states the model's friction alone does not hold.
void ParseMaxGenerationFriction(const ConfigSection& s, const std::string& friction_key,
                                const kernel::SampleOptions& d, kernel::SampleOptions* o) {
  const nlohmann::json* value = s.Find("max_generation_friction");
  o->max_generation_friction = d.max_generation_friction;
  o->generation_friction_above_model = d.generation_friction_above_model;
  if (value == nullptr) return;
  const std::string key = s.KeyPath("max_generation_friction");
  // "model" is every job's setting without the key (a resolved job says it, whatever it searches).
  if (value->is_string() && value->get<std::string>() == "model") {
    o->generation_friction_above_model = false;
    return;
  }
  if (!value->is_number()) FailValue(key, *value, "must be \"model\" or a number in (0, 1]");
  if (!o->auto_generation_friction) {
    FailValue(key, *value,
              "applies to a searched density only (" + s.KeyPath(friction_key) + " = \"auto\")");
  }
  o->max_generation_friction = value->get<double>();
  RequireInOpenClosedRange(key, o->max_generation_friction, 0.0, 1.0);
  o->generation_friction_above_model = true;
}

// --- The sections. -------------------------------------------------------------------------------

const std::vector<std::string> kTopKeys = {"sample", "contact", "walls", "test", "servo", "engine"};
const std::vector<std::string> kSampleKeys = {"diameter_mm",
                                              "height_mm",
                                              "radius_min_mm",
                                              "radius_max_mm",
                                              "particle_density_kg_m3",
                                              "porosity",
                                              "porosity_tolerance",
                                              "seed",
                                              "method",
                                              "generation_friction",
                                              "compaction_friction",
                                              "max_generation_friction",
                                              "growth_steps",
                                              "max_settle_steps",
                                              "settle_force_ratio",
                                              "cloud_porosity",
                                              "relax_steps",
                                              "packing_file",
                                              "packing_format",
                                              "packing_walls",
                                              "packing_recentre",
                                              "packing_max_overlap_pct"};
const std::vector<std::string> kPackingWallKeys = {"lateral_radius_mm", "bottom_z_mm", "top_z_mm"};
const std::vector<std::string> kContactKeys = {"friction",
                                               "kn_N_per_m",
                                               "kn_over_ks",
                                               "local_damping",
                                               "normal_damping_ratio",
                                               "shear_damping_ratio",
                                               "rolling_friction",
                                               "rolling_stiffness_factor",
                                               "model",
                                               "shear_modulus_MPa",
                                               "poisson_ratio",
                                               "normal_exponent",
                                               "bond_tensile_N",
                                               "bond_shear_N",
                                               "bond_gap_mm"};
const std::vector<std::string> kWallKeys = {"kn_N_per_m",
                                            "kn_over_ks",
                                            "friction",
                                            "normal_damping_ratio",
                                            "shear_damping_ratio",
                                            "rolling_friction",
                                            "rolling_stiffness_factor",
                                            "shear_modulus_MPa",
                                            "poisson_ratio",
                                            "normal_exponent"};
const std::vector<std::string> kTestKeys = {"drainage",
                                            "confining_kPa",
                                            "axial_strain_end_pct",
                                            "inertial_number",
                                            "axial_strain_rate_per_s",
                                            "output_interval_pct",
                                            "measurement_radius_mm",
                                            "start_ramp_pct",
                                            "snapshot_strains_pct",
                                            "field_formats"};
const std::vector<std::string> kServoKeys = {"gain",
                                             "tolerance_pct",
                                             "force_ratio_tolerance",
                                             "max_consolidation_steps",
                                             "max_speed_fraction",
                                             "integral_fraction"};
const std::vector<std::string> kEngineKeys = {"threads",     "time_step_safety",
                                              "time_step_s", "time_step_limit_fraction",
                                              "skin_mm",     "reorder_particles"};

// sample.packing_file and its keys (the file is read later, by LoadJobPacking).
void ParsePackingSource(const Section& s, RunConfig* config) {
  RunConfig::PackingSource& p = config->packing_source;
  p = RunConfig::PackingSource();
  const json* file = s.Find("packing_file");
  if (file == nullptr || file->is_null()) {
    for (const char* key :
         {"packing_format", "packing_walls", "packing_recentre", "packing_max_overlap_pct"}) {
      if (s.Has(key)) {
        FailValue(s.KeyPath(key), *s.Find(key), "needs " + s.KeyPath("packing_file"));
      }
    }
    return;
  }
  if (!file->is_string() || file->get<std::string>().empty()) {
    FailValue(s.KeyPath("packing_file"), *file,
              "must be a path (relative to the job file's directory), or null");
  }
  if (!s.path().empty() && s.path() != "sample") {
    FailValue(s.KeyPath("packing_file"), *file,
              "only triaxcal run jobs read packing files (this job prepares its own)");
  }
  p.file = file->get<std::string>();
  const json* format = s.Find("packing_format");
  const std::string rule = "must be one of " + kernel::PackingFormatNames();
  if (format == nullptr) {
    throw ConfigError(s.KeyPath("packing_format") + ": required with " + s.KeyPath("packing_file") +
                      " (" + rule + ")");
  }
  if (!format->is_string() ||
      !kernel::PackingFormatFromName(format->get<std::string>(), &p.format)) {
    FailValue(s.KeyPath("packing_format"), *format, rule);
  }
  const json* walls = s.Find("packing_walls");
  if (walls != nullptr && !(walls->is_string() && *walls == "extent")) {
    if (!walls->is_object()) {
      FailValue(s.KeyPath("packing_walls"), *walls,
                "must be \"extent\" or an object with lateral_radius_mm, bottom_z_mm, top_z_mm");
    }
    const Section w = s.Child("packing_walls", kPackingWallKeys);
    for (const std::string& key : kPackingWallKeys) {
      if (!w.Has(key)) throw ConfigError(w.KeyPath(key) + ": required in " + w.path());
    }
    const double radius_mm = w.Number("lateral_radius_mm", 0.0);
    RequireWithin(w.KeyPath("lateral_radius_mm"), radius_mm, kLengthRangeMm);
    const double bottom_mm = w.Number("bottom_z_mm", 0.0);
    const double top_mm = w.Number("top_z_mm", 0.0);
    RequireInRange(w.KeyPath("bottom_z_mm"), bottom_mm, -kLengthRangeMm.hi, kLengthRangeMm.hi);
    RequireInRange(w.KeyPath("top_z_mm"), top_mm, -kLengthRangeMm.hi, kLengthRangeMm.hi);
    if (!(top_mm > bottom_mm)) {
      Fail(w.KeyPath("top_z_mm"), top_mm,
           "must be > " + w.KeyPath("bottom_z_mm") + " = " + FormatValue(bottom_mm));
    }
    p.placement.walls_given = true;
    p.placement.walls.lateral_radius = MillimetresToMetres(radius_mm);
    p.placement.walls.bottom_z = MillimetresToMetres(bottom_mm);
    p.placement.walls.top_z = MillimetresToMetres(top_mm);
  }
  p.placement.recentre = s.Bool("packing_recentre", false);
  const double overlap_pct =
      s.Number("packing_max_overlap_pct", FractionToPercent(kernel::PackingChecks().overlap_limit));
  RequireInOpenClosedRange(s.KeyPath("packing_max_overlap_pct"), overlap_pct, 0.0, 50.0);
  p.overlap_limit = PercentToFraction(overlap_pct);
  p.density_given = s.Has("particle_density_kg_m3");
}

void ParseSample(const Section& s, RunConfig* config) {
  kernel::SampleOptions& o = config->base.sample;
  const kernel::SampleOptions d;  // kernel defaults
  const double diameter_mm = s.Number("diameter_mm", MetresToMillimetres(d.diameter));
  const double height_mm = s.Number("height_mm", MetresToMillimetres(d.height));
  const double radius_min_mm = s.Number("radius_min_mm", MetresToMillimetres(d.radius_min));
  const double radius_max_mm = s.Number("radius_max_mm", MetresToMillimetres(d.radius_max));
  RequireWithin(s.KeyPath("diameter_mm"), diameter_mm, kLengthRangeMm);
  RequireWithin(s.KeyPath("height_mm"), height_mm, kLengthRangeMm);
  RequireWithin(s.KeyPath("radius_min_mm"), radius_min_mm, kLengthRangeMm);
  if (!(radius_max_mm >= radius_min_mm)) {
    Fail(s.KeyPath("radius_max_mm"), radius_max_mm,
         "must be >= " + s.KeyPath("radius_min_mm") + " = " + FormatValue(radius_min_mm));
  }
  // The generator's lattice needs room: the largest sphere below a quarter of the smaller side
  // (the kernel's SampleOptions rule, here in the job's names).
  RequireBelow(s.KeyPath("radius_max_mm"), radius_max_mm, 0.25 * std::min(diameter_mm, height_mm),
               ", a quarter of the smaller of " + s.KeyPath("diameter_mm") + " and " +
                   s.KeyPath("height_mm"));
  o.diameter = MillimetresToMetres(diameter_mm);
  o.height = MillimetresToMetres(height_mm);
  o.radius_min = MillimetresToMetres(radius_min_mm);
  o.radius_max = MillimetresToMetres(radius_max_mm);

  o.particle_density = s.Number("particle_density_kg_m3", d.particle_density);
  RequireWithin(s.KeyPath("particle_density_kg_m3"), o.particle_density, kParticleDensityRangeKgM3);
  o.porosity = s.Number("porosity", d.porosity);
  RequireInRange(s.KeyPath("porosity"), o.porosity, 0.2, 0.9);
  o.porosity_tolerance = s.Number("porosity_tolerance", d.porosity_tolerance);
  RequireInRange(s.KeyPath("porosity_tolerance"), o.porosity_tolerance, 1e-5, 0.05);
  o.seed = s.Unsigned("seed", d.seed);

  const std::string method = s.String("method", kernel::PreparationMethodName(d.method));
  if (method == "radius_expansion") {
    o.method = kernel::PreparationMethod::kRadiusExpansion;
  } else if (method == "compaction") {
    o.method = kernel::PreparationMethod::kCompaction;
  } else if (method == "distribute") {
    o.method = kernel::PreparationMethod::kDistribute;
  } else {
    FailValue(s.KeyPath("method"), json(method),
              "must be \"radius_expansion\", \"compaction\" or \"distribute\"");
  }
  // One friction controls each method's density: generation_friction for every method, which
  // the compaction method also takes as compaction_friction (one of the two).
  const bool compaction = o.method == kernel::PreparationMethod::kCompaction;
  if (s.Find("compaction_friction") != nullptr && !compaction) {
    FailValue(s.KeyPath("compaction_friction"), *s.Find("compaction_friction"),
              "applies to " + s.KeyPath("method") + " = \"compaction\" only; with \"" + method +
                  "\" the density is set by " + s.KeyPath("generation_friction"));
  }
  if (compaction && s.Find("compaction_friction") != nullptr &&
      s.Find("generation_friction") != nullptr) {
    FailValue(s.KeyPath("generation_friction"), *s.Find("generation_friction"),
              "give one of " + s.KeyPath("compaction_friction") + " and " +
                  s.KeyPath("generation_friction") + ", not both");
  }
  const std::string friction_key = compaction && s.Find("generation_friction") == nullptr
                                       ? "compaction_friction"
                                       : "generation_friction";
  const bool distribute = o.method == kernel::PreparationMethod::kDistribute;
  const std::string friction_rule = distribute
                                        ? "must be a number >= 0 (distribute searches nothing)"
                                        : "must be a number >= 0 or \"auto\"";
  const json* friction = s.Find(friction_key);
  // distribute relaxes and consolidates at the model's friction unless told otherwise (as
  // PFC's distribute cycles with the contact model in place); ParseRunConfig fills it in.
  o.auto_generation_friction = distribute ? false : d.auto_generation_friction;
  o.generation_friction = distribute ? -1.0 : d.generation_friction;
  if (friction != nullptr && friction->is_string()) {
    if (friction->get<std::string>() != "auto" || distribute) {
      FailValue(s.KeyPath(friction_key), *friction, friction_rule);
    }
    o.auto_generation_friction = true;
  } else if (friction != nullptr) {
    if (!friction->is_number()) FailValue(s.KeyPath(friction_key), *friction, friction_rule);
    o.auto_generation_friction = false;
    o.generation_friction = Section::NumberOf(s.KeyPath(friction_key), *friction);
    RequireWithin(s.KeyPath(friction_key), o.generation_friction, kFrictionRange);
  }
  ParseMaxGenerationFriction(s, friction_key, d, &o);
  o.cloud_porosity = s.Number("cloud_porosity", d.cloud_porosity);
  RequireInRange(s.KeyPath("cloud_porosity"), o.cloud_porosity, std::max(0.62, o.porosity), 0.95);
  o.relax_steps = s.Integer("relax_steps", d.relax_steps, 0, 1000000000);

  o.growth_steps = s.Integer("growth_steps", d.growth_steps, 10, 100000000);
  o.max_settle_steps = s.Integer("max_settle_steps", d.max_settle_steps, 0, 1000000000);
  o.settle_force_ratio = s.Number("settle_force_ratio", d.settle_force_ratio);
  RequireInOpenClosedRange(s.KeyPath("settle_force_ratio"), o.settle_force_ratio, 0.0, 1.0);
  ParsePackingSource(s, config);
}

// Reads kn, kn/ks, friction, dashpots and rolling resistance into `p`; defaults from `d`.
void ParseLinear(const Section& s, const kernel::LinearContactParams& d,
                 kernel::LinearContactParams* p) {
  p->normal_stiffness = s.Number("kn_N_per_m", d.normal_stiffness);
  RequireWithin(s.KeyPath("kn_N_per_m"), p->normal_stiffness, kNormalStiffnessRangeNPerM);
  const double ratio =
      s.Number("kn_over_ks", StiffnessRatio(d.normal_stiffness, d.shear_stiffness));
  RequireWithin(s.KeyPath("kn_over_ks"), ratio, kStiffnessRatioRange);
  p->shear_stiffness = p->normal_stiffness / ratio;
  p->friction = s.Number("friction", d.friction);
  RequireWithin(s.KeyPath("friction"), p->friction, kFrictionRange);
  p->normal_damping_ratio = s.Number("normal_damping_ratio", d.normal_damping_ratio);
  RequireInHalfOpenRange(s.KeyPath("normal_damping_ratio"), p->normal_damping_ratio, 0.0, 1.0);
  p->shear_damping_ratio = s.Number("shear_damping_ratio", d.shear_damping_ratio);
  RequireInHalfOpenRange(s.KeyPath("shear_damping_ratio"), p->shear_damping_ratio, 0.0, 1.0);
  p->rolling_friction = s.Number("rolling_friction", d.rolling_friction);
  RequireWithin(s.KeyPath("rolling_friction"), p->rolling_friction, kFrictionRange);
  p->rolling_stiffness_factor = s.Number("rolling_stiffness_factor", d.rolling_stiffness_factor);
  RequireWithin(s.KeyPath("rolling_stiffness_factor"), p->rolling_stiffness_factor,
                kRollingStiffnessFactorRange);
  // Hertz-Mindlin's moduli (PFC's hertz: G and nu of the grains), read whatever the model, so
  // that a job switches law by one key.
  p->model = d.model;
  const double g_mpa = s.Number("shear_modulus_MPa", PascalsToMegapascals(d.shear_modulus));
  RequireWithin(s.KeyPath("shear_modulus_MPa"), g_mpa, kShearModulusRangeMPa);
  p->shear_modulus = MegapascalsToPascals(g_mpa);
  p->poisson_ratio = s.Number("poisson_ratio", d.poisson_ratio);
  RequireInHalfOpenRange(s.KeyPath("poisson_ratio"), p->poisson_ratio, 0.0, 0.5);
  // 3/2: Hertz-Mindlin itself; another exponent: its power-law form (normal_models.h).
  p->normal_exponent = s.Number("normal_exponent", d.normal_exponent);
  RequireWithin(s.KeyPath("normal_exponent"), p->normal_exponent, kNormalExponentRange);
}

// contact.model: "linear" (PFC's linear) or "hertz" (PFC's hertz, Hertz-Mindlin).
kernel::ContactModelKind ParseModel(const Section& s) {
  const std::string model = s.String("model", "linear");
  if (model == "linear") return kernel::ContactModelKind::kLinear;
  if (model == "hertz") return kernel::ContactModelKind::kHertz;
  FailValue(s.KeyPath("model"), json(model), "must be \"linear\" or \"hertz\"");
}

void ParseContact(const Section& s, RunConfig* config) {
  kernel::TriaxialOptions& o = config->base;
  const kernel::TriaxialOptions d;
  kernel::LinearContactParams defaults = d.contact.linear;
  defaults.model = ParseModel(s);
  ParseLinear(s, defaults, &o.contact.linear);
  o.engine.local_damping = s.Number("local_damping", d.engine.local_damping);
  RequireInHalfOpenRange(s.KeyPath("local_damping"), o.engine.local_damping, 0.0, 1.0);

  o.contact.bond.tensile = s.Number("bond_tensile_N", d.contact.bond.tensile);
  RequireWithin(s.KeyPath("bond_tensile_N"), o.contact.bond.tensile, kBondStrengthRangeN);
  o.contact.bond.shear = s.Number("bond_shear_N", o.contact.bond.tensile);
  RequireWithin(s.KeyPath("bond_shear_N"), o.contact.bond.shear, kBondStrengthRangeN);
  // Strength 0 means "no bonds"; one strength 0 and the other not would be a bond that breaks at
  // the first touch in one mode, which no job means.
  if ((o.contact.bond.tensile > 0.0) != (o.contact.bond.shear > 0.0)) {
    Fail(s.KeyPath("bond_shear_N"), o.contact.bond.shear,
         std::string("must be ") + (o.contact.bond.tensile > 0.0 ? "> 0" : "0") + " when " +
             s.KeyPath("bond_tensile_N") + " = " + FormatValue(o.contact.bond.tensile) +
             " (both strengths 0 = no bonds)");
  }
  const double gap_mm = s.Number("bond_gap_mm", MetresToMillimetres(d.bond_gap));
  // Bonds join spheres closer than the gap: a gap beyond the largest sphere would bond spheres
  // with others between them, and the bonding search would list every pair of a large sample.
  const double radius_max_mm = MetresToMillimetres(o.sample.radius_max);
  if (!(gap_mm >= 0.0 && gap_mm <= radius_max_mm)) {
    Fail(s.KeyPath("bond_gap_mm"), gap_mm,
         "must be in [0, " + s.SiblingKeyPath("sample.radius_max_mm") + " = " +
             FormatValue(radius_max_mm) + "]");
  }
  o.bond_gap = MillimetresToMetres(gap_mm);
}

void ParseWalls(const Section& s, RunConfig* config) {
  // Defaults: the particles' stiffnesses (PFC's walls take the balls'), frictionless walls
  // (docs/paper_facts.md: "top and bottom ... friction 0"), free to roll, and no dashpots.
  kernel::LinearContactParams d = config->base.contact.linear;
  d.friction = 0.0;
  d.rolling_friction = 0.0;
  d.normal_damping_ratio = 0.0;
  d.shear_damping_ratio = 0.0;
  ParseLinear(s, d, &config->base.wall_contact);
}

void ParseConfining(const Section& s, RunConfig* config) {
  const std::string name = s.KeyPath("confining_kPa");
  const json* value = s.Find("confining_kPa");
  std::vector<double> kpa;
  std::vector<std::string> names;
  if (value == nullptr) {
    kpa.push_back(PascalsToKilopascals(kernel::TriaxialOptions().confining_stress));
    names.push_back(name);
  } else if (value->is_array()) {
    if (value->empty() || value->size() > kMaxRunsInAList) {
      FailValue(name, *value,
                "must be a number or a list of 1 to " + std::to_string(kMaxRunsInAList) +
                    " numbers (one run each)");
    }
    for (std::size_t i = 0; i < value->size(); ++i) {
      names.push_back(name + "[" + std::to_string(i) + "]");
      kpa.push_back(Section::NumberOf(names.back(), (*value)[i]));
    }
  } else {
    if (!value->is_number()) {
      FailValue(name, *value, "must be a number or a non-empty list of numbers");
    }
    names.push_back(name);
    kpa.push_back(Section::NumberOf(name, *value));
  }
  config->confining_stresses.clear();
  for (std::size_t i = 0; i < kpa.size(); ++i) {
    RequireWithin(names[i], kpa[i], kConfiningRangeKPa);
    for (std::size_t j = 0; j < i; ++j) {
      if (kpa[j] == kpa[i]) Fail(names[i], kpa[i], "repeats " + names[j]);
    }
    config->confining_stresses.push_back(KilopascalsToPascals(kpa[i]));
  }
  config->base.confining_stress = config->confining_stresses.front();
}

// The paper's snapshot strains (docs/paper_facts.md: velocity field and force chains at 0, 5, 10,
// 15 %).
const double kDefaultSnapshotStrainsPct[] = {0.0, 5.0, 10.0, 15.0};

// test.snapshot_strains_pct and test.field_formats (calibrate/output/fields_output.h).
void ParseSnapshots(const Section& s, double end_pct, RunConfig* config) {
  const std::string name = s.KeyPath("snapshot_strains_pct");
  const json* value = s.Find("snapshot_strains_pct");
  std::vector<double> pct;
  if (value == nullptr) {
    for (const double p : kDefaultSnapshotStrainsPct) {
      if (p <= end_pct) pct.push_back(p);
    }
  } else {
    if (!value->is_array() || value->size() > kMaxSnapshots) {
      FailValue(name, *value,
                "must be a list of at most " + std::to_string(kMaxSnapshots) +
                    " axial strains in % ([] = no snapshots)");
    }
    for (std::size_t i = 0; i < value->size(); ++i) {
      const std::string key = name + "[" + std::to_string(i) + "]";
      const double p = Section::NumberOf(key, (*value)[i]);
      if (!(p >= 0.0 && p <= end_pct)) {
        Fail(key, p,
             "must be in [0, " + s.KeyPath("axial_strain_end_pct") + " = " + FormatValue(end_pct) +
                 "]");
      }
      if (i > 0 && !(p > pct.back())) {
        Fail(key, p,
             "must be > " + name + "[" + std::to_string(i - 1) + "] = " + FormatValue(pct.back()) +
                 " (ascending, no repeats)");
      }
      pct.push_back(p);
    }
  }
  config->base.snapshot_strains.clear();
  for (const double p : pct) config->base.snapshot_strains.push_back(PercentToFraction(p));

  const std::string formats_name = s.KeyPath("field_formats");
  const json* formats = s.Find("field_formats");
  config->field_formats = FieldFormats();
  if (formats == nullptr) return;
  const std::string rule = "must be a non-empty list of \"csv\" and \"vtk\", each at most once";
  if (!formats->is_array() || formats->empty()) FailValue(formats_name, *formats, rule);
  config->field_formats.csv = config->field_formats.vtk = false;
  for (const json& format : *formats) {
    bool* flag = nullptr;
    if (format == "csv") flag = &config->field_formats.csv;
    if (format == "vtk") flag = &config->field_formats.vtk;
    if (flag == nullptr || *flag) FailValue(formats_name, *formats, rule);
    *flag = true;
  }
}

void ParseTest(const Section& s, RunConfig* config) {
  kernel::TriaxialOptions& o = config->base;
  const kernel::TriaxialOptions d;
  const std::string drainage =
      s.String("drainage", d.drainage == kernel::Drainage::kDrained ? "drained" : "undrained");
  if (drainage == "drained") {
    o.drainage = kernel::Drainage::kDrained;
  } else if (drainage == "undrained") {
    o.drainage = kernel::Drainage::kUndrained;
  } else {
    FailValue(s.KeyPath("drainage"), json(drainage), "must be \"drained\" or \"undrained\"");
  }
  ParseConfining(s, config);

  const double end_pct = s.Number("axial_strain_end_pct", FractionToPercent(d.axial_strain_end));
  // The kernel's range (TriaxialOptions::Validate); no triaxial standard goes past 30 %.
  RequireInRange(s.KeyPath("axial_strain_end_pct"), end_pct, 1e-4, 50.0);
  o.axial_strain_end = PercentToFraction(end_pct);

  // Quasi-static tests keep I <= ~1e-3 (docs/paper_facts.md, "Scale"); the kernel refuses I > 0.1,
  // where a sample flows rather than deforms quasi-statically.
  o.inertial_number = s.Number("inertial_number", d.inertial_number);
  RequireInRange(s.KeyPath("inertial_number"), o.inertial_number, 1e-7, 0.1);
  o.axial_strain_rate = 0.0;  // the kernel's "derive from inertial_number"
  const json* rate = s.Find("axial_strain_rate_per_s");
  if (rate != nullptr && !rate->is_null()) {
    if (!rate->is_number())
      FailValue(s.KeyPath("axial_strain_rate_per_s"), *rate,
                "must be a number > 0, or null to use inertial_number");
    o.axial_strain_rate = Section::NumberOf(s.KeyPath("axial_strain_rate_per_s"), *rate);
    RequireInOpenClosedRange(s.KeyPath("axial_strain_rate_per_s"), o.axial_strain_rate, 0.0,
                             kMaxAxialStrainRatePerS);
  }

  const double interval_pct = s.Number("output_interval_pct", FractionToPercent(d.output_interval));
  RequireInRange(s.KeyPath("output_interval_pct"), interval_pct, 1e-4, 10.0);
  RequireAtMost(s.KeyPath("output_interval_pct"), interval_pct, end_pct,
                ", " + s.KeyPath("axial_strain_end_pct"));
  o.output_interval = PercentToFraction(interval_pct);

  const double radius_mm =
      s.Number("measurement_radius_mm", MetresToMillimetres(d.measurement_radius));
  RequireWithin(s.KeyPath("measurement_radius_mm"), radius_mm, kLengthRangeMm);
  // The measurement sphere sits at the sample's centre and must stay inside it.
  const double half_side_mm =
      0.5 * std::min(MetresToMillimetres(o.sample.diameter), MetresToMillimetres(o.sample.height));
  RequireAtMost(s.KeyPath("measurement_radius_mm"), radius_mm, half_side_mm,
                ", half the smaller of " + s.SiblingKeyPath("sample.diameter_mm") + " and " +
                    s.SiblingKeyPath("sample.height_mm"));
  o.measurement_radius = MillimetresToMetres(radius_mm);

  const double ramp_pct = s.Number("start_ramp_pct", FractionToPercent(d.start_ramp_strain));
  RequireInRange(s.KeyPath("start_ramp_pct"), ramp_pct, 0.0, 5.0);
  o.start_ramp_strain = PercentToFraction(ramp_pct);

  ParseSnapshots(s, end_pct, config);
}

void ParseServo(const Section& s, RunConfig* config) {
  kernel::ServoOptions& o = config->base.servo;
  const kernel::ServoOptions d;
  o.gain = s.Number("gain", d.gain);
  RequireInRange(s.KeyPath("gain"), o.gain, 1e-6, 1.0);
  const double tolerance_pct = s.Number("tolerance_pct", FractionToPercent(d.relative_tolerance));
  RequireInRange(s.KeyPath("tolerance_pct"), tolerance_pct, 1e-4, 50.0);
  o.relative_tolerance = PercentToFraction(tolerance_pct);
  o.force_ratio_tolerance = s.Number("force_ratio_tolerance", d.force_ratio_tolerance);
  RequireInOpenClosedRange(s.KeyPath("force_ratio_tolerance"), o.force_ratio_tolerance, 0.0, 1.0);
  o.max_consolidation_steps =
      s.Integer("max_consolidation_steps", d.max_consolidation_steps, 1, 1000000000);
  o.max_speed_fraction = s.Number("max_speed_fraction", d.max_speed_fraction);
  RequireInRange(s.KeyPath("max_speed_fraction"), o.max_speed_fraction, 1e-6, 1.0);
  o.integral_fraction = s.Number("integral_fraction", d.integral_fraction);
  RequireInRange(s.KeyPath("integral_fraction"), o.integral_fraction, 0.0, 0.5);
}

// A linear law's time step must be below sqrt(m / kn) of the lightest sphere on its stiffest
// contact (a sphere or a wall): the kernel's critical step (1 / omega, rotation counted) never
// exceeds it, so a longer step is refused here with the job's key name rather than later by the
// kernel in SI names (engine.time_step = 1e308 s). A Hertz law's stiffness depends on the
// overlap; the kernel checks its step.
void RequireStableOnOneContact(const std::string& key, const RunConfig& config) {
  const kernel::TriaxialOptions& o = config.base;
  if (o.contact.linear.hertz() || !(o.engine.time_step > 0.0)) return;
  const double r = o.sample.radius_min;
  const double mass = o.sample.particle_density * 4.0 / 3.0 * kernel::kPi * r * r * r;
  const double kn = std::max(o.contact.linear.normal_stiffness, o.wall_contact.normal_stiffness);
  const double bound = std::sqrt(mass / kn);
  if (!(o.engine.time_step <= bound)) {
    Fail(key, o.engine.time_step,
         "must be <= " + FormatValue(bound) +
             " s, sqrt(m / kn) of the lightest sphere on its stiffest contact (0 = safety x "
             "critical step)");
  }
}

void ParseEngine(const Section& s, RunConfig* config) {
  kernel::EngineOptions& o = config->base.engine;
  const kernel::EngineOptions d;
  o.threads = static_cast<int>(s.Integer("threads", d.threads, 0, 1024));
  o.time_step_safety = s.Number("time_step_safety", d.time_step_safety);
  RequireInOpenClosedRange(s.KeyPath("time_step_safety"), o.time_step_safety, 0.0, 1.0);
  o.time_step = s.Number("time_step_s", d.time_step);
  RequireNonNegative(s.KeyPath("time_step_s"), o.time_step);
  RequireStableOnOneContact(s.KeyPath("time_step_s"), *config);
  double& fraction = config->base.time_step_limit_fraction;
  fraction = s.Number("time_step_limit_fraction", 0.0);
  // Above the stability check's margin the first check would refuse the step it sets.
  RequireInRange(s.KeyPath("time_step_limit_fraction"), fraction, 0.0, kernel::kStabilityMargin);
  if (fraction > 0.0 && o.time_step > 0.0) {
    throw ConfigError(s.KeyPath("time_step_limit_fraction") + " = " + FormatValue(fraction) +
                      " and " + s.KeyPath("time_step_s") + " = " + FormatValue(o.time_step) +
                      " both choose the time step: set one of them");
  }
  const double skin_mm = s.Number("skin_mm", MetresToMillimetres(d.skin));
  // A skin beyond the largest sphere lists its neighbours' neighbours: the lists grow as
  // (1 + skin / r)^3 (skin_mm 1e308 listed every pair and ran for ever) for no fewer rebuilds
  // worth having.
  const double radius_max_mm = MetresToMillimetres(config->base.sample.radius_max);
  if (!(skin_mm >= kLengthRangeMm.lo && skin_mm <= radius_max_mm)) {
    Fail(s.KeyPath("skin_mm"), skin_mm,
         "must be in [" + FormatValue(kLengthRangeMm.lo) + ", " +
             s.SiblingKeyPath("sample.radius_max_mm") + " = " + FormatValue(radius_max_mm) + "]");
  }
  o.skin = MillimetresToMetres(skin_mm);
  o.reorder_particles = s.Bool("reorder_particles", d.reorder_particles);
}

// The kernel's validators that exist, run on the converted options. The checks above are at
// least as strict, so a failure here is a bug in this file, reported as such.
void KernelBackstop(const RunConfig& config) {
  try {
    config.base.Validate();
    kernel::ContactModel walls;
    walls.linear = config.base.wall_contact;
    walls.Validate();
  } catch (const ConfigError& error) {
    throw ConfigError(std::string("the kernel rejects options the job file checks passed "
                                  "(a bug in calibrate/job/config.cpp): ") +
                      error.what());
  }
}

// --- Bounds on the size of a run, before anything is allocated. ------------------------------

// At most this many spheres in a prepared sample. The default sample (39.1 x 80 mm, radii 0.85 to
// 1.41 mm, porosity 0.40) holds about 9,000; 5 million is 550 times that, gigabytes of memory and
// weeks per run on this project's 2 cores, so a larger count is a typo (1e308 mm) rather than a
// study. The preparation draws the radii until the solid volume is reached, so without this bound
// such a sample would run the machine out of memory before any other check.
constexpr double kMaxSampleSpheres = 5e6;
// At most this many shearing steps. The bench steps about 2e7 particle-steps/s on 2 cores: 1e10
// steps of even a 1,000-sphere sample would take four months, so a rate that needs more (5e-324
// /s needs infinitely many) cannot be meant.
constexpr double kMaxShearSteps = 1e10;

// Refuses a prepared sample of more than kMaxSampleSpheres spheres, estimated as the solid volume
// (1 - porosity) pi/4 d^2 h over the mean sphere volume 4/3 pi E[r^3], with E[r^3] =
// (b^4 - a^4) / (4 (b - a)) for radii uniform in [a, b] (kernel::DrawSampleRadii draws them so).
// Refuses a shear rate that needs more than kMaxShearSteps steps at the largest time step the
// run could take: engine.time_step_s, else sqrt(m_min / kn), the critical step the safety factor
// (<= 1) scales down.
void CheckRunSize(const Section& top, const RunConfig& config) {
  const kernel::SampleOptions& sample = config.base.sample;
  const double a = sample.radius_min, b = sample.radius_max;
  const double mean_r3 = b > a ? (b * b * b * b - a * a * a * a) / (4.0 * (b - a)) : a * a * a;
  if (config.packing_source.file.empty()) {
    const double spheres = (1.0 - sample.porosity) * 0.25 * sample.diameter * sample.diameter *
                           sample.height / (4.0 / 3.0 * mean_r3);  // the pi's cancel
    if (!(spheres <= kMaxSampleSpheres)) {
      char count[32];  // an estimate: three digits say it
      std::snprintf(count, sizeof count, "%.3g", spheres);
      throw ConfigError(top.KeyPath("sample.diameter_mm") + " = " +
                        FormatValue(MetresToMillimetres(sample.diameter)) + ", " +
                        top.KeyPath("sample.height_mm") + " = " +
                        FormatValue(MetresToMillimetres(sample.height)) +
                        ": the sample would hold about " + count + " spheres of radius " +
                        FormatValue(MetresToMillimetres(a)) + " to " +
                        FormatValue(MetresToMillimetres(b)) + " mm at porosity " +
                        FormatValue(sample.porosity) + "; must be at most " +
                        FormatValue(kMaxSampleSpheres) + " (a smaller sample or larger spheres)");
    }
  }
  const kernel::TriaxialOptions& o = config.base;
  const double kn = o.contact.linear.normal_stiffness;
  const double m_min = sample.particle_density * 4.0 / 3.0 * kernel::kPi * a * a * a;
  const double dt = o.engine.time_step > 0.0 ? o.engine.time_step : std::sqrt(m_min / kn);
  double rate = o.axial_strain_rate;
  std::string key = top.KeyPath("test.axial_strain_rate_per_s");
  std::string value = FormatValue(rate);
  if (!(rate > 0.0)) {
    // The kernel's rate from the inertial number, I sqrt(p / rho) / d_mean, at the lowest
    // confining stress of the job.
    const double p =
        *std::min_element(config.confining_stresses.begin(), config.confining_stresses.end());
    rate = o.inertial_number * std::sqrt(p / sample.particle_density) / (a + b);
    key = top.KeyPath("test.inertial_number");
    char rate_text[32];
    std::snprintf(rate_text, sizeof rate_text, "%.3g", rate);
    value = FormatValue(o.inertial_number) + " (" + rate_text + " /s at " +
            FormatValue(PascalsToKilopascals(p)) + " kPa)";
  }
  const double steps = o.axial_strain_end / (rate * dt);
  if (!(steps <= kMaxShearSteps)) {
    char count[32];
    std::snprintf(count, sizeof count, "%.3g", steps);
    throw ConfigError(key + " = " + value + ": shearing to " +
                      FormatValue(FractionToPercent(o.axial_strain_end)) + " % would take about " +
                      count + " steps of at most " + FormatValue(dt) + " s; must be at most " +
                      FormatValue(kMaxShearSteps) + " (a faster rate)");
  }
}

// --- Reading a file with duplicate keys detected. ---------------------------------------------

json ParseJsonText(const std::string& text) {
  // One frame per open object or array: its keys so far and the key being read.
  struct Frame {
    bool is_object = false;
    std::set<std::string> keys;
    std::string key;
  };
  std::vector<Frame> frames;
  std::string duplicate;
  auto callback = [&](int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        frames.emplace_back();
        frames.back().is_object = event == json::parse_event_t::object_start;
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!frames.empty()) frames.pop_back();
        break;
      case json::parse_event_t::key: {
        Frame& frame = frames.back();
        frame.key = parsed.get<std::string>();
        if (!frame.keys.insert(frame.key).second && duplicate.empty()) {
          for (const Frame& f : frames) {
            if (!f.is_object) continue;
            duplicate += (duplicate.empty() ? "" : ".") + f.key;
          }
        }
        break;
      }
      default:
        break;
    }
    return true;
  };
  json document;
  try {
    document = json::parse(text, callback);
  } catch (const json::exception& error) {
    // parse_error, and out_of_range for a number beyond a double (1e999), which nlohmann reports
    // without a position: DescribeJsonError finds the line, column and key.
    throw ConfigError(DescribeJsonError(text, error));
  }
  if (!duplicate.empty()) {
    throw ConfigError("key '" + CutForMessage(duplicate) + "' appears twice in one object");
  }
  return document;
}

}  // namespace

json ParseJobText(const std::string& text) { return ParseJsonText(text); }

RunConfig ParseRunConfig(const json& document, const std::string& key_prefix) {
  const Section top(&document, key_prefix, kTopKeys);
  RunConfig config;
  // Order matters for defaults and cross-checks: walls default to the contact's stiffnesses; the
  // test's measurement sphere must fit the sample.
  ParseSample(top.Child("sample", kSampleKeys), &config);
  ParseContact(top.Child("contact", kContactKeys), &config);
  kernel::SampleOptions& sample = config.base.sample;
  if (sample.generation_friction < 0.0)
    sample.generation_friction = config.base.contact.linear.friction;
  ParseWalls(top.Child("walls", kWallKeys), &config);
  ParseTest(top.Child("test", kTestKeys), &config);
  ParseServo(top.Child("servo", kServoKeys), &config);
  ParseEngine(top.Child("engine", kEngineKeys), &config);
  CheckRunSize(top, config);
  KernelBackstop(config);
  return config;
}

RunConfig LoadRunConfig(const std::string& path) {
  const std::string text = ReadInputFile(path, "job file");
  try {
    RunConfig config = ParseRunConfig(ParseJsonText(text));
    LoadJobPacking(std::filesystem::path(path).parent_path().string(), &config);
    return config;
  } catch (const ConfigError& error) {
    throw ConfigError(path + ": " + error.what());
  }
}

void LoadJobPacking(const std::string& job_dir, RunConfig* config) {
  RunConfig::PackingSource& source = config->packing_source;
  if (source.file.empty()) return;
  const std::string key = "sample.packing_file = " + CutForMessage(json(source.file).dump()) + ": ";
  std::filesystem::path file(source.file);
  if (file.is_relative()) file = std::filesystem::path(job_dir.empty() ? "." : job_dir) / file;
  std::error_code error;
  const std::filesystem::path absolute = std::filesystem::absolute(file, error).lexically_normal();
  const std::string path = error ? file.string() : absolute.string();
  kernel::SampleOptions& sample = config->base.sample;
  kernel::PackingChecks checks;
  checks.radius_min = sample.radius_min;
  checks.radius_max = sample.radius_max;
  checks.overlap_limit = source.overlap_limit;
  kernel::PackingFileContents contents;
  kernel::Packing packing;
  try {
    CheckInputFile(path, "packing file", kMaxPackingFileBytes);
    packing = kernel::ReadPackingForTest(path, source.format, checks, source.placement,
                                         sample.particle_density, &contents);
  } catch (const ConfigError& read_error) {
    std::string message = read_error.what();
    if (message.find("radius bounds") != std::string::npos) {
      message += " (sample.radius_min_mm, sample.radius_max_mm)";
    }
    if (message.find("% of") != std::string::npos) message += " (sample.packing_max_overlap_pct)";
    throw ConfigError(key + message);
  }
  if (contents.density > 0.0) {
    if (source.density_given && contents.density != sample.particle_density) {
      throw ConfigError("sample.particle_density_kg_m3 = " + FormatValue(sample.particle_density) +
                        ": the packing file " + path + " gives " + FormatValue(contents.density) +
                        " (leave the key out to use the file's)");
    }
    sample.particle_density = contents.density;
    packing.particle_density = contents.density;
  }
  source.resolved_path = path;
  config->base.packing = std::make_shared<const kernel::Packing>(std::move(packing));
  config->base.porosity_from_packing = true;
}

json ResolvedJson(const RunConfig& config) {
  const kernel::TriaxialOptions& o = config.base;
  auto linear = [](const kernel::LinearContactParams& p) {
    return json{{"kn_N_per_m", p.normal_stiffness},
                {"kn_over_ks", StiffnessRatio(p.normal_stiffness, p.shear_stiffness)},
                {"friction", p.friction},
                {"normal_damping_ratio", p.normal_damping_ratio},
                {"shear_damping_ratio", p.shear_damping_ratio},
                {"rolling_friction", p.rolling_friction},
                {"rolling_stiffness_factor", p.rolling_stiffness_factor},
                {"shear_modulus_MPa", PascalsToMegapascals(p.shear_modulus)},
                {"poisson_ratio", p.poisson_ratio},
                {"normal_exponent", p.normal_exponent}};
  };
  json sample = {{"diameter_mm", MetresToMillimetres(o.sample.diameter)},
                 {"height_mm", MetresToMillimetres(o.sample.height)},
                 {"radius_min_mm", MetresToMillimetres(o.sample.radius_min)},
                 {"radius_max_mm", MetresToMillimetres(o.sample.radius_max)},
                 {"particle_density_kg_m3", o.sample.particle_density},
                 {"porosity", o.sample.porosity},
                 {"porosity_tolerance", o.sample.porosity_tolerance},
                 {"seed", o.sample.seed},
                 {"growth_steps", o.sample.growth_steps},
                 {"max_settle_steps", o.sample.max_settle_steps},
                 {"settle_force_ratio", o.sample.settle_force_ratio}};
  sample["method"] = kernel::PreparationMethodName(o.sample.method);
  sample["generation_friction"] =
      o.sample.auto_generation_friction ? json("auto") : json(o.sample.generation_friction);
  sample["max_generation_friction"] = o.sample.generation_friction_above_model
                                          ? json(o.sample.max_generation_friction)
                                          : json("model");
  sample["cloud_porosity"] = o.sample.cloud_porosity;
  sample["relax_steps"] = o.sample.relax_steps;
  const RunConfig::PackingSource& source = config.packing_source;
  if (!source.file.empty()) {
    sample["packing_file"] = source.resolved_path.empty() ? source.file : source.resolved_path;
    sample["packing_format"] = kernel::PackingFormatName(source.format);
    if (source.placement.walls_given) {
      const kernel::PackingWalls& w = source.placement.walls;
      sample["packing_walls"] = {{"lateral_radius_mm", MetresToMillimetres(w.lateral_radius)},
                                 {"bottom_z_mm", MetresToMillimetres(w.bottom_z)},
                                 {"top_z_mm", MetresToMillimetres(w.top_z)}};
    } else {
      sample["packing_walls"] = "extent";
    }
    sample["packing_recentre"] = source.placement.recentre;
    sample["packing_max_overlap_pct"] = FractionToPercent(source.overlap_limit);
  }

  json contact = linear(o.contact.linear);
  contact["model"] = o.contact.linear.hertz() ? "hertz" : "linear";
  contact["local_damping"] = o.engine.local_damping;
  contact["bond_tensile_N"] = o.contact.bond.tensile;
  contact["bond_shear_N"] = o.contact.bond.shear;
  contact["bond_gap_mm"] = MetresToMillimetres(o.bond_gap);

  json confining = json::array();
  for (const double stress : config.confining_stresses) {
    confining.push_back(PascalsToKilopascals(stress));
  }
  json test = {
      {"drainage", o.drainage == kernel::Drainage::kDrained ? "drained" : "undrained"},
      {"confining_kPa", confining},
      {"axial_strain_end_pct", FractionToPercent(o.axial_strain_end)},
      {"inertial_number", o.inertial_number},
      {"axial_strain_rate_per_s", o.axial_strain_rate > 0.0 ? json(o.axial_strain_rate) : json()},
      {"output_interval_pct", FractionToPercent(o.output_interval)},
      {"measurement_radius_mm", MetresToMillimetres(o.measurement_radius)},
      {"start_ramp_pct", FractionToPercent(o.start_ramp_strain)}};
  json snapshots = json::array();
  for (const double strain : o.snapshot_strains) snapshots.push_back(FractionToPercent(strain));
  test["snapshot_strains_pct"] = snapshots;
  json formats = json::array();
  if (config.field_formats.csv) formats.push_back("csv");
  if (config.field_formats.vtk) formats.push_back("vtk");
  test["field_formats"] = formats;

  json servo = {{"gain", o.servo.gain},
                {"tolerance_pct", FractionToPercent(o.servo.relative_tolerance)},
                {"force_ratio_tolerance", o.servo.force_ratio_tolerance},
                {"max_consolidation_steps", o.servo.max_consolidation_steps},
                {"max_speed_fraction", o.servo.max_speed_fraction},
                {"integral_fraction", o.servo.integral_fraction}};
  json engine = {{"threads", o.engine.threads},
                 {"time_step_safety", o.engine.time_step_safety},
                 {"time_step_s", o.engine.time_step},
                 {"time_step_limit_fraction", o.time_step_limit_fraction},
                 {"skin_mm", MetresToMillimetres(o.engine.skin)},
                 {"reorder_particles", o.engine.reorder_particles}};
  return json{{"sample", sample}, {"contact", contact}, {"walls", linear(o.wall_contact)},
              {"test", test},     {"servo", servo},     {"engine", engine}};
}

kernel::TriaxialOptions OptionsForConfining(const RunConfig& config, std::size_t index) {
  TRIAXCAL_CHECK(index < config.confining_stresses.size());
  kernel::TriaxialOptions options = config.base;
  options.confining_stress = config.confining_stresses[index];
  return options;
}

}  // namespace triaxcal::calibrate
