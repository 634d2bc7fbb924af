// The finite-difference points of a Levenberg-Marquardt Jacobian and of the identifiability step
// run in one batch (Calibration::Prefetch, DemSimulator::SimulateCandidates) so that they fill
// the cores and MPI ranks. That must not change a number: the same twin calibrated with a
// simulator that can only run one candidate on one packing at a time has the same history, bit
// for bit (objective, parameters, and the preparation each run took).
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "calibrate/fit/calibration.h"
#include "calibrate/fit/calibration_config.h"
#include "calibrate/fit/dem_simulator.h"
#include "calibrate/io/checksum.h"
#include "calibrate/io/journal.h"
#include "tests/calibrate/dem_calibration.h"
#include "tests/calibrate/test_support.h"

using namespace triaxcal;
using namespace triaxcal::calibrate;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// A tiny twin: 2 conditions x 2 packings, friction and kn free, Levenberg-Marquardt (a Jacobian
// of 2 points per iteration), then identifiability (4 finite-difference points, then the optimum
// on 2 other packings for the sample scatter).
json TinyLmTwin() {
  return json::parse(R"({
    "simulation": {
      "sample": {"diameter_mm": 12, "height_mm": 24, "seed": 1, "porosity_tolerance": 0.005},
      "contact": {"bond_tensile_N": 0, "bond_shear_N": 0},
      "test": {"axial_strain_end_pct": 2, "measurement_radius_mm": 5}
    },
    "densities": [{"name": "n044", "porosity": 0.44}],
    "conditions": [{"confining_kPa": 100, "drainage": "drained"},
                   {"confining_kPa": 200, "drainage": "drained"}],
    "synthetic_reference": {"seed": 7, "parameters": {"friction": 0.5, "kn_N_per_m": 60000}},
    "parameters": {"friction": {"initial": 0.35, "lower": 0.1, "upper": 1.0},
                   "kn_N_per_m": {"initial": 40000, "lower": 20000, "upper": 200000,
                                  "log": true}},
    "objective": {"packing_seeds": [1, 2]},
    "optimizer": {"local_algorithm": "levenberg-marquardt", "max_evaluations": 5},
    "identifiability": {"scatter_seeds": [3, 4], "better_neighbour_continuations": 0}
  })");
}

}  // namespace

TEST_CASE("Batched finite-difference points give the history of one candidate at a time",
          "[calibrate][calibration][twin]") {
  testing::TempDir dir("batched");
  const CalibrationJob job = ParseCalibrationJob(TinyLmTwin(), dir.path().string());
  int batches = 0;
  const std::vector<JournalRecord> batched =
      testing::CalibrateWithDem(job, dir.path() / "batched", true, &batches).records;
  CHECK(batches >= 3);  // a Jacobian at least, the finite differences, the scatter packings
  const std::vector<JournalRecord> alone =
      testing::CalibrateWithDem(job, dir.path() / "alone", false).records;
  REQUIRE(batched.size() == alone.size());
  REQUIRE(batched.size() >= 10);  // 5 search evaluations, 4 differences, 2 scatter, the truth
  for (std::size_t i = 0; i < batched.size(); ++i) {
    INFO("record " << i);
    CHECK(batched[i].x == alone[i].x);
    CHECK(batched[i].status == alone[i].status);
    CHECK(DoubleBitsHex(batched[i].value) == DoubleBitsHex(alone[i].value));
    json a = batched[i].payload["conditions"], b = alone[i].payload["conditions"];
    for (json* conditions : {&a, &b}) {
      for (json& c : *conditions) {
        for (const char* timing : {"wall_time_s", "preparation_wall_time_s",
                                   "consolidation_wall_time_s", "shear_wall_time_s"}) {
          c.erase(timing);
        }
      }
    }
    CHECK(a == b);
  }
}
