// Job files of `triaxcal run`: JSON with the unit in every key name, turned into the kernel's SI
// options. This is the only place where input units are converted (mm -> m, kPa -> Pa,
// % -> fraction): units are converted in one place on each side, here and in run_outputs.
//
// Schema (every key optional; the default is given after the key; units in the names):
//   "sample":  diameter_mm 39.1, height_mm 80, radius_min_mm 0.85, radius_max_mm 1.41,
//              particle_density_kg_m3 2700, porosity 0.40, porosity_tolerance 0.0005,
//              seed 1,
//              generation_friction "auto" (the friction during growth that makes the
//              consolidated porosity the target, found by search; or a number >= 0),
//              growth_steps 12000, max_settle_steps 2000, settle_force_ratio 0.01,
//              packing_file null (a path, relative to the job file's directory: shear the
//              packing in that file instead of preparing one; `triaxcal run` jobs only),
//              packing_format (required with packing_file: "liggghts_data", "csv",
//              "yade_text" or "triaxcal"; kernel/state/packing_formats.h),
//              packing_walls "extent" (the walls at the spheres' extent, or the file's own for
//              "triaxcal"; or {"lateral_radius_mm", "bottom_z_mm", "top_z_mm"} in the file's
//              coordinates), packing_recentre false (true: centre the spheres' x-y extent on
//              the axis first), packing_max_overlap_pct 5 (the largest overlap of two spheres,
//              or of a sphere and a wall, in % of the smaller radius; a consolidated packing at
//              100 kPa overlaps by ~1 %, a small sample's wall contacts by up to ~5 %)
//              With a packing file the spheres are shifted in z so that the bottom platen lies at
//              z = 0; radii must lie within radius_min_mm ... radius_max_mm (+/- 0.1 %), and no
//              overlap may exceed packing_max_overlap_pct;
//              the density is the file's where it has one (particle_density_kg_m3, if given,
//              must equal it); porosity, porosity_tolerance, generation_friction, growth_steps,
//              diameter_mm and height_mm do not shape the sample (diameter_mm and height_mm
//              still bound measurement_radius_mm), and the porosity is the file's.
//   "contact": friction 0.5, kn_N_per_m 60000, kn_over_ks 1.33, local_damping 0.7,
//              normal_damping_ratio 0, shear_damping_ratio 0,
//              rolling_friction 0 (mu_r: PFC's rrlinear rolling resistance, 0 = none),
//              rolling_stiffness_factor 1 (k_r = factor ks R^2),
//              bond_tensile_N 0, bond_shear_N (= bond_tensile_N), bond_gap_mm 0
//              (bond strengths 0 = no bonds)
//   "walls":   kn_N_per_m (= contact.kn_N_per_m), kn_over_ks (= contact.kn_over_ks), friction 0,
//              normal_damping_ratio 0, shear_damping_ratio 0, rolling_friction 0,
//              rolling_stiffness_factor (= contact.rolling_stiffness_factor)
//   "test":    drainage "drained" | "undrained", confining_kPa 100 (a number or a non-empty
//              list), axial_strain_end_pct 15, inertial_number 0.000125,
//              axial_strain_rate_per_s null (a number > 0 overrides inertial_number),
//              output_interval_pct 0.1, measurement_radius_mm 17,
//              start_ramp_pct 0.2 (platens accelerate over the time this strain takes),
//              snapshot_strains_pct [0, 5, 10, 15] (field snapshots,
//              calibrate/output/fields_output.h; ascending, each in [0, axial_strain_end_pct];
//              default: those of 0, 5, 10, 15 up to axial_strain_end_pct; [] = none), field_formats
//              ["csv", "vtk"]
//   "servo":   gain 0.5, tolerance_pct 0.5, force_ratio_tolerance 0.01,
//              max_consolidation_steps 200000, max_speed_fraction 0.1,
//              integral_fraction 0.02 (integral action of the wall servos)
//   "engine":  threads 0 (= all cores), time_step_safety 0.32, time_step_s 0 (= safety x critical),
//              skin_mm 0.15, reorder_particles true
// Defaults without a unit conversion are read from the kernel's options structs, so the two can
// not drift apart; experiments/README.md documents the schema for users.
//
// Validation: every key is checked here, with the job file's key names, before the kernel sees a
// value. Errors are ConfigError (exit code 2) and name the key, the value and the allowed range:
//   "unknown key 'contact.knn' (allowed: friction, kn_N_per_m, ...)"
//   "sample.seed = \"abc\": must be an integer"
//   "sample.porosity = 0.95: must be in [0.2, 0.9]"
//   "test.confining_kPa[1] = -5: must be > 0"
// The kernel's own Validate() methods run afterwards as a backstop; this layer is at least as
// strict, so their (SI-named) messages are not expected to reach users.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "calibrate/io/input_file.h"
#include "calibrate/job/field_formats.h"
#include "kernel/core/error.h"
#include "kernel/protocol/triaxial_test.h"
#include "kernel/state/packing_formats.h"

namespace triaxcal::calibrate {

// The consolidated-porosity tolerance of every job written before `sample.porosity_tolerance`
// existed. Fingerprints and packing names leave the key out at this value, so those jobs'
// journals and packing caches stay valid.
inline constexpr double kPorosityToleranceOfOlderJobs = 0.003;

// The physical and practical range of each kind of job value, in the unit of its key name, with
// the kernel's SI value derived from it. Each range is far wider than any triaxial test of a
// granular material, and narrow enough that everything derived from a value in SI (masses,
// stiffnesses, forces, stresses, time steps) stays a finite double with room to spare: unbounded,
// confining_kPa 1e308 ran "at inf kPa", kn_N_per_m 1e300 or kn_over_ks 1e308 ran for ever and
// confining_kPa 1e30 ended in std::bad_alloc. Calibration parameters (parameter_space.cpp) and
// sweep points take the same ranges, so no candidate or point can leave them.
struct ValueRange {
  double lo;
  double hi;
};
// Sphere radii, sample sides, measurement radius, packing walls: 1 um (silt) to 10 m.
inline constexpr ValueRange kLengthRangeMm = {1e-3, 1e4};
// Solids are 1e3-2.2e4 kg/m^3; quasi-static DEM scales the density up by as much as 1e6 to
// lengthen the time step (the inertial number's rate falls as the step grows: the step count
// stays), so 1e10; below 1 kg/m^3 no solid exists.
inline constexpr ValueRange kParticleDensityRangeKgM3 = {1.0, 1e10};
// Contact normal stiffness: a 1 mm sphere at 1 kPa overlaps by its diameter at kn = 1 N/m;
// 1e12 N/m is five times that of steel spheres of 1 m (E d = 2e11 N/m).
inline constexpr ValueRange kNormalStiffnessRangeNPerM = {1.0, 1e12};
// kn / ks: elastic spheres have 1-1.5 (Mindlin), DEM jobs use 1-4; 100 either way only guards
// against a slip of the decimal point.
inline constexpr ValueRange kStiffnessRatioRange = {1e-2, 1e2};
// Sliding and rolling friction coefficients: no granular material exceeds ~2 (the range
// calibrations have taken since they existed).
inline constexpr ValueRange kFrictionRange = {0.0, 10.0};
// k_r = factor ks R^2: PFC's rrlinear uses 1 (the default here); 1e3 either way is beyond use.
inline constexpr ValueRange kRollingStiffnessFactorRange = {1e-3, 1e3};
// Bond strengths: the paper's strongest bond is 5 kN; 1e12 N keeps any sum of them finite.
inline constexpr ValueRange kBondStrengthRangeN = {0.0, 1e12};
// Hertz-Mindlin's G of the grains: gels ~1 kPa (1e-3 MPa) to diamond ~5e5 MPa.
inline constexpr ValueRange kShearModulusRangeMPa = {1e-3, 1e6};
// The power-law contact's exponent alpha, Fn ~ delta^alpha (kernel/contact/normal_models.h):
// Hertz is 3/2, Goddard's conical asperities 2.
inline constexpr ValueRange kNormalExponentRange = {kernel::kMinNormalExponent,
                                                    kernel::kMaxNormalExponent};
// Effective confining stress: 1 Pa to 1 GPa, beyond the 0.1 GPa of the stiffest soil cells
// and where grains crush (a spherical DEM grain does not).
inline constexpr ValueRange kConfiningRangeKPa = {1e-3, 1e6};
// An axial strain rate faster than 1e4 /s is an impact, not a triaxial test; the slow end is set by
// the shearing step count (kMaxShearSteps in config.cpp).
inline constexpr double kMaxAxialStrainRatePerS = 1e4;
// Lists of which every entry costs a run (confining stresses, conditions of a calibration) or
// a file (snapshot strains) hold at most this many: more is a generated list gone wrong, and
// their checks for repeats compare every pair.
inline constexpr std::size_t kMaxRunsInAList = 100;
inline constexpr std::size_t kMaxSnapshots = 1000;
// A name that names an output folder or file (a batch job, a calibration condition, a density):
// at most 100 characters, so "<name>.status.json.tmp" and its folder's files stay far below the
// file systems' 255-byte name limit.
inline constexpr std::size_t kMaxNameLength = 100;

// Throws ConfigError "<key> = <value>: must be in [lo, hi]" outside `range`.
inline void RequireWithin(const std::string& key, double value, ValueRange range) {
  RequireInRange(key, value, range.lo, range.hi);
}

struct RunConfig {
  // Every option of one triaxial test, SI. base.confining_stress holds the first confining
  // stress; OptionsForConfining() sets each run's own.
  kernel::TriaxialOptions base;
  // Effective confining stresses, Pa, in the job file's order; non-empty, each > 0, no repeats.
  std::vector<double> confining_stresses;
  // How field snapshots (at base.snapshot_strains) are written; the command installs the
  // writer (calibrate/output/fields_output.h) as base.on_snapshot.
  FieldFormats field_formats;
  // sample.packing_file and its keys; `file` empty: the sample is prepared.
  struct PackingSource {
    std::string file;           // as written in the job
    std::string resolved_path;  // the file LoadJobPacking read (absolute); "" until then
    kernel::PackingFormat format = kernel::PackingFormat::kCsv;
    kernel::PackingPlacement placement;  // walls in m
    bool density_given = false;          // the job sets sample.particle_density_kg_m3
    // Largest pair or sphere-wall overlap, fraction of the smaller radius (PackingChecks).
    double overlap_limit = kernel::PackingChecks().overlap_limit;
  } packing_source;
};

// The job files' moduli, MPa, and the kernel's, Pa. PascalsToMegapascals gives the shortest
// decimal that converts back exactly, as the resolved job writes it.
double MegapascalsToPascals(double mpa);
double PascalsToMegapascals(double pa);

// Parses a job document. Throws ConfigError for a non-object document or section, an unknown key
// at any level, a value of the wrong type or outside its range (messages as in the file comment).
// `key_prefix` is prepended to every key path in the messages: a calibration job holds these
// sections under "simulation" and reports "simulation.sample.porosity = 0.95: ...". Such nested
// jobs (a non-empty prefix: calibrations, sweeps) prepare their own packings, so they refuse
// sample.packing_file.
RunConfig ParseRunConfig(const nlohmann::json& document, const std::string& key_prefix = "");

// Parses the text of a job file, rejecting invalid JSON and a key repeated within one object
// (nlohmann::json would silently keep the last): ConfigError "key 'a.b' appears twice ...".
nlohmann::json ParseJobText(const std::string& text);

// One JSON object of a job file with its dotted key path, for every command's job parser (run,
// calibrate, ...): unknown keys are rejected on construction, and each reader names the key
// path, the value and the rule in its ConfigError.
class ConfigSection {
 public:
  // `object` may be null (section absent: every key takes its default). Rejects unknown keys.
  ConfigSection(const nlohmann::json* object, std::string path, std::vector<std::string> allowed)
      : object_(object), path_(std::move(path)) {
    if (object_ == nullptr) return;
    if (!object_->is_object()) {
      if (path_.empty())
        throw ConfigError("the job must be a JSON object, not " + CutForMessage(object_->dump()));
      FailValue(path_, *object_, "must be an object");
    }
    for (const auto& item : object_->items()) {
      if (std::find(allowed.begin(), allowed.end(), item.key()) == allowed.end()) {
        throw ConfigError("unknown key '" + CutForMessage(KeyPath(item.key())) +
                          "' (allowed: " + Join(allowed) + ")");
      }
    }
  }

  std::string KeyPath(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  // The key path of `key` in the parent of this section: in "simulation.test",
  // SiblingKeyPath("sample.diameter_mm") is "simulation.sample.diameter_mm".
  std::string SiblingKeyPath(const std::string& key) const {
    const std::size_t dot = path_.find_last_of('.');
    return dot == std::string::npos ? key : path_.substr(0, dot) + "." + key;
  }
  const std::string& path() const { return path_; }

  // The value of `key`, or null when absent.
  const nlohmann::json* Find(const std::string& key) const {
    if (object_ == nullptr) return nullptr;
    const auto it = object_->find(key);
    return it == object_->end() ? nullptr : &*it;
  }
  bool Has(const std::string& key) const { return Find(key) != nullptr; }

  ConfigSection Child(const std::string& key, std::vector<std::string> allowed) const {
    return ConfigSection(Find(key), KeyPath(key), std::move(allowed));
  }

  double Number(const std::string& key, double default_value) const {
    const nlohmann::json* value = Find(key);
    return value == nullptr ? default_value : NumberOf(KeyPath(key), *value);
  }

  // An integer in [lo, hi]; 2e5 (a float with an integral value) is accepted as 200000.
  long Integer(const std::string& key, long default_value, long lo, long hi) const {
    const nlohmann::json* value = Find(key);
    if (value == nullptr) return default_value;
    const std::string name = KeyPath(key);
    const std::string range =
        "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (value->is_number_unsigned()) {
      const auto v = value->get<std::uint64_t>();
      if (v > static_cast<std::uint64_t>(hi) || static_cast<long>(v) < lo) {
        FailValue(name, *value, range);
      }
      return static_cast<long>(v);
    }
    if (value->is_number_integer()) {
      const auto v = value->get<std::int64_t>();
      if (v < lo || v > hi) FailValue(name, *value, range);
      return static_cast<long>(v);
    }
    const double v = IntegralFloat(name, *value);
    if (v < static_cast<double>(lo) || v > static_cast<double>(hi)) FailValue(name, *value, range);
    return static_cast<long>(v);
  }

  // A non-negative integer that fits 64 bits.
  std::uint64_t Unsigned(const std::string& key, std::uint64_t default_value) const {
    const nlohmann::json* value = Find(key);
    return value == nullptr ? default_value : UnsignedOf(KeyPath(key), *value);
  }

  // The same for a value found elsewhere (a list item), `name` its key path; 7.0 reads as 7.
  static std::uint64_t UnsignedOf(const std::string& name, const nlohmann::json& value) {
    if (value.is_number_unsigned()) return value.get<std::uint64_t>();
    if (value.is_number_integer()) {  // signed storage (a value set from C++, not parsed)
      const auto v = value.get<std::int64_t>();
      if (v < 0) FailValue(name, value, "must be an integer >= 0");
      return static_cast<std::uint64_t>(v);
    }
    const double v = IntegralFloat(name, value, "must be an integer >= 0");
    if (v < 0.0) FailValue(name, value, "must be an integer >= 0");
    return static_cast<std::uint64_t>(v);
  }

  bool Bool(const std::string& key, bool default_value) const {
    const nlohmann::json* value = Find(key);
    if (value == nullptr) return default_value;
    if (!value->is_boolean()) FailValue(KeyPath(key), *value, "must be true or false");
    return value->get<bool>();
  }

  std::string String(const std::string& key, const std::string& default_value) const {
    const nlohmann::json* value = Find(key);
    if (value == nullptr) return default_value;
    if (!value->is_string()) FailValue(KeyPath(key), *value, "must be a string");
    return value->get<std::string>();
  }

  static double NumberOf(const std::string& name, const nlohmann::json& value) {
    if (!value.is_number()) FailValue(name, value, "must be a number");
    const double v = value.get<double>();
    if (!std::isfinite(v)) FailValue(name, value, "must be a finite number");
    // A subnormal number (5e-324) is no measured or chosen value: it has lost its precision,
    // and a unit conversion or a product with it rounds to 0 (a tiny length became 0 m).
    if (v != 0.0 && std::fabs(v) < std::numeric_limits<double>::min()) {
      FailValue(name, value, "must be 0 or of magnitude at least 2.2e-308 (not subnormal)");
    }
    return v;
  }

  // Throws ConfigError "<name> = <value as JSON>: <rule>", the value cut as by CutForMessage (a
  // 5 MB string would otherwise be echoed whole).
  [[noreturn]] static void FailValue(const std::string& name, const nlohmann::json& value,
                                     const std::string& rule) {
    throw ConfigError(name + " = " + CutForMessage(value.dump()) + ": " + rule);
  }

  static std::string Join(const std::vector<std::string>& names) {
    std::string out;
    for (const std::string& name : names) out += (out.empty() ? "" : ", ") + name;
    return out;
  }

 private:
  // Largest integer a double holds exactly; an integer written as 2e5 is accepted up to here.
  static constexpr double kLargestExactInteger = 9007199254740992.0;  // 2^53

  // A float holding an integer (2e5), else the error `rule`.
  static double IntegralFloat(const std::string& name, const nlohmann::json& value,
                              const std::string& rule = "must be an integer") {
    if (!value.is_number_float()) FailValue(name, value, rule);
    const double v = value.get<double>();
    if (!(std::fabs(v) <= kLargestExactInteger) || v != std::floor(v)) FailValue(name, value, rule);
    return v;
  }

  const nlohmann::json* object_;
  std::string path_;
};

// Reads the job's sample.packing_file (relative to `job_dir`, the job file's directory), checks
// it against the job (kernel::ReadPackingForTest) and installs it as config->base.packing, with
// the file's density where it has one. Nothing to do without a packing file. Throws ConfigError
// "sample.packing_file = \"<file>\": <path> line <n>: <problem>".
void LoadJobPacking(const std::string& job_dir, RunConfig* config);

// Reads and parses a job file, and its packing file (LoadJobPacking). Also rejects invalid JSON and
// a key repeated within one object (nlohmann::json would silently keep the last). Error messages
// start with "<path>: ".
RunConfig LoadRunConfig(const std::string& path);

// The job with every default filled in, in the schema above: enough to repeat the run exactly.
// ParseRunConfig(ResolvedJson(c)) reproduces every field c was parsed into, bit for bit (each
// value is written as the shortest decimal that converts back to the same double).
nlohmann::json ResolvedJson(const RunConfig& config);

// Removes from a resolved "sample" section the keys that jobs written before them lacked, where
// they hold the value those jobs used (today: porosity_tolerance at
// kPorosityToleranceOfOlderJobs, max_generation_friction at "model"), so fingerprints and packing
// names made from it stay valid.
inline void EraseKeysOlderJobsLacked(const kernel::SampleOptions& sample,
                                     nlohmann::json* resolved_sample) {
  if (sample.porosity_tolerance == kPorosityToleranceOfOlderJobs) {
    resolved_sample->erase("porosity_tolerance");
  }
  if (!sample.generation_friction_above_model) resolved_sample->erase("max_generation_friction");
}

// The same for a resolved "contact" or "walls" section: normal_exponent where it is Hertz's.
inline void EraseLawKeysOlderJobsLacked(nlohmann::json* resolved_law) {
  if (resolved_law->value("normal_exponent", kernel::kHertzExponent) == kernel::kHertzExponent) {
    resolved_law->erase("normal_exponent");
  }
}

// The kernel options of run `index` (0-based into confining_stresses): base with that confining
// stress.
kernel::TriaxialOptions OptionsForConfining(const RunConfig& config, std::size_t index);

}  // namespace triaxcal::calibrate
