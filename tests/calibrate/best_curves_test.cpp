// The best point's curves (fit/, the figures, model_limits) must be the curves of the evaluation
// whose numbers fill fit_table.csv. When best_fit.json does not hold them (a resumed job without
// it, a best point that was a finite difference), the best point is simulated again; records
// journaled after it, such as the identifiability step's porosity differences (same contacts,
// packings searched for other targets), must not change which packing each run takes.
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "calibrate/fit/calibration.h"
#include "calibrate/fit/calibration_config.h"
#include "tests/calibrate/dem_calibration.h"
#include "tests/calibrate/test_support.h"

using namespace triaxcal;
using namespace triaxcal::calibrate;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Two Fundao tests on a 12 x 24 mm sample to 3 %, friction and the map's porosity at e = 0.8
// free: the identifiability step's porosity differences are journaled after the optimum with
// its contacts.
json TinyMapJobWithDifferences() {
  const std::string lab = std::string(TRIAXCAL_SOURCE_DIR) + "/data/lab/fundao/";
  return json::parse(R"({
    "simulation": {"sample": {"diameter_mm": 12, "height_mm": 24, "generation_friction": "auto",
                              "porosity_tolerance": 0.005},
                   "test": {"axial_strain_end_pct": 3, "measurement_radius_mm": 5}},
    "density_map": {"variable": "void_ratio", "reference": 0.8,
                    "porosity_at_reference": {"initial": 0.42, "lower": 0.38, "upper": 0.45},
                    "porosity_slope": 0.5},
    "conditions": [{"lab_metadata": ")" +
                     lab + R"(TX-18.json"},
                   {"lab_metadata": ")" +
                     lab + R"(TX-02.json"}],
    "parameters": {"friction": {"initial": 0.3, "lower": 0.1, "upper": 1.0}},
    "optimizer": {"local_algorithm": "bobyqa", "max_evaluations": 3},
    "identifiability": {"scatter_seeds": [2, 3]}
  })");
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
