// Cross-code verification: triaxcal shears a sample LIGGGHTS 3.8.0 made and consolidated at
// 100 kPa (data/verification/liggghts-iso-100kPa/) with LIGGGHTS' contact parameters, through the
// built executable and the shipped job (experiments/verification/liggghts_100kPa.json), and must
// find LIGGGHTS' peak deviator. About 15 s on 2 cores (9,025 spheres, 37,000 steps to 8 %).
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {

TEST_CASE("the LIGGGHTS packing consolidated at 100 kPa peaks where LIGGGHTS' does",
          "[calibrate][verification]") {
  namespace fs = std::filesystem;
  testing::TempDir dir("verification");
  const std::string job =
      std::string(TRIAXCAL_SOURCE_DIR) + "/experiments/verification/liggghts_100kPa.json";
  const fs::path out = dir.path() / "out";
  const testing::Outcome run =
      testing::RunTriaxcal(dir, "run " + job + " --out " + out.string() + " --threads 2 --quiet");
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const nlohmann::json summary = nlohmann::json::parse(testing::ReadText(out / "summary.json"));
  REQUIRE(summary["status"] == "completed");
  CHECK(summary["particles"] == 9025);
  // LIGGGHTS' drained curve of the same state (liggghts_curve_100kPa.csv): peak q = 133.3 kPa.
  // Reading the packing drops the contacts' shear history and triaxcal damps locally where
  // LIGGGHTS used dashpots, so the peaks agree to a few percent, not to round-off
  // (data/verification/liggghts-iso-100kPa/README.md); 5 % is the agreement asked of the port.
  constexpr double kLiggghtsPeakKPa = 133.3;
  constexpr double kPeakTolerance = 0.05;
  const double peak = summary["peak_deviator_kPa"].get<double>();
  CHECK(std::fabs(peak - kLiggghtsPeakKPa) <= kPeakTolerance * kLiggghtsPeakKPa);
  // The peak lies inside the sheared range, not at its end: the curve passed it.
  CHECK(summary["axial_strain_at_peak_pct"].get<double>() < 7.0);
}

}  // namespace triaxcal::calibrate
