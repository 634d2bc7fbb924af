// Tests of calibrate/config: defaults, the schema's example in SI, every kind of bad input rejected
// with the job file's key names, and the resolved job reproducing the parsed options exactly.
#include "calibrate/job/config.h"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

using nlohmann::json;

const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;

// A complete job as a user writes it, every section present, verbatim.
const char* const kIssueExample = R"({
  "sample":  { "diameter_mm": 39.1, "height_mm": 80, "radius_min_mm": 0.85, "radius_max_mm": 1.41,
               "particle_density_kg_m3": 2700, "porosity": 0.40, "seed": 1 },
  "contact": { "friction": 0.5, "kn_N_per_m": 60000, "kn_over_ks": 1.33, "local_damping": 0.7,
               "bond_tensile_N": 0, "bond_shear_N": 0, "bond_gap_mm": 0 },
  "test":    { "drainage": "drained", "confining_kPa": [100, 200, 300],
               "axial_strain_end_pct": 15, "inertial_number": 0.001 } })";

// A job that sets every key to a value other than its default, with decimals that do not convert
// exactly (39.7 mm, 0.123 %), so the round trip is tested where rounding could bite.
const char* const kEveryKey = R"({
  "sample":  { "diameter_mm": 39.7, "height_mm": 81.3, "radius_min_mm": 0.81, "radius_max_mm": 1.37,
               "particle_density_kg_m3": 2650.5, "porosity": 0.417, "porosity_tolerance": 0.00123, "seed": 12345678901,
               "generation_friction": 0.17, "growth_steps": 3000, "max_settle_steps": 15000,
               "settle_force_ratio": 0.02 },
  "contact": { "friction": 0.45, "kn_N_per_m": 61234.5, "kn_over_ks": 1.37, "local_damping": 0.65,
               "normal_damping_ratio": 0.05, "shear_damping_ratio": 0.03,
               "rolling_friction": 0.17, "rolling_stiffness_factor": 0.83,
               "model": "hertz", "shear_modulus_MPa": 123.4, "poisson_ratio": 0.27,
               "normal_exponent": 2.25, "bond_tensile_N": 0.7, "bond_shear_N": 0.35, "bond_gap_mm": 0.013 },
  "walls":   { "kn_N_per_m": 120000.3, "kn_over_ks": 1.9, "friction": 0.1,
               "normal_damping_ratio": 0.01, "shear_damping_ratio": 0.02,
               "rolling_friction": 0.07, "rolling_stiffness_factor": 1.3,
               "shear_modulus_MPa": 2345.6, "poisson_ratio": 0.21, "normal_exponent": 1.75 },
  "test":    { "drainage": "undrained", "confining_kPa": [100.3, 12.7, 333.3],
               "axial_strain_end_pct": 12.3, "inertial_number": 0.00037,
               "axial_strain_rate_per_s": 0.0123, "output_interval_pct": 0.123,
               "measurement_radius_mm": 15.3 },
  "servo":   { "gain": 0.37, "tolerance_pct": 0.37, "force_ratio_tolerance": 0.013,
               "max_consolidation_steps": 123456, "max_speed_fraction": 0.07 },
  "engine":  { "threads": 3, "time_step_safety": 0.17, "time_step_s": 1.3e-7, "skin_mm": 0.13,
               "reorder_particles": false } })";

// The message ParseRunConfig throws for `text`, or "" if it parses.
std::string ErrorOf(const std::string& text) {
  try {
    ParseRunConfig(json::parse(text));
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

void CheckSameLinear(const kernel::LinearContactParams& a, const kernel::LinearContactParams& b) {
  CHECK(a.normal_stiffness == b.normal_stiffness);
  CHECK(a.shear_stiffness == b.shear_stiffness);
  CHECK(a.friction == b.friction);
  CHECK(a.normal_damping_ratio == b.normal_damping_ratio);
  CHECK(a.shear_damping_ratio == b.shear_damping_ratio);
  CHECK(a.rolling_friction == b.rolling_friction);
  CHECK(a.rolling_stiffness_factor == b.rolling_stiffness_factor);
  CHECK(a.model == b.model);
  CHECK(a.shear_modulus == b.shear_modulus);
  CHECK(a.poisson_ratio == b.poisson_ratio);
  CHECK(a.normal_exponent == b.normal_exponent);
}

// Every field ParseRunConfig sets, compared bit for bit (== on doubles on purpose).
void CheckSameConfig(const RunConfig& a, const RunConfig& b) {
  const kernel::TriaxialOptions &x = a.base, &y = b.base;
  CHECK(x.sample.diameter == y.sample.diameter);
  CHECK(x.sample.height == y.sample.height);
  CHECK(x.sample.radius_min == y.sample.radius_min);
  CHECK(x.sample.radius_max == y.sample.radius_max);
  CHECK(x.sample.particle_density == y.sample.particle_density);
  CHECK(x.sample.porosity == y.sample.porosity);
  CHECK(x.sample.porosity_tolerance == y.sample.porosity_tolerance);
  CHECK(x.sample.seed == y.sample.seed);
  CHECK(x.sample.generation_friction == y.sample.generation_friction);
  CHECK(x.sample.growth_steps == y.sample.growth_steps);
  CHECK(x.sample.max_settle_steps == y.sample.max_settle_steps);
  CHECK(x.sample.settle_force_ratio == y.sample.settle_force_ratio);
  CHECK(x.sample.auto_generation_friction == y.sample.auto_generation_friction);
  CheckSameLinear(x.contact.linear, y.contact.linear);
  CHECK(x.contact.bond.tensile == y.contact.bond.tensile);
  CHECK(x.contact.bond.shear == y.contact.bond.shear);
  CHECK(x.bond_gap == y.bond_gap);
  CheckSameLinear(x.wall_contact, y.wall_contact);
  CHECK(x.drainage == y.drainage);
  CHECK(x.confining_stress == y.confining_stress);
  CHECK(a.confining_stresses == b.confining_stresses);
  CHECK(x.axial_strain_end == y.axial_strain_end);
  CHECK(x.inertial_number == y.inertial_number);
  CHECK(x.axial_strain_rate == y.axial_strain_rate);
  CHECK(x.output_interval == y.output_interval);
  CHECK(x.measurement_radius == y.measurement_radius);
  CHECK(x.start_ramp_strain == y.start_ramp_strain);
  CHECK(x.servo.gain == y.servo.gain);
  CHECK(x.servo.relative_tolerance == y.servo.relative_tolerance);
  CHECK(x.servo.force_ratio_tolerance == y.servo.force_ratio_tolerance);
  CHECK(x.servo.max_consolidation_steps == y.servo.max_consolidation_steps);
  CHECK(x.servo.max_speed_fraction == y.servo.max_speed_fraction);
  CHECK(x.servo.integral_fraction == y.servo.integral_fraction);
  CHECK(x.engine.threads == y.engine.threads);
  CHECK(x.engine.time_step_safety == y.engine.time_step_safety);
  CHECK(x.engine.time_step == y.engine.time_step);
  CHECK(x.engine.skin == y.engine.skin);
  CHECK(x.engine.local_damping == y.engine.local_damping);
  CHECK(x.engine.reorder_particles == y.engine.reorder_particles);
  CHECK(x.time_step_limit_fraction == y.time_step_limit_fraction);
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("triaxcal_config_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

}  // namespace

TEST_CASE("an empty job parses to the kernel's defaults, which validate", "[calibrate][config]") {
  const RunConfig config = ParseRunConfig(json::object());
  RunConfig expected;
  expected.confining_stresses = {expected.base.confining_stress};
  CheckSameConfig(config, expected);  // exact: the defaults come from the kernel's structs
  CHECK_NOTHROW(config.base.Validate());
  CHECK(config.confining_stresses == std::vector<double>{100e3});
}

TEST_CASE("the schema's example parses to the right SI values", "[calibrate][config]") {
  const RunConfig c = ParseRunConfig(json::parse(kIssueExample));
  const kernel::TriaxialOptions& o = c.base;
  // Each value is one conversion of a short decimal; 1e-15 relative allows its rounding.
  constexpr double kConversionTolerance = 1e-15;
  CHECK(o.sample.diameter == Approx(0.0391).epsilon(kConversionTolerance));
  CHECK(o.sample.height == Approx(0.080).epsilon(kConversionTolerance));
  CHECK(o.sample.radius_min == Approx(0.85e-3).epsilon(kConversionTolerance));
  CHECK(o.sample.radius_max == Approx(1.41e-3).epsilon(kConversionTolerance));
  CHECK(o.sample.particle_density == 2700.0);
  CHECK(o.sample.porosity == 0.40);
  CHECK(o.sample.seed == 1u);
  CHECK(o.contact.linear.friction == 0.5);
  CHECK(o.contact.linear.normal_stiffness == 60000.0);
  CHECK(o.contact.linear.shear_stiffness == 60000.0 / 1.33);
  CHECK(o.engine.local_damping == 0.7);
  CHECK(o.contact.bond.tensile == 0.0);
  CHECK(o.contact.bond.shear == 0.0);
  CHECK(o.bond_gap == 0.0);
  CHECK(o.drainage == kernel::Drainage::kDrained);
  CHECK(c.confining_stresses == std::vector<double>{100e3, 200e3, 300e3});
  CHECK(o.confining_stress == 100e3);
  CHECK(o.axial_strain_end == Approx(0.15).epsilon(kConversionTolerance));
  CHECK(o.inertial_number == 0.001);
  CHECK(o.axial_strain_rate == 0.0);  // derived from the inertial number
  // Walls take the particles' stiffnesses and are frictionless unless told otherwise.
  CHECK(o.wall_contact.normal_stiffness == 60000.0);
  CHECK(o.wall_contact.shear_stiffness == o.contact.linear.shear_stiffness);
  CHECK(o.wall_contact.friction == 0.0);
  CHECK(o.output_interval == Approx(0.001).epsilon(kConversionTolerance));
  CHECK(o.measurement_radius == Approx(0.017).epsilon(kConversionTolerance));
  CHECK(o.servo.relative_tolerance == Approx(0.005).epsilon(kConversionTolerance));
  CHECK_NOTHROW(OptionsForConfining(c, 2).Validate());
  CHECK(OptionsForConfining(c, 2).confining_stress == 300e3);
}

TEST_CASE("optional keys: single confining number, explicit rate, bond shear default",
          "[calibrate][config]") {
  const RunConfig c = ParseRunConfig(json::parse(R"({
      "contact": {"bond_tensile_N": 5000},
      "walls": {"kn_N_per_m": 1e5},
      "test": {"confining_kPa": 250, "axial_strain_rate_per_s": 0.01},
      "servo": {"max_consolidation_steps": 2e5}})"));
  CHECK(c.confining_stresses == std::vector<double>{250e3});
  CHECK(c.base.axial_strain_rate == 0.01);
  CHECK(c.base.contact.bond.tensile == 5000.0);
  CHECK(c.base.contact.bond.shear == 5000.0);  // absent = equal to the tensile strength
  CHECK(c.base.wall_contact.normal_stiffness == 1e5);
  CHECK(c.base.wall_contact.shear_stiffness == 1e5 / 1.33);  // the contact's kn/ks
  CHECK(c.base.servo.max_consolidation_steps == 200000);     // 2e5 is an integer
  CHECK(ParseRunConfig(json::parse(R"({"test": {"axial_strain_rate_per_s": null}})"))
            .base.axial_strain_rate == 0.0);
}

TEST_CASE("generation_friction takes a number or \"auto\"", "[calibrate][config]") {
  const RunConfig number =
      ParseRunConfig(json::parse(R"({"sample": {"generation_friction": 0.1}})"));
  CHECK(number.base.sample.generation_friction == 0.1);
  CHECK_FALSE(number.base.sample.auto_generation_friction);
  const RunConfig automatic =
      ParseRunConfig(json::parse(R"({"sample": {"generation_friction": "auto"}})"));
  CHECK(automatic.base.sample.auto_generation_friction);
  CHECK(ResolvedJson(automatic)["sample"]["generation_friction"] == "auto");
  CHECK(OptionsForConfining(automatic, 0).sample.auto_generation_friction);
  CHECK(ErrorOf(R"({"sample": {"generation_friction": "fast"}})") ==
        "sample.generation_friction = \"fast\": must be a number >= 0 or \"auto\"");
  CHECK(ErrorOf(R"({"sample": {"generation_friction": -0.1}})") ==
        "sample.generation_friction = -0.1: must be in [0, 10]");
}

TEST_CASE(
    "sample.max_generation_friction lets the density search prepare above the model's "
    "friction",
    "[calibrate][config]") {
  // Absent or "model": the model's friction bounds the search, as before the key, and the
  // resolved job says "model".
  const RunConfig absent = ParseRunConfig(json::parse("{}"));
  CHECK_FALSE(absent.base.sample.generation_friction_above_model);
  CHECK(ResolvedJson(absent)["sample"]["max_generation_friction"] == "model");
  const RunConfig model =
      ParseRunConfig(json::parse(R"({"sample": {"max_generation_friction": "model"}})"));
  CHECK_FALSE(model.base.sample.generation_friction_above_model);
  CHECK(model.base.sample.max_generation_friction == absent.base.sample.max_generation_friction);
  const RunConfig up_to =
      ParseRunConfig(json::parse(R"({"sample": {"max_generation_friction": 0.9}})"));
  CHECK(up_to.base.sample.generation_friction_above_model);
  CHECK(up_to.base.sample.max_generation_friction == 0.9);
  CHECK(OptionsForConfining(up_to, 0).sample.generation_friction_above_model);
  CHECK(ResolvedJson(up_to)["sample"]["max_generation_friction"] == 0.9);
  CHECK(ParseRunConfig(ResolvedJson(up_to)).base.sample.max_generation_friction == 0.9);
  CHECK(ErrorOf(R"({"sample": {"max_generation_friction": 1.5}})") ==
        "sample.max_generation_friction = 1.5: must be in (0, 1]");
  CHECK(ErrorOf(R"({"sample": {"max_generation_friction": "high"}})") ==
        "sample.max_generation_friction = \"high\": must be \"model\" or a number in (0, 1]");
  // With a fixed preparation friction nothing is searched: the key would do nothing.
  CHECK(ErrorOf(R"({"sample": {"generation_friction": 0.2, "max_generation_friction": 0.9}})") ==
        "sample.max_generation_friction = 0.9: applies to a searched density only "
        "(sample.generation_friction = \"auto\")");
}

TEST_CASE("sample.method names the preparation, and each method its density control",
          "[calibrate][config]") {
  using kernel::PreparationMethod;
  CHECK(ParseRunConfig(json::parse("{}")).base.sample.method == PreparationMethod::kCompaction);
  CHECK(ResolvedJson(ParseRunConfig(json::parse("{}")))["sample"]["method"] == "compaction");
  const RunConfig compaction = ParseRunConfig(
      json::parse(R"({"sample": {"method": "compaction", "compaction_friction": 0.15}})"));
  CHECK(compaction.base.sample.generation_friction == 0.15);
  CHECK_FALSE(compaction.base.sample.auto_generation_friction);
  // The resolved job says it under the one name every method takes, and parses back.
  CHECK(ResolvedJson(compaction)["sample"]["generation_friction"] == 0.15);
  CHECK(ParseRunConfig(ResolvedJson(compaction)).base.sample.generation_friction == 0.15);
  CHECK(ParseRunConfig(json::parse(R"({"sample": {"method": "radius_expansion"}})"))
            .base.sample.method == PreparationMethod::kRadiusExpansion);
  // distribute searches nothing: it relaxes at the model's friction unless told otherwise.
  const RunConfig distribute = ParseRunConfig(json::parse(
      R"({"sample": {"method": "distribute", "porosity": 0.32}, "contact": {"friction": 0.4}})"));
  CHECK(distribute.base.sample.method == PreparationMethod::kDistribute);
  CHECK_FALSE(distribute.base.sample.auto_generation_friction);
  CHECK(distribute.base.sample.generation_friction == 0.4);
  CHECK(ErrorOf(R"({"sample": {"method": "pluviation"}})") ==
        "sample.method = \"pluviation\": must be \"radius_expansion\", \"compaction\" or "
        "\"distribute\"");
  CHECK(ErrorOf(R"({"sample": {"method": "distribute", "generation_friction": "auto"}})") ==
        "sample.generation_friction = \"auto\": must be a number >= 0 (distribute searches "
        "nothing)");
  CHECK_THAT(ErrorOf(R"({"sample": {"method": "radius_expansion", "compaction_friction": 0.1}})"),
             Catch::StartsWith("sample.compaction_friction = 0.1: applies to sample.method = "
                               "\"compaction\" only"));
  CHECK_THAT(ErrorOf(R"({"sample": {"compaction_friction": 0.1, "generation_friction": 0.1}})"),
             Catch::StartsWith("sample.generation_friction = 0.1: give one of"));
  CHECK(ErrorOf(R"({"sample": {"cloud_porosity": 0.5}})") ==
        "sample.cloud_porosity = 0.5: must be in [0.62, 0.95]");
}

TEST_CASE("unknown keys are rejected at every level", "[calibrate][config]") {
  CHECK(ErrorOf(R"({"contact": {"knn": 1}})") ==
        "unknown key 'contact.knn' (allowed: friction, kn_N_per_m, kn_over_ks, local_damping, "
        "normal_damping_ratio, shear_damping_ratio, rolling_friction, rolling_stiffness_factor, "
        "model, shear_modulus_MPa, poisson_ratio, normal_exponent, bond_tensile_N, bond_shear_N, "
        "bond_gap_mm)");
  CHECK(ErrorOf(R"({"samples": {}})") ==
        "unknown key 'samples' (allowed: sample, contact, walls, test, servo, engine)");
  CHECK_THAT(ErrorOf(R"({"sample": {"diameter": 39.1}})"),
             Catch::StartsWith("unknown key 'sample.diameter' (allowed: diameter_mm, "));
  CHECK_THAT(ErrorOf(R"({"walls": {"kn": 1}})"), Catch::StartsWith("unknown key 'walls.kn' ("));
  CHECK_THAT(ErrorOf(R"({"test": {"confining": 100}})"),
             Catch::StartsWith("unknown key 'test.confining' ("));
  CHECK_THAT(ErrorOf(R"({"servo": {"tolerance": 1}})"),
             Catch::StartsWith("unknown key 'servo.tolerance' ("));
  CHECK_THAT(ErrorOf(R"({"engine": {"skin": 1}})"),
             Catch::StartsWith("unknown key 'engine.skin' ("));
}

TEST_CASE("values of the wrong type are rejected naming the key", "[calibrate][config]") {
  CHECK(ErrorOf(R"({"sample": {"seed": "abc"}})") ==
        "sample.seed = \"abc\": must be an integer >= 0");
  CHECK(ErrorOf(R"({"sample": {"seed": 1.5}})") == "sample.seed = 1.5: must be an integer >= 0");
  CHECK(ErrorOf(R"({"sample": {"seed": -1}})") == "sample.seed = -1: must be an integer >= 0");
  CHECK(ErrorOf(R"({"contact": {"friction": "0.5"}})") ==
        "contact.friction = \"0.5\": must be a number");
  CHECK(ErrorOf(R"({"contact": {"friction": true}})") ==
        "contact.friction = true: must be a number");
  CHECK(ErrorOf(R"({"engine": {"reorder_particles": 1}})") ==
        "engine.reorder_particles = 1: must be true or false");
  CHECK(ErrorOf(R"({"test": {"drainage": 1}})") == "test.drainage = 1: must be a string");
  CHECK(ErrorOf(R"({"test": {"confining_kPa": "100"}})") ==
        "test.confining_kPa = \"100\": must be a number or a non-empty list of numbers");
  CHECK(ErrorOf(R"({"test": {"confining_kPa": [100, "x"]}})") ==
        "test.confining_kPa[1] = \"x\": must be a number");
  CHECK(ErrorOf(R"({"contact": 5})") == "contact = 5: must be an object");
  CHECK(ErrorOf(R"([1, 2])") == "the job must be a JSON object, not [1,2]");
  CHECK(ErrorOf(R"({"servo": {"max_consolidation_steps": 0}})") ==
        "servo.max_consolidation_steps = 0: must be an integer in [1, 1000000000]");
}

TEST_CASE("values out of range are rejected naming key, value and range", "[calibrate][config]") {
  CHECK(ErrorOf(R"({"sample": {"porosity": 0.95}})") ==
        "sample.porosity = 0.95: must be in [0.2, 0.9]");
  CHECK(ErrorOf(R"({"sample": {"porosity_tolerance": 0}})") ==
        "sample.porosity_tolerance = 0: must be in [1e-05, 0.05]");
  CHECK(ErrorOf(R"({"test": {"confining_kPa": [100, -5]}})") ==
        "test.confining_kPa[1] = -5: must be in [0.001, 1000000]");
  CHECK(ErrorOf(R"({"test": {"confining_kPa": 0}})") ==
        "test.confining_kPa = 0: must be in [0.001, 1000000]");
  CHECK(ErrorOf(R"({"test": {"confining_kPa": []}})") ==
        "test.confining_kPa = []: must be a number or a list of 1 to 100 numbers (one run each)");
  CHECK(ErrorOf(R"({"test": {"confining_kPa": [100, 200, 100]}})") ==
        "test.confining_kPa[2] = 100: repeats test.confining_kPa[0]");
  CHECK(ErrorOf(R"({"test": {"drainage": "partly"}})") ==
        "test.drainage = \"partly\": must be \"drained\" or \"undrained\"");
  CHECK(ErrorOf(R"({"contact": {"kn_over_ks": -1.33}})") ==
        "contact.kn_over_ks = -1.33: must be in [0.01, 100]");
  CHECK(ErrorOf(R"({"contact": {"local_damping": 1}})") ==
        "contact.local_damping = 1: must be in [0, 1)");
  CHECK(ErrorOf(R"({"sample": {"radius_min_mm": 1.5, "radius_max_mm": 1.41}})") ==
        "sample.radius_max_mm = 1.41: must be >= sample.radius_min_mm = 1.5");
  CHECK(ErrorOf(R"({"sample": {"diameter_mm": 5}})") ==
        "sample.radius_max_mm = 1.41: must be < 1.25, a quarter of the smaller of "
        "sample.diameter_mm and sample.height_mm");
  CHECK(ErrorOf(R"({"contact": {"bond_tensile_N": 1, "bond_shear_N": 0}})") ==
        "contact.bond_shear_N = 0: must be > 0 when contact.bond_tensile_N = 1 (both strengths 0 "
        "= no bonds)");
  CHECK(ErrorOf(R"({"test": {"measurement_radius_mm": 25}})") ==
        "test.measurement_radius_mm = 25: must be <= 19.55, half the smaller of "
        "sample.diameter_mm and sample.height_mm");
  CHECK(ErrorOf(R"({"test": {"axial_strain_end_pct": 5, "output_interval_pct": 6}})") ==
        "test.output_interval_pct = 6: must be <= 5, test.axial_strain_end_pct");
  CHECK(ErrorOf(R"({"test": {"inertial_number": 0.5}})") ==
        "test.inertial_number = 0.5: must be in [1e-07, 0.1]");
  CHECK(ErrorOf(R"({"test": {"axial_strain_rate_per_s": 0}})") ==
        "test.axial_strain_rate_per_s = 0: must be in (0, 10000]");
  CHECK(ErrorOf(R"({"servo": {"gain": 1.7}})") == "servo.gain = 1.7: must be in [1e-06, 1]");
  CHECK(ErrorOf(R"({"engine": {"threads": -1}})") ==
        "engine.threads = -1: must be an integer in [0, 1024]");
  CHECK(ErrorOf(R"({"engine": {"skin_mm": 0}})") ==
        "engine.skin_mm = 0: must be in [0.001, sample.radius_max_mm = 1.41]");
  CHECK(ErrorOf(R"({"engine": {"time_step_limit_fraction": 0.95}})") ==
        "engine.time_step_limit_fraction = 0.95: must be in [0, 0.9]");
  CHECK(ErrorOf(R"({"engine": {"time_step_limit_fraction": 0.8, "time_step_s": 1e-7}})") ==
        "engine.time_step_limit_fraction = 0.8 and engine.time_step_s = 1e-07 both choose the "
        "time step: set one of them");
  CHECK(ErrorOf(R"({"walls": {"friction": -0.1}})") == "walls.friction = -0.1: must be in [0, 10]");
  CHECK(ErrorOf(R"({"contact": {"rolling_friction": -0.2}})") ==
        "contact.rolling_friction = -0.2: must be in [0, 10]");
  CHECK(ErrorOf(R"({"contact": {"rolling_stiffness_factor": 0}})") ==
        "contact.rolling_stiffness_factor = 0: must be in [0.001, 1000]");
  CHECK(ErrorOf(R"({"walls": {"rolling_friction": -1}})") ==
        "walls.rolling_friction = -1: must be in [0, 10]");
  CHECK(ErrorOf(R"({"contact": {"model": "mindlin"}})") ==
        "contact.model = \"mindlin\": must be \"linear\" or \"hertz\"");
  CHECK(ErrorOf(R"({"contact": {"model": "hertz", "shear_modulus_MPa": 0}})") ==
        "contact.shear_modulus_MPa = 0: must be in [0.001, 1000000]");
  CHECK(ErrorOf(R"({"contact": {"poisson_ratio": 0.5}})") ==
        "contact.poisson_ratio = 0.5: must be in [0, 0.5)");
  CHECK(ErrorOf(R"({"contact": {"model": "hertz", "normal_exponent": 3.5}})") ==
        "contact.normal_exponent = 3.5: must be in [1, 3]");
  CHECK(ErrorOf(R"({"walls": {"normal_exponent": 0.5}})") ==
        "walls.normal_exponent = 0.5: must be in [1, 3]");
}

TEST_CASE("the resolved job reproduces the parsed options exactly", "[calibrate][config]") {
  for (const char* text :
       {"{}", kIssueExample, kEveryKey, R"({"engine": {"time_step_limit_fraction": 0.8}})"}) {
    INFO(text);
    const RunConfig parsed = ParseRunConfig(json::parse(text));
    const json resolved = ResolvedJson(parsed);
    const RunConfig again = ParseRunConfig(resolved);
    CheckSameConfig(parsed, again);
    CHECK(ResolvedJson(again) == resolved);
  }
  // The resolved job shows the values as written, not their SI images scaled back.
  const json resolved = ResolvedJson(ParseRunConfig(json::parse(kEveryKey)));
  CHECK(resolved["sample"]["diameter_mm"].get<double>() == 39.7);
  CHECK(resolved["contact"]["kn_over_ks"].get<double>() == 1.37);
  CHECK(resolved["walls"]["kn_over_ks"].get<double>() == 1.9);
  CHECK(resolved["contact"]["rolling_friction"].get<double>() == 0.17);
  CHECK(resolved["walls"]["rolling_friction"].get<double>() == 0.07);
  CHECK(resolved["contact"]["model"] == "hertz");
  CHECK(resolved["contact"]["shear_modulus_MPa"].get<double>() == 123.4);
  CHECK(resolved["walls"]["shear_modulus_MPa"].get<double>() == 2345.6);
  CHECK(resolved["contact"]["normal_exponent"].get<double>() == 2.25);
  CHECK(resolved["walls"]["normal_exponent"].get<double>() == 1.75);
  CHECK(ParseRunConfig(json::parse(kEveryKey)).base.contact.linear.power_law());
  CHECK(ParseRunConfig(json::parse(kEveryKey)).base.contact.linear.shear_modulus == 123.4e6);
  CHECK(ParseRunConfig(json::parse(kEveryKey)).base.wall_contact.hertz());  // walls follow
  CHECK(resolved["test"]["output_interval_pct"].get<double>() == 0.123);
  CHECK(resolved["test"]["confining_kPa"] == json::parse("[100.3, 12.7, 333.3]"));
  CHECK(resolved["sample"]["seed"].get<std::uint64_t>() == 12345678901u);
  // Defaults are filled in: the schema's example gains walls, servo and engine sections.
  const json filled = ResolvedJson(ParseRunConfig(json::parse(kIssueExample)));
  CHECK(filled["walls"]["kn_N_per_m"].get<double>() == 60000.0);
  CHECK(filled["walls"]["friction"].get<double>() == 0.0);
  CHECK(filled["contact"]["rolling_friction"].get<double>() == 0.0);  // the linear law alone
  CHECK(filled["walls"]["rolling_friction"].get<double>() == 0.0);
  CHECK(filled["contact"]["model"] == "linear");
  CHECK(filled["test"]["output_interval_pct"].get<double>() == 0.1);
  CHECK(filled["test"]["measurement_radius_mm"].get<double>() == 17.0);
  CHECK(filled["test"]["axial_strain_rate_per_s"].is_null());
  CHECK(filled["servo"]["tolerance_pct"].get<double>() == 0.5);
  CHECK(filled["sample"]["generation_friction"] == "auto");
}

TEST_CASE("job files: invalid JSON, repeated keys and missing files are errors with the path",
          "[calibrate][config]") {
  const std::string path = TempPath("job.json");
  auto load_error = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      LoadRunConfig(path);
    } catch (const ConfigError& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  CHECK(load_error(R"({"contact": {"friction": 0.5, "friction": 0.6}})") ==
        path + ": key 'contact.friction' appears twice in one object");
  CHECK_THAT(load_error(R"({"contact": {"friction": 0.5,}})"),
             Catch::StartsWith(path + ": invalid JSON: "));
  CHECK(load_error(R"({"sample": {"porosity": 0.95}})") ==
        path + ": sample.porosity = 0.95: must be in [0.2, 0.9]");
  CHECK(load_error(kIssueExample).empty());
  std::remove(path.c_str());
  CHECK_THROWS_WITH(LoadRunConfig(path), Catch::StartsWith(path + ": cannot read the job file"));
}

}  // namespace triaxcal::calibrate
