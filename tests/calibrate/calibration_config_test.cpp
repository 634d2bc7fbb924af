// Tests of calibrate/calibration_config: the job-file schema of `triaxcal calibrate`, its
// defaults and fingerprint, and every kind of bad job rejected with key, value and rule.
#include "calibrate/fit/calibration_config.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "calibrate/fit/calibration.h"
#include "kernel/core/error.h"
#include "tests/calibrate/job_fixtures.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

using nlohmann::json;

const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;

using testing::LabJob;
using testing::TwinJob;

std::string ErrorOf(const json& job, const std::string& folder = kSourceDir) {
  try {
    ParseCalibrationJob(job, folder);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST_CASE("a twin job parses with its parameters in the documented order",
          "[calibrate][calibration_config]") {
  const CalibrationJob job = ParseCalibrationJob(TwinJob(), kSourceDir);
  const std::vector<ParameterSpec>& p = job.parameters.parameters();
  REQUIRE(p.size() == 5);
  CHECK(p[0].name == "friction");
  CHECK(p[1].name == "kn_N_per_m");
  CHECK(p[2].name == "kn_over_ks");
  CHECK(p[3].name == "bond_tensile_N");
  CHECK(p[4].name == "porosity_loose");
  CHECK(job.parameters.free() == std::vector<std::size_t>({0, 1}));
  // Parameters the job does not name keep the simulation's (here the run defaults) values.
  CHECK(p[2].fixed);
  CHECK(p[2].value == Approx(1.33));
  CHECK(p[3].value == 0.0);
  CHECK(job.reference == ReferenceKind::kSynthetic);
  REQUIRE(job.conditions.size() == 2);
  CHECK(job.conditions[0].name == "drained_100kPa");
  CHECK(job.conditions[1].name == "u200");
  CHECK(job.conditions[1].drainage == kernel::Drainage::kUndrained);
  CHECK(job.conditions[1].confining_stress == 200e3);
  CHECK(job.conditions[0].axial_strain_end == Approx(0.04));
  CHECK(job.synthetic.seed == 7);
  CHECK(job.synthetic.values[0] == 0.5);
  CHECK(job.synthetic.values[1] == 6e4);  // the simulation's kn
  CHECK(job.synthetic.values[4] == 0.42);
  // The calibration's own optimiser defaults (unit box).
  CHECK(job.optimizer.absolute_x_tolerance == 1e-3);
  CHECK(job.optimizer.local_algorithm == OptimizerAlgorithm::kBobyqa);
  CHECK(job.resolved["simulation"]["test"].count("confining_kPa") == 0);
}

TEST_CASE("ConditionOptions sets the candidate's values, the condition and the seed",
          "[calibrate][calibration_config]") {
  const CalibrationJob job = ParseCalibrationJob(TwinJob(), kSourceDir);
  const kernel::TriaxialOptions o = ConditionOptions(job, 1, {0.4, 8e4, 2.0, 3.0, 0.41}, 0.5, 99);
  CHECK(o.contact.linear.friction == 0.4);
  CHECK(o.contact.linear.normal_stiffness == 8e4);
  CHECK(o.contact.linear.shear_stiffness == 4e4);
  CHECK(o.contact.bond.tensile == 3.0);
  CHECK(o.contact.bond.shear == 1.5);
  // Walls follow the candidate's stiffness unless the job's walls section sets it.
  CHECK(o.wall_contact.normal_stiffness == 8e4);
  CHECK(o.wall_contact.shear_stiffness == 4e4);
  CHECK(o.sample.porosity == 0.41);
  CHECK(o.sample.seed == 99);
  CHECK(o.drainage == kernel::Drainage::kUndrained);
  CHECK(o.confining_stress == 200e3);
  CHECK(o.snapshot_strains.empty());
}

TEST_CASE("the contact law's other parameters are parameters when the job names them",
          "[calibrate][calibration_config]") {
  // Rolling friction on the linear law: after the bond strength, before the porosities, and
  // walls keep their own rolling friction (0: grains roll on them freely).
  json rolling = TwinJob();
  rolling["parameters"]["rolling_friction"] = {{"initial", 0.1}, {"lower", 0.0}, {"upper", 0.5}};
  rolling["synthetic_reference"]["parameters"]["rolling_friction"] = 0.3;
  const CalibrationJob r = ParseCalibrationJob(rolling, kSourceDir);
  const std::vector<ParameterSpec>& p = r.parameters.parameters();
  REQUIRE(p.size() == 6);
  CHECK(p[4].name == "rolling_friction");
  CHECK(p[5].name == "porosity_loose");
  CHECK(r.parameters.free() == std::vector<std::size_t>({0, 1, 4}));
  CHECK(r.synthetic.values[4] == 0.3);
  CHECK(r.densities[0].porosity_parameter == 5);
  const kernel::TriaxialOptions o = ConditionOptions(r, 0, {0.4, 8e4, 2.0, 0.0, 0.2, 0.41}, 1, 9);
  CHECK(o.contact.linear.rolling_friction == 0.2);
  CHECK(o.wall_contact.rolling_friction == 0.0);
  CHECK(o.sample.porosity == 0.41);

  // Hertz-Mindlin: G in MPa in the job, Pa in the kernel; walls follow the candidate's G and nu
  // unless the walls section sets them.
  json hertz = TwinJob();
  hertz["simulation"]["contact"]["model"] = "hertz";
  hertz["simulation"]["walls"] = {{"poisson_ratio", 0.2}};
  hertz["parameters"] = {
      {"friction", {{"initial", 0.3}, {"lower", 0.1}, {"upper", 1.0}}},
      {"shear_modulus_MPa", {{"initial", 100}, {"lower", 10}, {"upper", 1000}, {"log", true}}},
      {"poisson_ratio", 0.25}};
  const CalibrationJob h = ParseCalibrationJob(hertz, kSourceDir);
  const std::vector<ParameterSpec>& q = h.parameters.parameters();
  REQUIRE(q.size() == 7);
  CHECK(q[4].name == "shear_modulus_MPa");
  CHECK(q[5].name == "poisson_ratio");
  CHECK(q[5].fixed);
  CHECK(h.parameters.free() == std::vector<std::size_t>({0, 4}));
  CHECK(h.synthetic.values[4] == 100.0);  // the simulation's (default) G
  const kernel::TriaxialOptions k =
      ConditionOptions(h, 0, {0.4, 6e4, 1.33, 0.0, 250.0, 0.25, 0.41}, 1, 9);
  CHECK(k.contact.linear.hertz());
  CHECK(k.contact.linear.shear_modulus == 250e6);
  CHECK(k.contact.linear.poisson_ratio == 0.25);
  CHECK(k.wall_contact.shear_modulus == 250e6);
  CHECK(k.wall_contact.poisson_ratio == 0.2);

  // A parameter the law does not read is refused, naming it.
  json linear_g = TwinJob();
  linear_g["parameters"]["shear_modulus_MPa"] = 100;
  CHECK(ErrorOf(linear_g) ==
        "parameters.shear_modulus_MPa: only the Hertz-Mindlin law reads it, and "
        "simulation.contact.model is \"linear\" (set it to \"hertz\")");
  json hertz_kn = hertz;
  hertz_kn["parameters"]["kn_N_per_m"] = {{"initial", 6e4}, {"lower", 1e4}, {"upper", 1e5}};
  CHECK(ErrorOf(hertz_kn).find("parameters.kn_N_per_m: simulation.contact.model \"hertz\" does "
                               "not read it") == 0);
  json truth_only = TwinJob();
  truth_only["synthetic_reference"]["parameters"]["rolling_friction"] = 0.3;
  CHECK(ErrorOf(truth_only)
            .find("synthetic_reference.parameters.rolling_friction: "
                  "parameters.rolling_friction is not a parameter of this job") == 0);
  json bad_nu = hertz;
  bad_nu["parameters"]["poisson_ratio"] = 0.5;
  CHECK(ErrorOf(bad_nu).find("parameters.poisson_ratio = 0.5: must be in [0, 0.5)") == 0);

  // The power-law exponent: after G and nu, followed by the walls unless they set their own.
  json power = hertz;
  power["parameters"]["normal_exponent"] = {{"initial", 2.5}, {"lower", 1.5}, {"upper", 3.0}};
  const CalibrationJob pw = ParseCalibrationJob(power, kSourceDir);
  REQUIRE(pw.parameters.parameters().size() == 8);
  CHECK(pw.parameters.parameters()[6].name == "normal_exponent");
  CHECK(pw.parameters.free() == std::vector<std::size_t>({0, 4, 6}));
  const kernel::TriaxialOptions po =
      ConditionOptions(pw, 0, {0.4, 6e4, 1.33, 0.0, 250.0, 0.25, 2.2, 0.41}, 1, 9);
  CHECK(po.contact.linear.normal_exponent == 2.2);
  CHECK(po.wall_contact.normal_exponent == 2.2);
  CHECK(po.contact.linear.power_law());
  json own_walls = power;
  own_walls["simulation"]["walls"]["normal_exponent"] = 1.5;
  const CalibrationJob ow = ParseCalibrationJob(own_walls, kSourceDir);
  const kernel::TriaxialOptions w =
      ConditionOptions(ow, 0, {0.4, 6e4, 1.33, 0.0, 250.0, 0.25, 2.2, 0.41}, 1, 9);
  CHECK(w.wall_contact.normal_exponent == 1.5);
  json linear_exponent = TwinJob();
  linear_exponent["parameters"]["normal_exponent"] = 2.0;
  CHECK(ErrorOf(linear_exponent)
            .find("parameters.normal_exponent: only the Hertz-Mindlin law "
                  "reads it") == 0);
  json bad_exponent = power;
  bad_exponent["parameters"]["normal_exponent"] = 4.0;
  CHECK(ErrorOf(bad_exponent).find("parameters.normal_exponent = 4: must be in [1, 3]") == 0);
}

// LabJob with a density map n = porosity_at_reference + porosity_slope (e - 0.8), both free.
json LabJobWithMap() {
  json lab = LabJob();
  lab["density_map"] = {
      {"variable", "void_ratio"},
      {"reference", 0.8},
      {"porosity_at_reference", {{"initial", 0.40}, {"lower", 0.36}, {"upper", 0.45}}},
      {"porosity_slope", {{"initial", 0.5}, {"lower", -1.0}, {"upper", 2.0}}}};
  return lab;
}

TEST_CASE("a density map gives every condition its porosity from its lab density",
          "[calibrate][calibration_config]") {
  // TX-18: void ratio 0.809, TX-02: 0.838 (data/lab/fundao). n = 0.40 + 0.5 (e - 0.8).
  json lab = LabJobWithMap();
  const CalibrationJob job = ParseCalibrationJob(lab, kSourceDir);
  const std::vector<ParameterSpec>& p = job.parameters.parameters();
  REQUIRE(p.size() == 6);
  CHECK(p[4].name == "porosity_at_reference");
  CHECK(p[5].name == "porosity_slope");
  CHECK(job.parameters.free() == std::vector<std::size_t>({0, 4, 5}));
  REQUIRE(job.density_map.has_value());
  CHECK(job.conditions[0].density_variable == 0.809);
  CHECK(job.conditions[1].density_variable == 0.838);
  const std::vector<double> values = {0.5, 6e4, 1.33, 0.0, 0.41, 0.6};
  CHECK(ConditionPorosity(job, 0, values) == Approx(0.41 + 0.6 * 0.009).epsilon(1e-12));
  CHECK(ConditionOptions(job, 1, values, 1.0, 3).sample.porosity ==
        Approx(0.41 + 0.6 * 0.038).epsilon(1e-12));
  // The resolved job parses back to the same job (a folder resumes with it).
  json resolved = job.resolved;
  for (json& condition : resolved["conditions"]) condition.erase("lab_content_fnv1a64");
  CHECK(ParseCalibrationJob(resolved, kSourceDir).fingerprint == job.fingerprint);
  CHECK(resolved.count("densities") == 0);

  // A twin: synthetic conditions give the variable, the truth gives both coefficients.
  json twin = TwinJob();
  twin.erase("densities");
  twin["density_map"] = {{"variable", "relative_density_pct"},
                         {"reference", 50},
                         {"porosity_at_reference", 0.42},
                         {"porosity_slope", {{"initial", -1e-3}, {"lower", -3e-3}, {"upper", 0}}}};
  twin["conditions"][0]["relative_density_pct"] = 30;
  twin["conditions"][1]["relative_density_pct"] = 80;
  twin["synthetic_reference"]["porosity"] = {{"porosity_slope", -1.2e-3}};
  const CalibrationJob t = ParseCalibrationJob(twin, kSourceDir);
  CHECK(ConditionPorosity(t, 1, t.synthetic.values) == Approx(0.42 - 1.2e-3 * 30).epsilon(1e-12));

  // Bad maps are refused, naming the key.
  json both = lab;
  both["densities"] = {{{"name", "loose"}, {"porosity", 0.42}}};
  CHECK(ErrorOf(both).find("density_map: give either \"densities\"") == 0);
  json variable = lab;
  variable["density_map"]["variable"] = "dry_density";
  CHECK(ErrorOf(variable) ==
        "density_map.variable = \"dry_density\": must be \"void_ratio\" or "
        "\"relative_density_pct\"");
  json no_dr = lab;
  no_dr["density_map"]["variable"] = "relative_density_pct";
  no_dr["density_map"]["reference"] = 50;
  CHECK(ErrorOf(no_dr).find("conditions[0].lab_metadata: data/lab/fundao/TX-18.json gives no "
                            "relative_density_pct, which density_map.variable") == 0);
  json named = lab;
  named["conditions"][0]["density"] = "default";
  CHECK(ErrorOf(named).find("conditions[0].density: the density_map sets every condition's") == 0);
  json missing = twin;
  missing["conditions"][0].erase("relative_density_pct");
  CHECK(ErrorOf(missing) == "conditions[0].relative_density_pct: required by the density_map");
  json stray = TwinJob();
  stray["conditions"][0]["void_ratio"] = 0.8;
  CHECK(ErrorOf(stray).find("conditions[0].void_ratio: read only by a density_map") == 0);
  json slope = lab;
  slope["density_map"]["porosity_slope"] = 20;
  CHECK(ErrorOf(slope) == "density_map.porosity_slope = 20: must be in [-10, 10]");
  json truth = twin;
  truth["synthetic_reference"]["porosity"] = json::object();
  CHECK(ErrorOf(truth).find("synthetic_reference.porosity.porosity_slope: required") == 0);
}

TEST_CASE(
    "a porosity parameter's difference step moves its most-moved condition by "
    "optimizer.porosity_step_tolerances tolerances",
    "[calibrate][calibration_config]") {
  // TX-18 and TX-02 lie at e = 0.809 and 0.838, 0.009 and 0.038 from the map's reference 0.8.
  json lab = LabJobWithMap();
  lab["simulation"]["sample"]["porosity_tolerance"] = 0.003;
  const CalibrationJob job = ParseCalibrationJob(lab, kSourceDir);
  REQUIRE(job.porosity_steps.size() == 3);  // friction, porosity_at_reference, porosity_slope
  CHECK(job.porosity_step_tolerances == 3.0);
  CHECK(job.porosity_steps[0] == 0.0);
  CHECK(job.porosity_steps[1] == Approx(0.009).epsilon(1e-12));
  CHECK(job.porosity_steps[2] == Approx(0.009 / 0.038).epsilon(1e-12));  // moves TX-02 by 0.009
  // In the unit box: a tenth of the intercept's [0.36, 0.45], 0.237 of the slope's width of 3.
  const std::vector<double>& unit = job.optimizer.minimum_jacobian_steps;
  REQUIRE(unit.size() == 3);
  CHECK(unit[0] == 0.0);
  CHECK(unit[1] == Approx(0.1).epsilon(1e-12));
  CHECK(unit[2] == Approx(0.009 / 0.038 / 3.0).epsilon(1e-12));
  CHECK(job.resolved["optimizer"]["porosity_step_tolerances"] == 3.0);

  // 0: no least step, as jobs before the key; that changes the fingerprint.
  json off = lab;
  off["optimizer"]["porosity_step_tolerances"] = 0;
  const CalibrationJob plain = ParseCalibrationJob(off, kSourceDir);
  CHECK(plain.porosity_steps == std::vector<double>(3, 0.0));
  CHECK(plain.fingerprint != job.fingerprint);
  // Without a free porosity no step changes: the key leaves the fingerprint alone.
  json fixed = LabJob(), fixed_off = LabJob();
  fixed_off["optimizer"]["porosity_step_tolerances"] = 0;
  CHECK(ParseCalibrationJob(fixed, kSourceDir).fingerprint ==
        ParseCalibrationJob(fixed_off, kSourceDir).fingerprint);
  json bad = lab;
  bad["optimizer"]["porosity_step_tolerances"] = 25;
  CHECK(ErrorOf(bad) == "optimizer.porosity_step_tolerances = 25: must be in [0, 20]");
}

TEST_CASE("sample.max_generation_friction enters the fingerprint only above the model's friction",
          "[calibrate][calibration_config]") {
  json searched = LabJobWithMap();
  searched["simulation"]["sample"]["generation_friction"] = "auto";
  // "model" is what jobs before the key did: their journals and packings stay valid.
  json model = searched;
  model["simulation"]["sample"]["max_generation_friction"] = "model";
  const CalibrationJob plain = ParseCalibrationJob(searched, kSourceDir);
  CHECK(ParseCalibrationJob(model, kSourceDir).fingerprint == plain.fingerprint);
  // Above the model's friction the packings are other packings: a fresh journal.
  json above = searched;
  above["simulation"]["sample"]["max_generation_friction"] = 1.0;
  const CalibrationJob looser = ParseCalibrationJob(above, kSourceDir);
  CHECK(looser.fingerprint != plain.fingerprint);
  CHECK(looser.simulation.base.sample.generation_friction_above_model);
  CHECK(looser.resolved["simulation"]["sample"]["max_generation_friction"] == 1.0);
}

TEST_CASE("a lab job takes confining pressure and drainage from the metadata",
          "[calibrate][calibration_config]") {
  const CalibrationJob job = ParseCalibrationJob(LabJob(), kSourceDir);
  REQUIRE(job.conditions.size() == 2);
  CHECK(job.reference == ReferenceKind::kLab);
  CHECK(job.conditions[0].name == "fundao_TX-18");
  CHECK(job.conditions[0].confining_stress == 100e3);
  CHECK(job.conditions[0].drainage == kernel::Drainage::kDrained);
  CHECK(job.conditions[1].name == "fundao_TX-02");
  CHECK(job.conditions[1].drainage == kernel::Drainage::kUndrained);
  CHECK(job.conditions[1].axial_strain_end == Approx(0.05));
  CHECK(job.densities.size() == 1);
  CHECK(job.densities[0].name == "default");
  CHECK(job.conditions[0].lab.test_id == "TX-18");
}

TEST_CASE("the fingerprint ignores threads and budgets but not what changes an evaluation",
          "[calibrate][calibration_config]") {
  const std::string base = ParseCalibrationJob(TwinJob(), kSourceDir).fingerprint;
  json job = TwinJob();
  job["simulation"]["engine"] = {{"threads", 2}};
  job["optimizer"] = {{"max_evaluations", 7}};
  job["evaluation"] = {{"workers", 1}, {"threads_per_run", 2}};
  CHECK(ParseCalibrationJob(job, kSourceDir).fingerprint == base);
  job = TwinJob();
  job["parameters"]["friction"]["upper"] = 0.9;
  CHECK(ParseCalibrationJob(job, kSourceDir).fingerprint != base);
  job = TwinJob();
  job["synthetic_reference"]["seed"] = 8;
  CHECK(ParseCalibrationJob(job, kSourceDir).fingerprint != base);
}

TEST_CASE("the Jacobian step enters the fingerprint of a Levenberg-Marquardt job only",
          "[calibrate][calibration_config]") {
  // A BOBYQA job's fingerprint must not change with a key it never reads: journals written
  // before the key existed must resume.
  const std::string bobyqa = ParseCalibrationJob(TwinJob(), kSourceDir).fingerprint;
  json job = TwinJob();
  job["optimizer"] = {{"jacobian_step", 0.1}};
  CHECK(ParseCalibrationJob(job, kSourceDir).fingerprint == bobyqa);
  job["optimizer"] = {{"local_algorithm", "levenberg-marquardt"}};
  const CalibrationJob lm = ParseCalibrationJob(job, kSourceDir);
  CHECK(lm.optimizer.local_algorithm == OptimizerAlgorithm::kLevenbergMarquardt);
  CHECK(lm.optimizer.jacobian_step == 0.02);
  CHECK(lm.resolved["optimizer"]["jacobian_step"] == 0.02);
  job["optimizer"]["jacobian_step"] = 0.05;
  CHECK(ParseCalibrationJob(job, kSourceDir).fingerprint != lm.fingerprint);
  job["optimizer"]["jacobian_step"] = 0.6;
  CHECK(ErrorOf(job) == "optimizer.jacobian_step = 0.6: must be in (0, 0.5]");
}

TEST_CASE("bad calibration jobs are rejected naming key, value and rule",
          "[calibrate][calibration_config]") {
  json job = TwinJob();
  job["optimiser"] = 1;
  CHECK(ErrorOf(job).find("unknown key 'optimiser' (allowed: format, simulation,") == 0);

  job = TwinJob();
  job["parameters"]["frction"] = 0.5;
  CHECK(ErrorOf(job).find("unknown key 'parameters.frction' (allowed: friction,") == 0);

  job = TwinJob();
  job["parameters"]["friction"] = {{"initial", 0.3}, {"lower", 0.1}};
  CHECK(ErrorOf(job) ==
        "parameters.friction.upper: required for a calibrated parameter (or give {\"fixed\": "
        "value})");

  job = TwinJob();
  job["parameters"]["friction"]["lower"] = 2.0;
  CHECK(ErrorOf(job) == "parameters.friction.lower = 2: must be < parameters.friction.upper = 1");

  job = TwinJob();
  job["parameters"]["kn_N_per_m"]["lower"] = -1.0;
  CHECK(ErrorOf(job) == "parameters.kn_N_per_m.lower = -1: must be in [1, 1e+12]");

  job = TwinJob();
  job["parameters"] = {{"friction", 0.5}};
  CHECK(ErrorOf(job).find("parameters: every parameter is fixed") == 0);

  job = TwinJob();
  job["simulation"]["test"]["confining_kPa"] = 100;
  CHECK(ErrorOf(job).find("simulation.test.confining_kPa: set per condition") == 0);

  job = TwinJob();
  job["simulation"]["sample"]["porosity"] = 0.4;
  CHECK(ErrorOf(job) == "simulation.sample.porosity: set per density in densities[].porosity");

  job = TwinJob();
  job["simulation"]["sample"]["seed"] = 7;
  CHECK(ErrorOf(job) ==
        "synthetic_reference.seed = 7: must differ from simulation.sample.seed = 7 (the "
        "reference must not share the calibration's packings)");

  job = TwinJob();
  job["synthetic_reference"].erase("seed");
  CHECK(ErrorOf(job).find("synthetic_reference: exactly one of 'seed' (a packing seed) or "
                          "'seeds'") == 0);

  job = TwinJob();
  job["conditions"][0]["lab_metadata"] = "data/lab/fundao/TX-18.json";
  CHECK(ErrorOf(job).find("conditions[0].lab_metadata: this job has a synthetic_reference") == 0);

  job = LabJob();
  job["conditions"].push_back({{"confining_kPa", 100}, {"drainage", "drained"}});
  CHECK(ErrorOf(job).find("conditions[2].lab_metadata: required") == 0);

  job = LabJob();
  job["conditions"][0]["lab_metadata"] = "data/lab/fundao/TX-99.json";
  CHECK(ErrorOf(job).find("conditions[0].lab_metadata: " + kSourceDir +
                          "/data/lab/fundao/TX-99.json: cannot read the lab file") == 0);

  job = LabJob();
  job["conditions"][0]["confining_kPa"] = 100;
  CHECK(ErrorOf(job).find("unknown key 'conditions[0].confining_kPa' (allowed: name, "
                          "lab_metadata, density, axial_strain_end_pct)") == 0);

  job = TwinJob();
  job["conditions"][1]["name"] = "drained_100kPa";
  CHECK(ErrorOf(job).find("conditions[1].name = \"drained_100kPa\": repeats another") == 0);

  job = TwinJob();
  job["conditions"][0]["name"] = "a/b";
  CHECK(ErrorOf(job).find("conditions[0].name = \"a/b\": must be a name of 1 to 100") == 0);

  job = TwinJob();
  job["conditions"][0]["drainage"] = "partly";
  CHECK(ErrorOf(job) ==
        "conditions[0].drainage = \"partly\": must be \"drained\" or \"undrained\"");

  job = TwinJob();
  job["densities"].push_back({{"name", "dense"}, {"porosity", 0.38}});
  CHECK(ErrorOf(job) == "conditions[0].density: required when the job has 2 densities");
  job["conditions"][0]["density"] = "medium";
  CHECK(ErrorOf(job) ==
        "conditions[0].density = \"medium\": must be one of the densities: loose, dense");

  job = TwinJob();
  job["densities"][0]["porosity"] = {{"initial", 0.42}, {"lower", 0.38}, {"upper", 0.45}};
  CHECK(ErrorOf(job).find("synthetic_reference.porosity.loose: required") == 0);

  job = TwinJob();
  job["optimizer"] = {{"local_algorithm", "bobyqa2"}};
  CHECK(ErrorOf(job).find("optimizer.local_algorithm = \"bobyqa2\": must be one of bobyqa,") == 0);

  job = TwinJob();
  job["optimizer"] = {{"local_algorithm", "none"}};
  CHECK(ErrorOf(job) ==
        "optimizer.local_algorithm = none: must be set when optimizer.global_algorithm is none");

  job = TwinJob();
  job["objective"] = {{"weights", {{"deviator_nrmse", 0}, {"peak", 0}, {"modulus", 0}}}};
  CHECK(ErrorOf(job) == "objective.weights: all weights are 0: at least one must be > 0");

  job = TwinJob();
  job["objective"] = {{"modulus", "E100"}};
  CHECK(ErrorOf(job) == "objective.modulus = \"E100\": must be \"E50\" or \"initial_tangent\"");

  job = TwinJob();
  job["simulation"]["sample"]["porosity_x"] = 1;
  CHECK(ErrorOf(job).find("unknown key 'simulation.sample.porosity_x'") == 0);

  job = TwinJob();
  job["simulation"]["contact"] = {{"kn_over_ks", -1}};
  CHECK(ErrorOf(job) == "simulation.contact.kn_over_ks = -1: must be in [0.01, 100]");
}

// Every shipped job parses (shipped_jobs_test.cpp); these two say what they hold.
TEST_CASE("the shipped Fundao and Table 2 twin jobs hold their conditions",
          "[calibrate][calibration_config]") {
  const CalibrationJob fundao = LoadCalibrationJob(kSourceDir + "/experiments/fundao/fundao.json");
  int drained = 0, undrained = 0;
  for (const ConditionSpec& c : fundao.conditions) {
    (c.drainage == kernel::Drainage::kDrained ? drained : undrained) += 1;
  }
  CHECK(drained == 9);
  CHECK(undrained == 4);
  const CalibrationJob twin =
      LoadCalibrationJob(kSourceDir + "/experiments/table2/twin_table2.json");
  CHECK(twin.reference == ReferenceKind::kSynthetic);
  CHECK(twin.conditions.size() == 6);
  CHECK(twin.synthetic.values[3] == 5000.0);
}

// Every evaluation the job can spend, so the progress line's remaining-time estimate is an upper
// bound.
TEST_CASE("the evaluation budget counts both optimiser phases and the identifiability runs",
          "[calibrate][calibration_config]") {
  json document = TwinJob();  // friction and kn free
  document["optimizer"] = {{"global_algorithm", "direct-l"},
                           {"global_max_evaluations", 40},
                           {"local_algorithm", "bobyqa"},
                           {"max_evaluations", 150}};
  document["identifiability"] = {{"scatter_seeds", {2, 3, 4}},
                                 {"better_neighbour_continuations", 0}};
  // The last 1: the twin's truth, scored with the calibration's packings.
  CHECK(EvaluationBudget(ParseCalibrationJob(document, kSourceDir)) == 40 + 150 + 2 * 2 + 3 + 1);
  // Each continuation from a better finite-difference point: a local phase and its differences.
  document["identifiability"].erase("better_neighbour_continuations");  // default 2
  CHECK(EvaluationBudget(ParseCalibrationJob(document, kSourceDir)) ==
        40 + 150 + 2 * 2 + 3 + 2 * (150 + 2 * 2) + 1);
  document["identifiability"] = {{"enabled", false}};
  CHECK(EvaluationBudget(ParseCalibrationJob(document, kSourceDir)) == 190 + 1);
  document["optimizer"].erase("global_algorithm");
  CHECK(EvaluationBudget(ParseCalibrationJob(document, kSourceDir)) == 150 + 1);
  document["synthetic_reference"]["score_truth"] = false;
  CHECK(EvaluationBudget(ParseCalibrationJob(document, kSourceDir)) == 150);
}

// The progress lines name the search's budget (what the optimizer section asks for) apart from
// what the method adds after it: a 24-evaluation search with identifiability once read "at most
// 104 in all", as if the job's max_evaluations were not kept.
TEST_CASE("the evaluation budget splits into the search's and what the method adds",
          "[calibrate][calibration_config]") {
  json document = TwinJob();  // friction and kn free; a twin, its truth scored
  document["optimizer"] = {{"local_algorithm", "bobyqa"}, {"max_evaluations", 24}};
  document["identifiability"] = {{"scatter_seeds", {2, 3, 4}},
                                 {"better_neighbour_continuations", 2}};
  EvaluationBudgetParts parts = SplitEvaluationBudget(ParseCalibrationJob(document, kSourceDir));
  CHECK(parts.search == 24);
  CHECK(parts.finite_differences == 4);
  CHECK(parts.scatter == 3);
  CHECK(parts.continuations == 2);
  CHECK(parts.per_continuation == 24 + 4);
  CHECK(parts.truth == 1);
  CHECK(parts.Added() == 4 + 3 + 2 * 28 + 1);
  CHECK(parts.Total() == EvaluationBudget(ParseCalibrationJob(document, kSourceDir)));
  CHECK(AddedEvaluationsText(parts) ==
        "4 finite-difference points, 3 scatter packings, up to 2 continuations of up to 28 "
        "evaluations each (a local search and its finite differences), 1 run of the true "
        "parameters");
  document["identifiability"] = {{"scatter_seeds", {2}}, {"better_neighbour_continuations", 1}};
  parts = SplitEvaluationBudget(ParseCalibrationJob(document, kSourceDir));
  CHECK(AddedEvaluationsText(parts) ==
        "4 finite-difference points, 1 scatter packing, up to 1 continuation of up to 28 "
        "evaluations (a local search and its finite differences), 1 run of the true parameters");
  // Nothing added: the search's budget is the whole.
  document["identifiability"] = {{"enabled", false}};
  document["synthetic_reference"]["score_truth"] = false;
  parts = SplitEvaluationBudget(ParseCalibrationJob(document, kSourceDir));
  CHECK(parts.Added() == 0);
  CHECK(parts.Total() == 24);
  CHECK(AddedEvaluationsText(parts).empty());
}

TEST_CASE("durations and parameter values on progress lines", "[calibrate][calibration_config]") {
  CHECK(DurationText(40.4) == "40 s");
  CHECK(DurationText(720.0) == "12 min");
  CHECK(DurationText(3.4 * 3600.0) == "3.4 h");
  // Parameters to 4 significant digits, without an exponent where one is not needed.
  CHECK(ProgressValue(0.512345) == "0.5123");
  CHECK(ProgressValue(0.05087) == "0.05087");
  CHECK(ProgressValue(1.5) == "1.500");
  CHECK(ProgressValue(20000.0) == "20000");
  CHECK(ProgressValue(123456.7) == "123500");
  CHECK(ProgressValue(-2.25e-4) == "-2.250e-04");
  CHECK(ProgressValue(1.2346e8) == "1.235e+08");
  CHECK(ProgressValue(0.0) == "0");
}

TEST_CASE("the porosity tolerance enters the fingerprint unless it is the older jobs' one",
          "[calibrate][calibration_config]") {
  json job = TwinJob();
  job["simulation"]["sample"]["porosity_tolerance"] = kPorosityToleranceOfOlderJobs;
  const CalibrationJob older = ParseCalibrationJob(job, kSourceDir);
  CHECK(older.resolved["simulation"]["sample"]["porosity_tolerance"] ==
        kPorosityToleranceOfOlderJobs);
  job["simulation"]["sample"]["porosity_tolerance"] = 0.0005;
  const CalibrationJob tighter = ParseCalibrationJob(job, kSourceDir);
  CHECK(tighter.simulation.base.sample.porosity_tolerance == 0.0005);
  CHECK(tighter.fingerprint != older.fingerprint);
  job["simulation"]["sample"]["porosity_tolerance"] = 0.1;
  CHECK(ErrorOf(job) == "simulation.sample.porosity_tolerance = 0.1: must be in [1e-05, 0.05]");
}

// The committed calibration results keep their summaries (calibration.json, which records the
// job's fingerprint, and resolved.json), not their journals (experiments/README.md, "The jobs").
// Every such folder's resolved job must still parse, and the fingerprint says whether today's
// code would make that run: it must match today's exactly for the folders experiments/README.md
// calls current, and differ for the others, which earlier pipelines made. When a change moves
// the fingerprint of a current folder, this fails: mark the folder as earlier in the README and
// take it off this list.
const std::set<std::string> kCurrentResultFolders = {"table2/results/twin_table2",
                                                     "table2/results/twin_table2_four_packings",
                                                     "kfs/results/all_25",
                                                     "kfs/results/all_25_power_law",
                                                     "kfs/results/all_25_power_law_25mm",
                                                     "kfs/results/power_law_fit_50_400",
                                                     "fundao/results/drained_hertz"};

TEST_CASE(
    "the committed calibration results' jobs parse, and only the current ones fingerprint "
    "as today's code",
    "[calibrate][calibration_config]") {
  namespace fs = std::filesystem;
  const fs::path experiments = fs::path(kSourceDir) / "experiments";
  int folders = 0, current = 0;
  for (const char* experiment : {"table2", "fundao", "kfs"}) {
    for (const fs::directory_entry& entry :
         fs::directory_iterator(experiments / experiment / "results")) {
      const fs::path calibration = entry.path() / "calibration.json";
      const fs::path resolved = entry.path() / "resolved.json";
      if (!fs::exists(calibration) || !fs::exists(resolved)) continue;
      // A prediction's resolved job fixes every parameter: `predict` reads it, not `calibrate`.
      if (fs::exists(entry.path() / "prediction_table.csv")) continue;
      const std::string name = fs::relative(entry.path(), experiments).generic_string();
      INFO(name);
      std::ifstream calibration_in(calibration), resolved_in(resolved);
      const std::string fingerprint = json::parse(calibration_in).at("fingerprint");
      json job = json::parse(resolved_in);
      // The resolved job records each lab file's content hash; the parser computes it again.
      for (json& condition : job["conditions"]) condition.erase("lab_content_fnv1a64");
      // Written before the key existed, a resolved job lacks it and meant the older tolerance.
      json& sample = job["simulation"]["sample"];
      if (!sample.contains("porosity_tolerance")) {
        sample["porosity_tolerance"] = kPorosityToleranceOfOlderJobs;
      }
      // Lab paths in a resolved job are relative to the job file's folder, two levels up.
      const std::string job_folder = entry.path().parent_path().parent_path().string();
      const std::string today = ParseCalibrationJob(job, job_folder).fingerprint;
      if (kCurrentResultFolders.count(name) != 0) {
        CHECK(fingerprint == today);
        ++current;
      } else {
        CHECK(fingerprint != today);
      }
      ++folders;
    }
  }
  CHECK(current == static_cast<int>(kCurrentResultFolders.size()));
  CHECK(folders >= 4);  // the two twins, Fundão, KFS
}

// A table's rows (testing::CsvRows) read from its file.
std::vector<std::map<std::string, std::string>> TableRows(const std::filesystem::path& path) {
  return testing::CsvRows(testing::ReadText(path));
}

// A current folder's curves (fit/<condition>/comparison.csv, where it keeps them; what its figures
// and model-limit reports read) are the evaluation of its fit table: the simulated deviator's
// largest value on the comparison grid is the table's simulated peak, within 3 % (the grid's 0.3 %
// strain spacing near a peak). A best point simulated again on other packings misses by 5-10 %.
TEST_CASE("the current result folders' curves are the evaluation of their fit tables",
          "[calibrate][calibration_config]") {
  namespace fs = std::filesystem;
  const fs::path experiments = fs::path(kSourceDir) / "experiments";
  int folders = 0;
  for (const std::string& name : kCurrentResultFolders) {
    const fs::path folder = experiments / name;
    if (!fs::exists(folder / "fit")) continue;  // a folder that keeps no curves
    ++folders;
    int compared = 0;
    for (const auto& row : TableRows(folder / "fit_table.csv")) {
      const fs::path comparison = folder / "fit" / row.at("condition") / "comparison.csv";
      if (row.at("sim_peak_deviator_kPa").empty() || !fs::exists(comparison)) continue;
      INFO(name << " " << row.at("condition"));
      double largest = -1e300;
      for (const auto& point : TableRows(comparison)) {
        if (!point.at("sim_deviator_kPa").empty()) {
          largest = std::max(largest, std::stod(point.at("sim_deviator_kPa")));
        }
      }
      const double peak = std::stod(row.at("sim_peak_deviator_kPa"));
      CHECK(std::fabs(largest - peak) <= 0.03 * std::fabs(peak));
      ++compared;
    }
    INFO(name);
    CHECK(compared >= 1);
  }
  CHECK(folders >= 3);  // the KFS power-law fits, the Fundao fit
}

}  // namespace
}  // namespace triaxcal::calibrate
