// Tests of `triaxcal predict` through the real executable and the real DEM: a tiny lab
// calibration with a density map, then its parameters on two lab tests it did not fit, each at
// the porosity the map gives its void ratio; bad input exits 2 naming the file or option, and
// writes nothing.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/calibrate/job_fixtures.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::Outcome;
using testing::ReadText;
using testing::RunTriaxcal;
using testing::TempDir;

const std::string kLab = std::string(TRIAXCAL_SOURCE_DIR) + "/data/lab/fundao/";

// The rows of a table as column -> text, keyed by condition.
std::map<std::string, std::map<std::string, std::string>> Rows(const std::string& csv) {
  std::map<std::string, std::map<std::string, std::string>> rows;
  for (const auto& row : testing::CsvRows(csv)) rows[row.at("condition")] = row;
  return rows;
}

TEST_CASE("triaxcal predict runs a calibration's parameters on lab tests it did not fit",
          "[calibrate][predict]") {
  TempDir dir("predict");
  const std::string calibration = (dir.path() / "calibration").string();
  Outcome o = RunTriaxcal(dir, "calibrate " + dir.Write("job.json", testing::TinyMapJob().dump()) +
                                   " --out " + calibration + " --quiet");
  REQUIRE(o.exit_code == 0);
  const json summary = json::parse(ReadText(fs::path(calibration) / "calibration.json"));
  const double n0 = summary["parameters"]["porosity_at_reference"]["value"];
  const double friction = summary["parameters"]["friction"]["value"];

  // TX-30: e 0.784 (drained 200 kPa), TX-13: e 0.689 (undrained 600 kPa).
  const std::string out = (dir.path() / "prediction").string();
  o = RunTriaxcal(dir, "predict " + calibration + " " + kLab + "TX-30.json " + kLab +
                           "TX-13.json --out " + out + " --quiet");
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  const auto rows = Rows(ReadText(fs::path(out) / "prediction_table.csv"));
  REQUIRE(rows.size() == 2);
  for (const auto& [name, e] :
       {std::pair<std::string, double>{"fundao_TX-30", 0.784}, {"fundao_TX-13", 0.689}}) {
    INFO(name);
    REQUIRE(rows.count(name) == 1);
    const auto& row = rows.at(name);
    CHECK(row.at("reference") == "lab");
    CHECK(row.at("status") == "completed");
    // The map at the test's own void ratio, held within the job's tolerance.
    const double target = std::stod(row.at("porosity_target"));
    CHECK(target == Approx(n0 + 0.5 * (e - 0.8)).epsilon(1e-9));
    CHECK(std::fabs(std::stod(row.at("porosity_consolidated")) - target) <= 0.005);
    CHECK(std::isfinite(std::stod(row.at("sim_peak_deviator_kPa"))));
    CHECK(fs::exists(fs::path(out) / "fit" / name / "curve.csv"));
  }
  // The prediction job holds the calibrated values, fixed.
  const json resolved = json::parse(ReadText(fs::path(out) / "resolved.json"));
  CHECK(resolved["parameters"]["friction"] == json{{"fixed", friction}});
  CHECK(ReadText(fs::path(out) / "prediction_table.csv") ==
        ReadText(fs::path(out) / "fit_table.csv"));

  // A test the map sends out of the preparation's reach (TX-10: e 0.595, a porosity near 0.32)
  // exits 1 naming it; the table still has every test's row.
  const std::string partial = (dir.path() / "partial").string();
  o = RunTriaxcal(dir, "predict " + calibration + " " + kLab + "TX-30.json " + kLab +
                           "TX-10.json --out " + partial + " --quiet");
  CHECK(o.exit_code == 1);
  CHECK_THAT(o.err, Catch::Contains("1 of 2 lab tests could not be run (fundao_TX-10"));
  const auto partial_rows = Rows(ReadText(fs::path(partial) / "prediction_table.csv"));
  REQUIRE(partial_rows.size() == 2);
  CHECK(partial_rows.at("fundao_TX-30").at("status") == "completed");
  CHECK(partial_rows.at("fundao_TX-10").at("status") == "unreachable_porosity");
  // Nothing was prepared for it: no consolidated porosity, rather than a porosity of 0.
  CHECK(partial_rows.at("fundao_TX-10").at("porosity_consolidated").empty());

  // Bad input: exit 2, the file or option named, nothing written.
  const std::string bad_out = (dir.path() / "bad").string();
  o = RunTriaxcal(dir, "predict " + calibration + " " + kLab + "TX-99.json --out " + bad_out);
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Catch::Contains("TX-99.json"));
  o = RunTriaxcal(
      dir, "predict " + calibration + " " + kLab + "TX-30.json --density loose --out " + bad_out);
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Catch::Contains("predict --density loose: the calibration has a density map"));
  o = RunTriaxcal(dir, "predict " + (dir.path() / "none").string() + " " + kLab +
                           "TX-30.json --out " + bad_out);
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Catch::Contains("none/resolved.json: cannot read"));
  o = RunTriaxcal(dir, "predict " + calibration + " --out " + bad_out);
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Catch::Contains("triaxcal predict: lab-files is required"));
  CHECK_FALSE(fs::exists(bad_out));
}

}  // namespace
}  // namespace triaxcal::calibrate
