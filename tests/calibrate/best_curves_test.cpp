// The best point's curves (fit/, the figures, model_limits) must be the curves of the evaluation
// whose numbers fill fit_table.csv. When best_fit.json does not hold them (a resumed job without
// it, a best point that was a finite difference), the best point is simulated again; records
// journaled after it, such as the identifiability step's porosity differences (same contacts,
// packings searched for other targets), must not change which packing each run takes.
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "calibrate/fit/calibration.h"
#include "calibrate/fit/calibration_config.h"
#include "tests/calibrate/dem_calibration.h"
#include "tests/calibrate/job_fixtures.h"
#include "tests/calibrate/test_support.h"

using namespace triaxcal;
using namespace triaxcal::calibrate;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// The tiny map job with identifiability: its porosity differences are journaled after the
// optimum, with the optimum's contacts.
json TinyMapJobWithDifferences() {
  json job = testing::TinyMapJob();
  job["optimizer"]["max_evaluations"] = 3;
  job["identifiability"] = {{"scatter_seeds", {2, 3}}};
  return job;
}

}  // namespace

TEST_CASE("the best point simulated again has the journaled evaluation's curves",
          "[calibrate][calibration]") {
  testing::TempDir dir("best_curves");
  const CalibrationJob job = ParseCalibrationJob(TinyMapJobWithDifferences(), dir.path().string());
  const fs::path out = dir.path() / "fit";
  const CalibrationResult first = testing::CalibrateWithDem(job, out);
  REQUIRE(first.records.size() > static_cast<std::size_t>(first.best_record) + 4);
  // Resumed without the cache: every evaluation is replayed, the best point simulated again.
  REQUIRE(fs::remove(out / "best_fit.json"));
  const CalibrationResult again = testing::CalibrateWithDem(job, out);
  REQUIRE(again.best_record == first.best_record);
  REQUIRE(again.best_curves.size() == first.best_curves.size());
  for (std::size_t c = 0; c < first.best_curves.size(); ++c) {
    INFO("condition " << c);
    CHECK(again.best_curves[c].curve_csv == first.best_curves[c].curve_csv);
    CHECK(again.best_curves[c].deviator_kPa == first.best_curves[c].deviator_kPa);
  }
}
