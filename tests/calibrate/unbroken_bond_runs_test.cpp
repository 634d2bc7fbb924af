// A candidate that differs from a simulated one only by stronger bonds, where no bond broke,
// takes that candidate's runs instead of running them (calibrate/fit/unbroken_bond_runs.h). The
// claim it rests on is that such runs are the same bit for bit: checked here by running them
// after all (a job resumed from a journal cut just before the repeating record has no runs in
// memory to take, so it simulates the candidate), and the rule's edges on hand-made candidates.
#include "calibrate/fit/unbroken_bond_runs.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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

SimulatedCondition Completed(long broken_tensile = 0, long broken_shear = 0) {
  SimulatedCondition c;
  c.result.status = kernel::TriaxialStatus::kCompleted;
  c.result.shear_steps = 1000;
  c.result.shear_wall_time_s = 2.0;
  c.bonds.bonds_installed = 100;
  c.bonds.broken_tensile = broken_tensile;
  c.bonds.broken_shear = broken_shear;
  return c;
}

// A tiny bonded twin: 2 drained conditions x 2 packings with bonds far stronger than any contact
// force (about 1 N here), friction and the bond strength free, Levenberg-Marquardt (each
// Jacobian has a bond column), then identifiability (a stronger and a weaker bond neighbour).
json TinyBondedTwin() {
  return json::parse(R"({
    "simulation": {
      "sample": {"diameter_mm": 12, "height_mm": 24, "seed": 1, "porosity_tolerance": 0.005},
      "test": {"axial_strain_end_pct": 2, "measurement_radius_mm": 5}
    },
    "densities": [{"name": "n044", "porosity": 0.44}],
    "conditions": [{"confining_kPa": 100, "drainage": "drained"},
                   {"confining_kPa": 200, "drainage": "drained"}],
    "synthetic_reference": {"seed": 7, "parameters": {"friction": 0.5, "bond_tensile_N": 5000}},
    "parameters": {"friction": {"initial": 0.35, "lower": 0.1, "upper": 1.0},
                   "bond_tensile_N": {"initial": 1000, "lower": 100, "upper": 100000,
                                      "log": true}},
    "objective": {"packing_seeds": [1, 2]},
    "optimizer": {"local_algorithm": "levenberg-marquardt", "max_evaluations": 4},
    "identifiability": {"scatter_seeds": [], "better_neighbour_continuations": 0}
  })");
}

// A record's conditions without what says how they were obtained (time, steps, attempts, the
// packings' provenance): what remains is what the runs computed.
json Computed(const JournalRecord& record) {
  json conditions = record.payload["conditions"];
  for (json& c : conditions) {
    for (const char* key : {"wall_time_s", "preparation_wall_time_s", "consolidation_wall_time_s",
                            "shear_wall_time_s", "preparation_steps", "consolidation_steps",
                            "shear_steps", "preparation_attempts", "preparations"}) {
      c.erase(key);
    }
  }
  return conditions;
}

double Bond(const JournalRecord& record) {
  return record.payload["parameters"][kBondTensileName].get<double>();
}

}  // namespace

TEST_CASE("stronger bonds repeat the runs of a candidate whose bonds never broke",
          "[calibrate][calibration]") {
  UnbrokenBondRuns runs(kBondTensileIndex);
  const std::vector<std::uint64_t> seeds = {1, 2};
  // friction, kn, kn/ks, bond tensile N, porosity
  const std::vector<double> centre = {0.5, 6e4, 1.33, 1000.0, 0.40};
  runs.Remember(3, centre, seeds, {Completed(), Completed()});
  auto with_bond = [&](double bond) {
    std::vector<double> v = centre;
    v[kBondTensileIndex] = bond;
    return v;
  };
  SECTION("the same or a stronger bond: the centre's runs, with no cost of their own") {
    for (double bond : {1000.0, 1000.000001, 5e4}) {
      CAPTURE(bond);
      const auto match = runs.Find(with_bond(bond), seeds);
      REQUIRE(match.has_value());
      CHECK(match->record == 3);
      const std::vector<SimulatedCondition> repeated = RepeatedRuns(*match->conditions);
      REQUIRE(repeated.size() == 2);
      CHECK(repeated[0].result.shear_steps == 0);
      CHECK(repeated[0].result.shear_wall_time_s == 0.0);
      CHECK(repeated[0].bonds.bonds_installed == 100);
    }
  }
  SECTION("a weaker bond, another value, other packings: not these runs") {
    CHECK_FALSE(runs.Find(with_bond(999.999), seeds));
    std::vector<double> other = with_bond(2000.0);
    other[0] = 0.5000001;
    CHECK_FALSE(runs.Find(other, seeds));
    other = with_bond(2000.0);
    other[4] = 0.41;  // a density map's porosity is a value like the others
    CHECK_FALSE(runs.Find(other, seeds));
    CHECK_FALSE(runs.Find(with_bond(2000.0), {1}));
  }
  SECTION("a candidate with a broken bond, a failed run or no bonds is not kept") {
    UnbrokenBondRuns none(kBondTensileIndex);
    none.Remember(0, centre, seeds, {Completed(), Completed(1, 0)});
    none.Remember(1, centre, seeds, {Completed(0, 2), Completed()});
    SimulatedCondition failed = Completed();
    failed.result.status = kernel::TriaxialStatus::kUnreachablePorosity;
    none.Remember(2, centre, seeds, {Completed(), failed});
    std::vector<double> unbonded = with_bond(0.0);
    none.Remember(3, unbonded, seeds, {Completed(), Completed()});
    CHECK_FALSE(none.Find(with_bond(5e4), seeds));
    CHECK_FALSE(none.Find(with_bond(10.0), seeds));
  }
}

TEST_CASE("a repeated candidate's runs are the runs it would have made: bit for bit",
          "[calibrate][calibration][twin]") {
  testing::TempDir dir("unbroken_bonds");
  const CalibrationJob job = ParseCalibrationJob(TinyBondedTwin(), dir.path().string());
  const CalibrationResult whole = testing::CalibrateWithDem(job, dir.path() / "whole");
  const std::vector<JournalRecord>& records = whole.records;
  int repeated = -1;  // the first repeating record
  int stronger_neighbours = 0, weaker_neighbours = 0;
  for (const JournalRecord& r : records) {
    CAPTURE(r.index);
    if (!r.payload.contains(kRepeatsRunsOfKey)) continue;
    const JournalRecord& source = records.at(r.payload[kRepeatsRunsOfKey].get<int>());
    CHECK(source.index < r.index);
    CHECK(Bond(r) >= Bond(source));
    CHECK(DoubleBitsHex(r.value) == DoubleBitsHex(source.value));
    CHECK(Computed(r) == Computed(source));
    for (const json& c : r.payload["conditions"]) {
      CHECK(c["bonds_broken_tensile"] == 0);
      CHECK(c["shear_steps"] == 0);  // nothing was run for it
    }
    if (repeated < 0) repeated = r.index;
  }
  // Each Jacobian's bond column repeats its centre; of the identifiability step's two bond
  // neighbours only the stronger one can.
  REQUIRE(repeated > 0);
  for (const JournalRecord& r : records) {
    if (r.payload.value("phase", "") != "identifiability") continue;
    if (Bond(r) == whole.best_values[kBondTensileIndex]) continue;
    const bool stronger = Bond(r) > whole.best_values[kBondTensileIndex];
    (stronger ? stronger_neighbours : weaker_neighbours) += 1;
    CHECK(r.payload.contains(kRepeatsRunsOfKey) == stronger);
  }
  CHECK(stronger_neighbours == 1);
  CHECK(weaker_neighbours == 1);
  CHECK(whole.identifiability.has_value());

  // Cut the journal just before the first repeating record and resume: the job has its
  // source's record but not its runs, so it simulates the candidate, and must get the same.
  const fs::path cut = dir.path() / "cut";
  fs::create_directories(cut);
  fs::copy(dir.path() / "whole" / "reference", cut / "reference", fs::copy_options::recursive);
  fs::copy(dir.path() / "whole" / "packings", cut / "packings", fs::copy_options::recursive);
  {
    std::ifstream in(dir.path() / "whole" / kJournalFile);
    std::ofstream out(cut / kJournalFile);
    std::string line;
    for (int i = 0; i <= repeated && std::getline(in, line); ++i) out << line << "\n";  // header
  }
  const CalibrationResult resumed = testing::CalibrateWithDem(job, cut);
  REQUIRE(resumed.records.size() == records.size());
  const JournalRecord& simulated = resumed.records[repeated];
  CHECK_FALSE(simulated.payload.contains(kRepeatsRunsOfKey));
  long shear_steps = 0;
  for (const json& c : simulated.payload["conditions"]) shear_steps += c["shear_steps"].get<long>();
  CHECK(shear_steps > 0);  // it did run
  CHECK(simulated.x == records[repeated].x);
  CHECK(DoubleBitsHex(simulated.value) == DoubleBitsHex(records[repeated].value));
  CHECK(Computed(simulated) == Computed(records[repeated]));
  CHECK(DoubleBitsHex(resumed.best_objective) == DoubleBitsHex(whole.best_objective));
  CHECK(resumed.best_point == whole.best_point);
}
