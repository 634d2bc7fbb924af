// Job files of `triaxcal run`: JSON with the unit in every key name, turned into the kernel's SI
// options. This is the only place where input units are converted (mm -> m, kPa -> Pa,
// % -> fraction; STYLE.md "Units are converted in one place").
//
// Schema (every key optional; the default is given after the key; units in the names):
//   "sample":  diameter_mm 39.1, height_mm 80, radius_min_mm 0.85, radius_max_mm 1.41,
//              particle_density_kg_m3 2700, porosity 0.40, seed 1,
//              generation_friction "auto" (the friction during growth that makes the
//              consolidated porosity the target, found by search; or a number >= 0),
//              growth_steps 4000, max_settle_steps 2000, settle_force_ratio 0.01
//   "contact": friction 0.5, kn_N_per_m 60000, kn_over_ks 1.33, local_damping 0.7,
//              normal_damping_ratio 0, shear_damping_ratio 0,
//              bond_tensile_N 0, bond_shear_N (= bond_tensile_N), bond_gap_mm 0
//              (bond strengths 0 = no bonds)
//   "walls":   kn_N_per_m (= contact.kn_N_per_m), kn_over_ks (= contact.kn_over_ks), friction 0,
//              normal_damping_ratio 0, shear_damping_ratio 0
//   "test":    drainage "drained" | "undrained", confining_kPa 100 (a number or a non-empty
//              list), axial_strain_end_pct 15, inertial_number 0.001,
//              axial_strain_rate_per_s null (a number > 0 overrides inertial_number),
//              output_interval_pct 0.1, measurement_radius_mm 17
//   "servo":   gain 0.5, tolerance_pct 0.5, force_ratio_tolerance 0.01,
//              max_consolidation_steps 200000, max_speed_fraction 0.1
//   "engine":  threads 0 (= all cores), time_step_safety 0.2, time_step_s 0 (= safety x critical),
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

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {

struct RunConfig {
  // Every option of one triaxial test, SI. base.confining_stress holds the first confining
  // stress; OptionsForConfining() sets each run's own.
  kernel::TriaxialOptions base;
  // Effective confining stresses, Pa, in the job file's order; non-empty, each > 0, no repeats.
  std::vector<double> confining_stresses;
};

// Parses a job document. Throws ConfigError for a non-object document or section, an unknown key
// at any level, a value of the wrong type or outside its range (messages as in the file comment).
RunConfig ParseRunConfig(const nlohmann::json& document);

// Reads and parses a job file. Also rejects invalid JSON and a key repeated within one object
// (nlohmann::json would silently keep the last). Error messages start with "<path>: ".
RunConfig LoadRunConfig(const std::string& path);

// The job with every default filled in, in the schema above: enough to repeat the run exactly.
// ParseRunConfig(ResolvedJson(c)) reproduces every field c was parsed into, bit for bit (each
// value is written as the shortest decimal that converts back to the same double).
nlohmann::json ResolvedJson(const RunConfig& config);

// The kernel options of run `index` (0-based into confining_stresses): base with that confining
// stress.
kernel::TriaxialOptions OptionsForConfining(const RunConfig& config, std::size_t index);

}  // namespace triaxcal::calibrate
