// Tests of the physical and practical bounds of job values (calibrate/job/config.h, ValueRange):
// values that overflowed in a unit conversion or ran for ever are refused naming the key, the
// value and the range, in run, sweep and calibration jobs alike; sweep designs, seed lists and
// names have a size; lab metadata and curves have ranges, and magnitudes that suggest another
// unit are warned about; a lab curve the objective cannot use is refused before anything is
// written.
#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "calibrate/fit/calibration_config.h"
#include "calibrate/job/config.h"
#include "calibrate/lab/lab_data.h"
#include "calibrate/study/batch.h"
#include "calibrate/study/sweep.h"
#include "kernel/core/error.h"
#include "tests/calibrate/job_fixtures.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using Catch::Contains;
using nlohmann::json;
using testing::ReadText;
using testing::RunTriaxcal;
using testing::TempDir;

const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;

std::string RunJobError(const std::string& text) {
  try {
    ParseRunConfig(ParseJobText(text));
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

std::string SweepError(const json& document) {
  try {
    PlanSweep(ParseSweepJob(document, "."));
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

std::string CalibrationError(const json& document, const std::string& folder = kSourceDir) {
  try {
    ParseCalibrationJob(document, folder);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

// A copy of tests/data/lab/good.json in `dir` with `changes` applied and, when `curve` is given,
// that text as its curve; returns the metadata's path.
std::string LabFixture(const TempDir& dir, const std::string& name, const json& changes,
                       const std::string& curve = "") {
  json metadata = json::parse(ReadText(fs::path(kSourceDir) / "tests/data/lab/good.json"));
  metadata["curve_file"] = name + ".csv";
  for (const auto& item : changes.items()) metadata[item.key()] = item.value();
  dir.Write(name + ".csv",
            curve.empty() ? ReadText(fs::path(kSourceDir) / "tests/data/lab/good.csv") : curve);
  return dir.Write(name + ".json", metadata.dump(2));
}

}  // namespace

TEST_CASE("values that overflow in a unit conversion or never finish are refused by key",
          "[calibrate][config][bounds]") {
  // Before the ranges: "run at inf kPa" (exit 1 after writing), std::bad_alloc, runs that never
  // ended, and "a bug in calibrate/job/config.cpp" for tiny lengths.
  CHECK(RunJobError(R"({"test": {"confining_kPa": 1e308}})") ==
        "test.confining_kPa = 1e+308: must be in [0.001, 1000000]");
  CHECK(RunJobError(R"({"test": {"confining_kPa": [100, 1e30]}})") ==
        "test.confining_kPa[1] = 1e+30: must be in [0.001, 1000000]");
  CHECK(RunJobError(R"({"contact": {"kn_N_per_m": 1e300}})") ==
        "contact.kn_N_per_m = 1e+300: must be in [1, 1e+12]");
  CHECK(RunJobError(R"({"walls": {"kn_N_per_m": 1e300}})") ==
        "walls.kn_N_per_m = 1e+300: must be in [1, 1e+12]");
  CHECK(RunJobError(R"({"contact": {"kn_over_ks": 1e308}})") ==
        "contact.kn_over_ks = 1e+308: must be in [0.01, 100]");
  CHECK(RunJobError(R"({"sample": {"particle_density_kg_m3": 1e308}})") ==
        "sample.particle_density_kg_m3 = 1e+308: must be in [1, 1e+10]");
  CHECK(RunJobError(R"({"contact": {"model": "hertz", "shear_modulus_MPa": 1e308}})") ==
        "contact.shear_modulus_MPa = 1e+308: must be in [0.001, 1000000]");
  CHECK(RunJobError(R"({"contact": {"bond_tensile_N": 1e308, "bond_shear_N": 1}})") ==
        "contact.bond_tensile_N = 1e+308: must be in [0, 1e+12]");
  CHECK(RunJobError(R"({"contact": {"friction": 1e308}})") ==
        "contact.friction = 1e+308: must be in [0, 10]");
  CHECK(RunJobError(R"({"test": {"axial_strain_rate_per_s": 1e308}})") ==
        "test.axial_strain_rate_per_s = 1e+308: must be in (0, 10000]");
  CHECK(RunJobError(R"({"engine": {"skin_mm": 1e308}})") ==
        "engine.skin_mm = 1e+308: must be in [0.001, sample.radius_max_mm = 1.41]");
  CHECK(RunJobError(R"({"contact": {"bond_gap_mm": 2}})") ==
        "contact.bond_gap_mm = 2: must be in [0, sample.radius_max_mm = 1.41]");
  CHECK(RunJobError(R"({"engine": {"time_step_s": 1e308}})") ==
        "engine.time_step_s = 1e+308: must be <= 1.075917447e-05 s, sqrt(m / kn) of the lightest "
        "sphere on its stiffest contact (0 = safety x critical step)");
  CHECK(RunJobError(R"({"test": {"measurement_radius_mm": 1e-4}})") ==
        "test.measurement_radius_mm = 0.0001: must be in [0.001, 10000]");
  CHECK(RunJobError(R"({"sample": {"packing_file": "p.csv", "packing_format": "csv",
      "packing_walls": {"lateral_radius_mm": 10, "bottom_z_mm": -1e300, "top_z_mm": 1}}})") ==
        "sample.packing_walls.bottom_z_mm = -1e+300: must be in [-10000, 10000]");
  // A subnormal number is refused wherever a number is read: it rounds to 0 in a conversion.
  for (const char* job :
       {R"({"engine": {"skin_mm": 5e-324}})", R"({"walls": {"friction": 5e-324}})",
        R"({"contact": {"kn_over_ks": 5e-324}})", R"({"sample": {"radius_min_mm": 5e-324}})",
        R"({"sample": {"particle_density_kg_m3": 5e-324}})",
        R"({"test": {"axial_strain_rate_per_s": 5e-324}})"}) {
    INFO(job);
    CHECK_THAT(RunJobError(job), Contains(" = 5e-324: must be 0 or of magnitude at least "
                                          "2.2e-308 (not subnormal)"));
  }
  CHECK(RunJobError(R"({"walls": {"friction": 0}})").empty());
  // Long lists each entry of which is a run.
  std::string pressures = "[";
  for (int i = 1; i <= 101; ++i) pressures += std::to_string(i) + (i < 101 ? "," : "]");
  CHECK_THAT(RunJobError(R"({"test": {"confining_kPa": )" + pressures + "}}"),
             Contains("must be a number or a list of 1 to 100 numbers (one run each)"));
}

TEST_CASE("sweeps: the design's size and every point's values are bounded",
          "[calibrate][sweep][bounds]") {
  const json base = json::parse(
      R"({"sample": {"diameter_mm": 10, "height_mm": 20}, "test": {"measurement_radius_mm": 4}})");
  json grid = {{"base", base}, {"design", {{"type", "grid"}}}, {"parameters", json::array()}};
  for (const char* key : {"contact.friction", "sample.porosity", "contact.kn_over_ks"}) {
    grid["parameters"].push_back({{"key", key}, {"min", 0.3}, {"max", 0.6}, {"levels", 1000}});
  }
  grid["parameters"][2]["min"] = 1.0;
  grid["parameters"][2]["max"] = 3.0;
  // Before the bound the 1e9 points were made in memory before anything else happened.
  CHECK(SweepError(grid) ==
        "design.type = \"grid\": 1000 x 1000 x 1000 values make 1e+09 points; a sweep has at "
        "most 10000 (each point is a run)");
  json morris = {{"base", base},
                 {"design", {{"type", "morris"}, {"trajectories", 5000}}},
                 {"parameters", grid["parameters"]}};
  for (json& p : morris["parameters"]) p.erase("levels");
  CHECK(SweepError(morris) ==
        "design.type = \"morris\": 5000 trajectories of 4 points make 2e+04 points; a sweep has "
        "at most 10000 (each point is a run)");
  json values = {{"base", base},
                 {"design", {{"type", "oat"}}},
                 {"parameters", {{{"key", "contact.friction"}, {"values", json::array()}}}}};
  for (int i = 0; i < 10001; ++i) values["parameters"][0]["values"].push_back(0.1 + 1e-5 * i);
  CHECK_THAT(SweepError(values), Contains("parameters[0].values = [0.1,") &&
                                     Contains(": must be a list of 1 to 10000 numbers"));
  // A log-scaled range reaching down to 1e-300 is read; its first point is refused by the
  // key's own range, with the point named.
  json log = {{"base", base},
              {"design", {{"type", "grid"}}},
              {"parameters",
               {{{"key", "contact.kn_N_per_m"},
                 {"min", 1e-300},
                 {"max", 1e5},
                 {"levels", 3},
                 {"scale", "log"}}}}};
  CHECK(SweepError(log) ==
        "point 0 (kn_N_per_m = 1e-300): base.contact.kn_N_per_m = 1e-300: must be in [1, 1e+12]");
  log["parameters"][0]["min"] = 5e-324;
  CHECK(SweepError(log) ==
        "parameters[0].min = 5e-324: must be 0 or of magnitude at least 2.2e-308 (not "
        "subnormal)");
}

TEST_CASE("calibrations: parameter bounds, seed lists and names are bounded",
          "[calibrate][calibration_config][bounds]") {
  json job = testing::TwinJob();
  job["parameters"]["kn_N_per_m"] = {
      {"initial", 1e4}, {"lower", 1e-300}, {"upper", 1e5}, {"log", true}};
  CHECK(CalibrationError(job) == "parameters.kn_N_per_m.lower = 1e-300: must be in [1, 1e+12]");
  job["parameters"]["kn_N_per_m"]["lower"] = 5e-324;
  CHECK_THAT(CalibrationError(job), Contains("parameters.kn_N_per_m.lower = 5e-324: must be 0 or "
                                             "of magnitude at least 2.2e-308"));
  job = testing::TwinJob();
  job["parameters"]["kn_over_ks"] = {{"initial", 2}, {"lower", 1}, {"upper", 1e308}};
  CHECK(CalibrationError(job) == "parameters.kn_over_ks.upper = 1e+308: must be in [0.01, 100]");

  job = testing::TwinJob();
  job["identifiability"]["scatter_seeds"] = json::array();
  for (int seed = 100; seed < 117; ++seed) job["identifiability"]["scatter_seeds"].push_back(seed);
  CHECK_THAT(CalibrationError(job),
             Contains("identifiability.scatter_seeds = [100,") &&
                 Contains("must be a list of at most 16 packing seeds ([] = no scatter estimate)"));

  job = testing::TwinJob();
  job["conditions"][0]["name"] = std::string(5000, 'n');
  CHECK_THAT(CalibrationError(job), Contains("conditions[0].name = \"nnn") &&
                                        Contains("... (5002 characters)") &&
                                        Contains("must be a name of 1 to 100 letters"));
  job = testing::TwinJob();
  job["conditions"][0]["confining_kPa"] = 1e308;
  CHECK(CalibrationError(job) ==
        "conditions[0].confining_kPa = 1e+308: must be in [0.001, 1000000]");
}

TEST_CASE("batch lists: a job name longer than 100 characters is refused by key",
          "[calibrate][batch][bounds]") {
  // Before: exit 1 with a file-system error ("File name too long") once the batch ran.
  auto error_of = [](const json& document) -> std::string {
    try {
      ParseBatchJobs(document, ".");
    } catch (const ConfigError& error) {
      return error.what();
    }
    return "";
  };
  CHECK_THAT(error_of({{"jobs",
                        {{{"kind", "run"}, {"job", "a.json"}, {"name", std::string(5000, 'n')}}}}}),
             Contains("jobs[0].name = \"nnn") && Contains("... (5002 characters)") &&
                 Contains("must be a folder name of 1 to 100 letters"));
  CHECK_THAT(error_of({{"jobs", {{{"kind", "run"}, {"job", std::string(5000, 'j') + ".json"}}}}}),
             Contains("(give one: the job file's stem is not)"));
  CHECK(
      error_of({{"jobs", {{{"kind", "run"}, {"job", "a.json"}, {"name", std::string(100, 'n')}}}}})
          .empty());
}

TEST_CASE("lab data: values outside their ranges are refused naming file, line and key",
          "[calibrate][lab_data][bounds]") {
  TempDir dir("lab_ranges");
  CHECK_THROWS_WITH(
      LoadLabTest(LabFixture(dir, "c308", {{"confining_kPa", 1e308}})),
      Contains("c308.json:") && Contains(": confining_kPa = 1e+308: must be in [0.001, 1000000]"));
  CHECK_THROWS_WITH(LoadLabTest(LabFixture(dir, "e0", {{"void_ratio_initial", 50}})),
                    Contains("void_ratio_initial = 50: must be in (0, 10]"));
  CHECK_THROWS_WITH(LoadLabTest(LabFixture(dir, "tiny", {{"void_ratio_initial", 5e-324}})),
                    Contains("void_ratio_initial = 5e-324: must be 0 or of magnitude at least "
                             "2.2e-308 (not subnormal)"));
  CHECK_THROWS_WITH(
      LoadLabTest(LabFixture(dir, "q308", json::object(),
                             "axial_strain_pct,deviator_kPa,volumetric_strain_pct\n0,0,0\n"
                             "1,1e308,0.1\n")),
      Contains("q308.csv:3: deviator_kPa = '1e308': must be in [-10000000, 10000000]"));
  CHECK_THROWS_WITH(
      LoadLabTest(LabFixture(dir, "e999", json::object(),
                             "axial_strain_pct,deviator_kPa,volumetric_strain_pct\n0,0,0\n"
                             "1e999,10,0.1\n")),
      Contains("e999.csv:3: axial_strain_pct = '1e999': out of range of a double (must be in "
               "[-100, 100])"));
}

TEST_CASE("lab data: magnitudes that suggest another unit are warned about",
          "[calibrate][lab_data][bounds]") {
  TempDir dir("lab_units");
  CHECK(LoadLabTest(LabFixture(dir, "good", json::object())).warnings.empty());
  // Every shipped lab test is free of warnings.
  for (const char* index : {"data/lab/fundao/index.json", "data/lab/kfs/index.json"}) {
    for (const LabTest& test : LoadLabDataSet(kSourceDir + "/" + index)) {
      INFO(test.metadata_path);
      CHECK(test.warnings.empty());
    }
  }
  const LabTest mpa = LoadLabTest(LabFixture(
      dir, "mpa", json::object(),
      "axial_strain_pct,deviator_kPa,volumetric_strain_pct\n0,0,0\n1,0.1,0.1\n10,0.08,0.2\n"));
  REQUIRE(mpa.warnings.size() == 1);
  CHECK_THAT(mpa.warnings[0], Contains("mpa.csv: the peak deviator_kPa 0.1 is 0.001 times "
                                       "confining_kPa = 100") &&
                                  Contains("if the column holds MPa, multiply it by 1000"));
  const LabTest pa = LoadLabTest(LabFixture(
      dir, "pa", json::object(),
      "axial_strain_pct,deviator_kPa,volumetric_strain_pct\n0,0,0\n1,100000,0.1\n10,80000,0.2\n"));
  REQUIRE(pa.warnings.size() == 1);
  CHECK_THAT(pa.warnings[0], Contains("if the column holds Pa, divide it by 1000"));
  const LabTest fraction = LoadLabTest(
      LabFixture(dir, "fraction", json::object(),
                 "axial_strain_pct,deviator_kPa,volumetric_strain_pct\n0,0,0\n0.01,100,0.001\n"
                 "0.2,80,0.002\n"));
  REQUIRE(fraction.warnings.size() == 1);
  CHECK_THAT(fraction.warnings[0],
             Contains("fraction.csv: axial_strain_pct ends at 0.2 % (lab tests run to 10-35 %): "
                      "if the column holds fractions (0.2 for 20 %), multiply it by 100"));
  const LabTest confining = LoadLabTest(LabFixture(dir, "conf", {{"confining_kPa", 0.1}}));
  REQUIRE_FALSE(confining.warnings.empty());
  CHECK_THAT(confining.warnings[0],
             Contains("confining_kPa = 0.1 is below 2 kPa: if it was written in MPa, multiply it "
                      "by 1000"));
}

TEST_CASE(
    "triaxcal calibrate: a lab curve the objective cannot use exits 2 before anything is written",
    "[calibrate][calibrate_command][bounds]") {
  TempDir dir("lab_before_write");
  const std::string negative =
      LabFixture(dir, "negative", json::object(),
                 "axial_strain_pct,deviator_kPa,volumetric_strain_pct\n0,0,0\n1,-5,0\n2,-10,0\n");
  json job = testing::LabJob();
  job["conditions"] = {{{"lab_metadata", negative}}};
  const std::string path = dir.Write("job.json", job.dump(2));
  const fs::path out = dir.path() / "out";
  testing::Outcome o = RunTriaxcal(dir, "calibrate " + path + " --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Contains("conditions[0].lab_metadata: condition 'fixtures_GOOD' (") &&
                        Contains("peak deviator 0 kPa up to 2 %: must be > 0"));
  // Before: resolved.json was written first.
  CHECK_FALSE(fs::exists(out));

  job["conditions"] = {
      {{"lab_metadata", LabFixture(dir, "short", json::object(),
                                   "axial_strain_pct,deviator_kPa,"
                                   "volumetric_strain_pct\n0,0,0\n0.5,40,0.1\n")}}};
  job["objective"] = {{"modulus", "initial_tangent"}, {"initial_tangent_strain_pct", 5}};
  dir.Write("job.json", job.dump(2));
  o = RunTriaxcal(dir, "calibrate " + path + " --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err,
             Contains("conditions[0].lab_metadata: ") &&
                 Contains("strain_range_pct = 5: must be <= 0.5, the measured strain range"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("triaxcal calibrate: a lab unit warning is logged and kept in calibration.json's notes",
          "[calibrate][calibrate_command][bounds]") {
  TempDir dir("lab_warning");
  const std::string mpa = LabFixture(
      dir, "mpa", json::object(),
      "axial_strain_pct,deviator_kPa,volumetric_strain_pct\n0,0,0\n0.2,0.04,0.1\n1,0.1,0.2\n"
      "2,0.08,0.3\n");
  const json job = testing::OneEvaluationCalibrationJob(mpa);
  const std::string path = dir.Write("job.json", job.dump(2));
  const fs::path out = dir.path() / "out";
  const testing::Outcome o =
      RunTriaxcal(dir, "calibrate " + path + " --out " + out.string() + " --threads 1");
  REQUIRE(o.exit_code == 0);
  const std::string warning = "mpa.csv: the peak deviator_kPa 0.1 is 0.001 times confining_kPa";
  CHECK_THAT(o.err, Contains("warning: condition 'fixtures_GOOD': ") && Contains(warning));
  const json summary = json::parse(ReadText(out / "calibration.json"));
  REQUIRE(summary.at("notes").is_array());
  CHECK_THAT(summary.at("notes")[0].get<std::string>(),
             Catch::StartsWith("lab data of condition 'fixtures_GOOD': ") && Contains(warning));
}

}  // namespace triaxcal::calibrate
