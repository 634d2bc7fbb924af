// Tests of the several-packings features of a calibration: objective.packing_seeds and
// synthetic_reference.seeds in the job file (defaults, storage, every refusal naming its key, the
// fingerprint), AverageOverPackings on hand-made curves (test fixtures, not simulations), and
// optimizer.local_restarts (validation, a better value than one BOBYQA run that stops early, and
// the local budget never exceeded). No DEM run: everything here takes milliseconds.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "calibrate/fit/calibration.h"
#include "calibrate/fit/calibration_config.h"
#include "calibrate/fit/dem_simulator.h"
#include "calibrate/fit/optimizer.h"
#include "calibrate/fit/packing_average.h"
#include "kernel/core/error.h"
#include "tests/calibrate/job_fixtures.h"

namespace triaxcal::calibrate {
namespace {

using nlohmann::json;

const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;

// --- Job files ----------------------------------------------------------------------------------

using testing::LabJob;
using testing::TwinJob;

json WithPackingSeeds(json job, const json& seeds) {
  job["objective"]["packing_seeds"] = seeds;
  return job;
}

// The message ParseCalibrationJob throws for `job`, or "" when it parses.
std::string ErrorOf(const json& job) {
  try {
    ParseCalibrationJob(job, kSourceDir);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

// --- Hand-made simulation results ---------------------------------------------------------------

// Every value below is a small multiple of a power of two, so sums, halvings and interpolations
// at t = 0.25, 0.5, 0.75 are exact in binary floating point: the averaging tests compare with ==,
// and any difference is an error of the averaging, not round-off.

// Axial strains on a grid of 1/64 (~1.6 %), exact in binary.
constexpr double kStrainStep = 1.0 / 64.0;

// A curve row at strain index i whose every column is a distinct, exactly representable
// function of `level`, so that a column mixed up with another or left out shows.
kernel::CurvePoint Row(int i, double level) {
  kernel::CurvePoint p;
  p.step = 100 * i;
  p.axial_strain = i * kStrainStep;
  p.axial_stress = 1.0e5 + 2.0 * level;
  p.radial_stress = 1.0e5 + 0.5 * level;
  p.deviator = 1.5 * level;
  p.mean_effective = 1.0e5 + level;
  p.volumetric_strain = level / 1024.0;
  p.excess_pore_pressure = -0.25 * level;
  p.coordination_number = 4.0 + level / 256.0;
  p.porosity = 0.375 + level / 65536.0;
  p.inertial_number = level / 1048576.0;
  p.force_ratio = level / 4096.0;
  p.bonds_intact = 100;
  p.bonds_broken_tensile = 0;
  p.bonds_broken_shear = 0;
  return p;
}

// A completed condition with rows at the given strain indices and deviator levels.
SimulatedCondition Completed(const std::vector<int>& strain_index,
                             const std::vector<double>& level) {
  SimulatedCondition s;
  s.result.status = kernel::TriaxialStatus::kCompleted;
  s.result.message = "completed";
  for (std::size_t k = 0; k < strain_index.size(); ++k) {
    s.result.curve.push_back(Row(strain_index[k], level[k]));
  }
  return s;
}

SimulatedCondition Failed(kernel::TriaxialStatus status, const std::string& message) {
  SimulatedCondition s;
  s.result.status = status;
  s.result.message = message;
  s.result.curve.push_back(Row(0, 0.0));
  return s;
}

// Checks every averaged column of `got` against the row Row(i, level) would have.
void CheckRow(const kernel::CurvePoint& got, int i, double level) {
  const kernel::CurvePoint want = Row(i, level);
  CAPTURE(i, level);
  CHECK(got.axial_strain == want.axial_strain);
  CHECK(got.axial_stress == want.axial_stress);
  CHECK(got.radial_stress == want.radial_stress);
  CHECK(got.deviator == want.deviator);
  CHECK(got.mean_effective == want.mean_effective);
  CHECK(got.volumetric_strain == want.volumetric_strain);
  CHECK(got.excess_pore_pressure == want.excess_pore_pressure);
  CHECK(got.coordination_number == want.coordination_number);
  CHECK(got.porosity == want.porosity);
  CHECK(got.inertial_number == want.inertial_number);
  CHECK(got.force_ratio == want.force_ratio);
}

// --- Optimiser fixtures -------------------------------------------------------------------------

// Rosenbrock's curved valley on the unit box: x = 0.5 + u / 4 maps [0, 1]^2 to [-2, 2]^2 and the
// minimum 0 sits at u = (0.5, 0.75) (x = (1, 1)), far from the start u = (0.2, 0.75)
// (x = (-1.2, 1), the customary start on the far side of the valley).
double UnitRosenbrock(const std::vector<double>& u) {
  const double x0 = 4.0 * u[0] - 2.0, x1 = 4.0 * u[1] - 2.0;
  const double a = x1 - x0 * x0;
  const double b = 1.0 - x0;
  return 100.0 * a * a + b * b;
}
const std::vector<double> kUnitLower = {0.0, 0.0};
const std::vector<double> kUnitUpper = {1.0, 1.0};
const std::vector<double> kUnitStart = {0.2, 0.75};

// BOBYQA with a loose f tolerance: an iteration that changes f by less than 1 % ends the phase,
// which on the slow creep along the valley floor happens long before the minimum (like a DEM
// objective whose roughness stops the trust region early).
OptimizerOptions LooseBobyqa(int budget, int restarts) {
  OptimizerOptions options;
  options.local_algorithm = OptimizerAlgorithm::kBobyqa;
  options.max_evaluations = budget;
  options.relative_x_tolerance = 0.0;
  options.absolute_x_tolerance = 0.0;
  options.relative_f_tolerance = 1e-2;
  options.local_restarts = restarts;
  return options;
}

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

// === objective.packing_seeds ====================================================================

TEST_CASE("objective.packing_seeds defaults to the sample seed and keeps a given list in order",
          "[calibrate][packing_seeds]") {
  const CalibrationJob plain = ParseCalibrationJob(TwinJob(), kSourceDir);
  CHECK(plain.packing_seeds == std::vector<std::uint64_t>{plain.simulation.base.sample.seed});
  // The default follows the sample seed, not a constant.
  json job = TwinJob();
  job["simulation"]["sample"]["seed"] = 3;
  CHECK(ParseCalibrationJob(job, kSourceDir).packing_seeds == std::vector<std::uint64_t>{3});

  const CalibrationJob listed =
      ParseCalibrationJob(WithPackingSeeds(TwinJob(), {5, 1, 12}), kSourceDir);
  CHECK(listed.packing_seeds == std::vector<std::uint64_t>({5, 1, 12}));
  CHECK(listed.resolved["objective"]["packing_seeds"] == json({5, 1, 12}));
  // The sample seed need not be among them.
  CHECK(ParseCalibrationJob(WithPackingSeeds(TwinJob(), json::array({2})), kSourceDir)
            .packing_seeds == std::vector<std::uint64_t>{2});
  // 16 seeds is the largest list allowed.
  json sixteen = json::array();
  for (int seed = 100; seed < 116; ++seed) sixteen.push_back(seed);
  CHECK(
      ParseCalibrationJob(WithPackingSeeds(TwinJob(), sixteen), kSourceDir).packing_seeds.size() ==
      16);
  // A lab job has no reference seeds to avoid.
  CHECK(ParseCalibrationJob(WithPackingSeeds(LabJob(), {7, 8}), kSourceDir).packing_seeds ==
        std::vector<std::uint64_t>({7, 8}));
}

TEST_CASE("bad objective.packing_seeds are rejected naming the key, the value and the rule",
          "[calibrate][packing_seeds]") {
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), 3))
            .find("objective.packing_seeds = 3: must be a list of 1 to 16 packing seeds") == 0);
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), json::array()))
            .find("objective.packing_seeds = []: must be a list of 1 to 16 packing seeds") == 0);
  json seventeen = json::array();
  for (int seed = 100; seed < 117; ++seed) seventeen.push_back(seed);
  CHECK(
      ErrorOf(WithPackingSeeds(TwinJob(), seventeen)).find("objective.packing_seeds = [100,101,") ==
      0);
  CHECK_THAT(ErrorOf(WithPackingSeeds(TwinJob(), seventeen)),
             Catch::Contains("must be a list of 1 to 16 packing seeds"));
  // Items: parsed from text, as a job file is (unsigned and signed JSON integers differ).
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), json::parse("[1, -2]"))) ==
        "objective.packing_seeds[1] = -2: must be an integer >= 0");
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), json::parse("[1, 2.5]"))) ==
        "objective.packing_seeds[1] = 2.5: must be an integer >= 0");
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), json::parse(R"([1, 2, "3"])"))) ==
        "objective.packing_seeds[2] = \"3\": must be an integer >= 0");
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), json::parse("[4, 1, 4]"))) ==
        "objective.packing_seeds[2] = 4: repeats another seed");
  // An integral float reads as the integer, as `simulation.sample.seed` = 7.0 does.
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), json::parse("[4, 1, 4.0]"))) ==
        "objective.packing_seeds[2] = 4: repeats another seed");
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), json::parse("[1, 7.0]")))
            .find("objective.packing_seeds[1] = 7: must differ") == 0);
  // The twin's reference seed is 7: the calibration must not share its packing.
  CHECK(ErrorOf(WithPackingSeeds(TwinJob(), json::parse("[1, 7]")))
            .find("objective.packing_seeds[1] = 7: must differ from synthetic_reference's "
                  "seeds") == 0);
  json several = TwinJob();
  several["synthetic_reference"].erase("seed");
  several["synthetic_reference"]["seeds"] = {7, 8};
  CHECK(ErrorOf(WithPackingSeeds(several, json::parse("[1, 2, 8]")))
            .find("objective.packing_seeds[2] = 8: must differ from synthetic_reference's") == 0);
}

TEST_CASE("packing_seeds equal to the sample seed keep the fingerprint of a job without them",
          "[calibrate][packing_seeds]") {
  const CalibrationJob plain = ParseCalibrationJob(TwinJob(), kSourceDir);
  const std::uint64_t sample_seed = plain.simulation.base.sample.seed;
  CHECK(ParseCalibrationJob(WithPackingSeeds(TwinJob(), json::array({sample_seed})), kSourceDir)
            .fingerprint == plain.fingerprint);
  // Other packings change every evaluation: the journal must not be resumed.
  CHECK(
      ParseCalibrationJob(WithPackingSeeds(TwinJob(), {sample_seed, 2}), kSourceDir).fingerprint !=
      plain.fingerprint);
  CHECK(
      ParseCalibrationJob(WithPackingSeeds(TwinJob(), json::array({2})), kSourceDir).fingerprint !=
      plain.fingerprint);
  // The order of the seeds is the order of the averaged sum, so it is part of the job.
  CHECK(
      ParseCalibrationJob(WithPackingSeeds(TwinJob(), {2, sample_seed}), kSourceDir).fingerprint !=
      ParseCalibrationJob(WithPackingSeeds(TwinJob(), {sample_seed, 2}), kSourceDir).fingerprint);
  // With another sample seed, a list of that one seed is still the job without the key.
  json other = TwinJob();
  other["simulation"]["sample"]["seed"] = 3;
  const std::string other_plain = ParseCalibrationJob(other, kSourceDir).fingerprint;
  CHECK(other_plain != plain.fingerprint);
  CHECK(ParseCalibrationJob(WithPackingSeeds(other, json::array({3})), kSourceDir).fingerprint ==
        other_plain);
}

// === synthetic_reference.seeds ==================================================================

TEST_CASE("synthetic_reference takes exactly one of seed and seeds", "[calibrate][packing_seeds]") {
  const CalibrationJob single = ParseCalibrationJob(TwinJob(), kSourceDir);
  CHECK(single.synthetic.seed == 7);
  CHECK(single.synthetic.seeds == std::vector<std::uint64_t>{7});

  json job = TwinJob();
  job["synthetic_reference"].erase("seed");
  job["synthetic_reference"]["seeds"] = {9, 7, 11};
  const CalibrationJob several = ParseCalibrationJob(job, kSourceDir);
  CHECK(several.synthetic.seeds == std::vector<std::uint64_t>({9, 7, 11}));
  CHECK(several.synthetic.seed == 9);  // seeds.front()
  CHECK(several.resolved["synthetic_reference"]["seeds"] == json({9, 7, 11}));
  CHECK(several.fingerprint != single.fingerprint);
  // A one-seed list is the same reference as "seed": same resolved key, same fingerprint.
  job["synthetic_reference"]["seeds"] = json::array({7});
  const CalibrationJob one = ParseCalibrationJob(job, kSourceDir);
  CHECK(one.synthetic.seeds == std::vector<std::uint64_t>{7});
  CHECK(one.synthetic.seed == 7);
  CHECK(one.fingerprint == single.fingerprint);

  const std::string rule = "synthetic_reference: exactly one of 'seed' (a packing seed) or 'seeds'";
  job = TwinJob();
  job["synthetic_reference"]["seeds"] = {8, 9};
  CHECK(ErrorOf(job).find(rule) == 0);
  job["synthetic_reference"].erase("seed");
  job["synthetic_reference"].erase("seeds");
  CHECK(ErrorOf(job).find(rule) == 0);
}

TEST_CASE("synthetic_reference seeds must differ from the sample seed and from each other",
          "[calibrate][packing_seeds]") {
  // The sample seed is 1 (the default).
  json job = TwinJob();
  job["synthetic_reference"]["seed"] = 1;
  CHECK(ErrorOf(job) ==
        "synthetic_reference.seed = 1: must differ from simulation.sample.seed = 1 (the "
        "reference must not share the calibration's packings)");
  job = TwinJob();
  job["synthetic_reference"].erase("seed");
  job["synthetic_reference"]["seeds"] = {7, 1};
  CHECK(ErrorOf(job).find("synthetic_reference.seeds[1] = 1: must differ from "
                          "simulation.sample.seed = 1") == 0);
  job["synthetic_reference"]["seeds"] = json::parse("[7, 8, 7]");
  CHECK(ErrorOf(job) == "synthetic_reference.seeds[2] = 7: repeats another seed");
  job["synthetic_reference"]["seeds"] = json::array();
  CHECK(ErrorOf(job).find("synthetic_reference.seeds = []: must be a list of 1 to 16") == 0);
  job["synthetic_reference"]["seeds"] = 7;
  CHECK(ErrorOf(job).find("synthetic_reference.seeds = 7: must be a list of 1 to 16") == 0);
  job["synthetic_reference"]["seeds"] = json::parse("[7, -8]");
  CHECK(ErrorOf(job) == "synthetic_reference.seeds[1] = -8: must be an integer >= 0");
}

// === AverageOverPackings ========================================================================

TEST_CASE("AverageOverPackings returns one packing unchanged", "[calibrate][packing_seeds]") {
  const std::vector<double> levels = {0, 96, 160, 128};
  SimulatedCondition a = Completed({0, 1, 2, 3}, levels);
  a.result.particles = 250;
  a.result.porosity_consolidated = 0.375;
  a.result.bonds_installed = 40;
  a.bonds.condition = "drained_100kPa";
  a.bonds.bonds_installed = 40;
  a.bonds.broken_tensile = 3;
  a.bonds.max_bond_tension_N = 2.5;
  // A condition with a one-row curve too: averaging would refuse it, one packing passes it on.
  const SimulatedCondition b = Failed(kernel::TriaxialStatus::kUnstable, "runaway overlaps");
  const std::vector<SimulatedCondition> out = AverageOverPackings({{a, b}});
  REQUIRE(out.size() == 2);
  REQUIRE(out[0].result.curve.size() == 4);
  for (int i = 0; i < 4; ++i) CheckRow(out[0].result.curve[i], i, levels[i]);
  CHECK(out[0].result.particles == 250);
  CHECK(out[0].result.porosity_consolidated == 0.375);
  CHECK(out[0].result.bonds_installed == 40);
  CHECK(out[0].bonds.condition == "drained_100kPa");
  CHECK(out[0].bonds.bonds_installed == 40);
  CHECK(out[0].bonds.broken_tensile == 3);
  CHECK(out[0].bonds.max_bond_tension_N == 2.5);
  CHECK(out[1].result.status == kernel::TriaxialStatus::kUnstable);
  CHECK(out[1].result.message == "runaway overlaps");
  CHECK(out[1].result.curve.size() == 1);
}

TEST_CASE("AverageOverPackings averages every curve column of curves at the same strains",
          "[calibrate][packing_seeds]") {
  // Levels per packing; the means are 32, 96, 160, 192 (exact, see the fixture comment).
  const std::vector<std::vector<SimulatedCondition>> per_packing = {
      {Completed({0, 1, 2, 3}, {0, 64, 128, 192}), Completed({0, 1}, {8, 16})},
      {Completed({0, 1, 2, 3}, {64, 128, 192, 192}), Completed({0, 1}, {24, 48})}};
  const std::vector<SimulatedCondition> out = AverageOverPackings(per_packing);
  REQUIRE(out.size() == 2);
  REQUIRE(out[0].result.curve.size() == 4);
  CHECK(out[0].result.status == kernel::TriaxialStatus::kCompleted);
  CheckRow(out[0].result.curve[0], 0, 32);
  CheckRow(out[0].result.curve[1], 1, 96);
  CheckRow(out[0].result.curve[2], 2, 160);
  CheckRow(out[0].result.curve[3], 3, 192);
  // Conditions are averaged separately, in job order.
  REQUIRE(out[1].result.curve.size() == 2);
  CheckRow(out[1].result.curve[0], 0, 16);
  CheckRow(out[1].result.curve[1], 1, 32);

  // Three packings: the mean divides by three. Levels 0, 48, 96 -> 48 (exact).
  const std::vector<SimulatedCondition> three = AverageOverPackings(
      {{Completed({0, 1}, {0, 0})}, {Completed({0, 1}, {48, 48})}, {Completed({0, 1}, {96, 96})}});
  REQUIRE(three.size() == 1);
  REQUIRE(three[0].result.curve.size() == 2);
  CheckRow(three[0].result.curve[0], 0, 48);
  CheckRow(three[0].result.curve[1], 1, 48);
}

TEST_CASE("AverageOverPackings interpolates the other packings at the first one's strains",
          "[calibrate][packing_seeds]") {
  // The first packing at strain indices 0, 1, 2, 3, 4; the second only at 0 and 4 (levels 0
  // and 256), so at 1, 2, 3 it is interpolated to 64, 128, 192 (t = 0.25, 0.5, 0.75: exact). A
  // nearest-row pick would give 0 or 256 instead.
  const std::vector<SimulatedCondition> out = AverageOverPackings(
      {{Completed({0, 1, 2, 3, 4}, {0, 0, 0, 0, 0})}, {Completed({0, 4}, {0, 256})}});
  REQUIRE(out.size() == 1);
  REQUIRE(out[0].result.curve.size() == 5);
  for (int i = 0; i <= 4; ++i) CheckRow(out[0].result.curve[i], i, 32.0 * i);

  // A second packing with rows between the first's, non-linear: rows at 0, 2, 3 (levels 0, 128,
  // 320) interpolated at 1 -> 64 and at 3 -> 320 (a row of its own).
  const std::vector<SimulatedCondition> bent = AverageOverPackings(
      {{Completed({0, 1, 3}, {64, 64, 64})}, {Completed({0, 2, 3}, {0, 128, 320})}});
  REQUIRE(bent[0].result.curve.size() == 3);
  CheckRow(bent[0].result.curve[0], 0, 32);
  CheckRow(bent[0].result.curve[1], 1, 64);
  CheckRow(bent[0].result.curve[2], 3, 192);
}

TEST_CASE("AverageOverPackings ends at the shortest curve",
          "[calibrate][packing_seeds]") {
  // Second packing ends at strain index 2: the first's rows 3 and 4 have no partner.
  const std::vector<SimulatedCondition> shorter_other = AverageOverPackings(
      {{Completed({0, 1, 2, 3, 4}, {0, 32, 64, 96, 128})}, {Completed({0, 1, 2}, {0, 32, 64})}});
  REQUIRE(shorter_other[0].result.curve.size() == 3);
  CHECK(shorter_other[0].result.curve.back().axial_strain == 2 * kStrainStep);
  CheckRow(shorter_other[0].result.curve[2], 2, 64);
  // The first packing shortest: all of its rows stay, the longer one's tail is not used.
  const std::vector<SimulatedCondition> shorter_first = AverageOverPackings(
      {{Completed({0, 1, 2}, {0, 32, 64})}, {Completed({0, 1, 2, 3, 4}, {0, 32, 64, 96, 128})}});
  REQUIRE(shorter_first[0].result.curve.size() == 3);
  CheckRow(shorter_first[0].result.curve[2], 2, 64);
  // The shortest of three decides, whichever it is.
  const std::vector<SimulatedCondition> three =
      AverageOverPackings({{Completed({0, 1, 2, 3}, {0, 0, 0, 0})},
                           {Completed({0, 1, 2, 3}, {0, 0, 0, 0})},
                           {Completed({0, 1}, {0, 0})}});
  CHECK(three[0].result.curve.size() == 2);
}

TEST_CASE("AverageOverPackings keeps a last row when the runs end a hair apart",
          "[calibrate][packing_seeds]") {
  // Runs stop at the first step at or past the end strain, so their last rows differ by a step's
  // strain. The mean must reach the shorter end (a comparison up to the end strain needs it),
  // not stop one output interval earlier. Found when a 3-packing twin failed every evaluation.
  SimulatedCondition a = Completed({0, 1, 2}, {0, 32, 64});
  SimulatedCondition b = Completed({0, 1, 2}, {0, 32, 64});
  a.result.curve.back().axial_strain = 2 * kStrainStep * (1 + 4e-6);
  b.result.curve.back().axial_strain = 2 * kStrainStep * (1 + 1e-6);
  const std::vector<SimulatedCondition> out = AverageOverPackings({{a}, {b}});
  REQUIRE(out[0].result.curve.size() == 3);
  CHECK(out[0].result.curve.back().axial_strain == b.result.curve.back().axial_strain);
  // Both curves hold the same values at their last rows; the longer one is interpolated back by
  // 3e-6 of its last interval, so the mean is that value within a relative 1e-5.
  CHECK(out[0].result.curve.back().deviator ==
        Approx(a.result.curve.back().deviator).epsilon(1e-5));
  // And in the other order, the first packing being the shorter one: its own last row is kept.
  const std::vector<SimulatedCondition> swapped = AverageOverPackings({{b}, {a}});
  REQUIRE(swapped[0].result.curve.size() == 3);
  CHECK(swapped[0].result.curve.back().axial_strain == b.result.curve.back().axial_strain);
}

TEST_CASE("AverageOverPackings gives a condition the failure of any of its packings",
          "[calibrate][packing_seeds]") {
  const SimulatedCondition good = Completed({0, 1, 2}, {0, 32, 64});
  // Condition 0 fails in the second packing, condition 1 in the first, condition 2 nowhere.
  const std::vector<SimulatedCondition> out = AverageOverPackings(
      {{good, Failed(kernel::TriaxialStatus::kServoDidNotConverge, "servo"), good},
       {Failed(kernel::TriaxialStatus::kUnstable, "unstable"), good,
        Completed({0, 1, 2}, {64, 96, 128})}});
  REQUIRE(out.size() == 3);
  CHECK(out[0].result.status == kernel::TriaxialStatus::kUnstable);
  CHECK(out[0].result.message == "unstable");
  CHECK(out[1].result.status == kernel::TriaxialStatus::kServoDidNotConverge);
  CHECK(out[1].result.message == "servo");
  CHECK(out[2].result.status == kernel::TriaxialStatus::kCompleted);
  REQUIRE(out[2].result.curve.size() == 3);
  CheckRow(out[2].result.curve[2], 2, 96);
  // A stopped packing (Ctrl-C) is a failure like any other: nothing half-averaged.
  const std::vector<SimulatedCondition> stopped =
      AverageOverPackings({{good}, {good}, {Failed(kernel::TriaxialStatus::kStopped, "stopped")}});
  CHECK(stopped[0].result.status == kernel::TriaxialStatus::kStopped);
  CHECK(stopped[0].result.message == "stopped");
}

TEST_CASE("AverageOverPackings sums bond counts and takes the largest forces",
          "[calibrate][packing_seeds]") {
  SimulatedCondition a = Completed({0, 1}, {0, 64});
  SimulatedCondition b = Completed({0, 1}, {0, 64});
  a.bonds.condition = b.bonds.condition = "drained_100kPa";
  a.bonds.bonds_installed = 40;
  b.bonds.bonds_installed = 46;
  a.bonds.broken_tensile = 3;
  b.bonds.broken_tensile = 5;
  a.bonds.broken_shear = 1;
  b.bonds.broken_shear = 0;
  // Each largest force in a different packing: a "first" or "last" pick fails one of them.
  a.bonds.max_bond_tension_N = 2.5;
  b.bonds.max_bond_tension_N = 1.5;
  a.bonds.max_bond_shear_N = 0.5;
  b.bonds.max_bond_shear_N = 0.75;
  a.bonds.max_normal_force_N = 12.0;
  b.bonds.max_normal_force_N = 10.0;
  a.bonds.max_shear_force_N = 3.0;
  b.bonds.max_shear_force_N = 4.0;
  a.result.bonds_installed = 40;
  b.result.bonds_installed = 46;
  a.result.shear_steps = 1000;
  b.result.shear_steps = 1200;
  a.result.wall_time_s = 0.5;
  b.result.wall_time_s = 0.25;
  a.result.particles = 250;
  b.result.particles = 254;
  a.result.porosity_consolidated = 0.375;
  b.result.porosity_consolidated = 0.4375;
  // Curve bond counts: the mean sample's (here exact: 10 and 14 -> 12).
  a.result.curve[1].bonds_intact = 10;
  b.result.curve[1].bonds_intact = 14;
  a.result.curve[1].bonds_broken_tensile = 2;
  b.result.curve[1].bonds_broken_tensile = 4;
  a.result.curve[1].bonds_broken_shear = 0;
  b.result.curve[1].bonds_broken_shear = 2;

  const std::vector<SimulatedCondition> out = AverageOverPackings({{a}, {b}});
  REQUIRE(out.size() == 1);
  const BondActivity& bonds = out[0].bonds;
  CHECK(bonds.condition == "drained_100kPa");
  CHECK(bonds.bonds_installed == 86);
  CHECK(bonds.broken_tensile == 8);
  CHECK(bonds.broken_shear == 1);
  CHECK(bonds.max_bond_tension_N == 2.5);
  CHECK(bonds.max_bond_shear_N == 0.75);
  CHECK(bonds.max_normal_force_N == 12.0);
  CHECK(bonds.max_shear_force_N == 4.0);
  CHECK(out[0].result.bonds_installed == 86);
  CHECK(out[0].result.shear_steps == 2200);
  CHECK(out[0].result.wall_time_s == 0.75);
  CHECK(out[0].result.particles == 252);
  CHECK(out[0].result.porosity_consolidated == 0.40625);
  REQUIRE(out[0].result.curve.size() == 2);
  CHECK(out[0].result.curve[1].bonds_intact == 12);
  CHECK(out[0].result.curve[1].bonds_broken_tensile == 3);
  CHECK(out[0].result.curve[1].bonds_broken_shear == 1);
}

// === optimizer.local_restarts ===================================================================

TEST_CASE("optimizer.local_restarts is validated in [0, 100]", "[calibrate][packing_seeds]") {
  OptimizerOptions options;
  CHECK(options.local_restarts == 0);
  options.local_restarts = -1;
  CHECK_THROWS_WITH(options.Validate(),
                    "optimizer.local_restarts = -1: must be an integer in [0, 100]");
  options.local_restarts = 101;
  CHECK_THROWS_WITH(options.Validate(),
                    "optimizer.local_restarts = 101: must be an integer in [0, 100]");
  options.local_restarts = 100;
  CHECK_NOTHROW(options.Validate());
  // Minimize validates before evaluating anything.
  options.local_restarts = -1;
  int calls = 0;
  auto counted = [&calls](const std::vector<double>& u) {
    ++calls;
    return UnitRosenbrock(u);
  };
  CHECK_THROWS_AS(Minimize(counted, kUnitStart, kUnitLower, kUnitUpper, options), ConfigError);
  CHECK(calls == 0);

  // In a job file.
  json job = TwinJob();
  job["optimizer"] = {{"local_restarts", 3}};
  CHECK(ParseCalibrationJob(job, kSourceDir).optimizer.local_restarts == 3);
  job["optimizer"] = {{"local_restarts", 101}};
  CHECK(ErrorOf(job).find("optimizer.local_restarts = 101: must be an integer in [0, 100]") == 0);
  job["optimizer"] = {{"local_restarts", -1}};
  CHECK(ErrorOf(job).find("optimizer.local_restarts = -1:") == 0);
  job["optimizer"] = {{"local_restarts", 1.5}};
  CHECK(ErrorOf(job).find("optimizer.local_restarts") == 0);
  // Restarts only add evaluations to the same search, like a larger budget: same fingerprint.
  job["optimizer"] = {{"local_restarts", 3}};
  CHECK(ParseCalibrationJob(job, kSourceDir).fingerprint ==
        ParseCalibrationJob(TwinJob(), kSourceDir).fingerprint);
}

TEST_CASE("local restarts improve on a BOBYQA run that stopped early on its f tolerance",
          "[calibrate][packing_seeds]") {
  constexpr int kBudget = 2000;
  const OptimizerSummary once =
      Minimize(UnitRosenbrock, kUnitStart, kUnitLower, kUnitUpper, LooseBobyqa(kBudget, 0));
  CAPTURE(once.message);
  REQUIRE(once.phases.size() == 1);
  // The premise: the single run stopped on its tolerance, short of the minimum 0, with most of
  // its budget left. (If BOBYQA ever reached the minimum here, the test would prove nothing.)
  REQUIRE(once.status == OptimizerStatus::kConverged);
  REQUIRE(once.best_value > 1e-6);
  REQUIRE(once.evaluations < kBudget / 2);

  int calls = 0;
  auto counted = [&calls](const std::vector<double>& u) {
    ++calls;
    return UnitRosenbrock(u);
  };
  const OptimizerSummary restarted =
      Minimize(counted, kUnitStart, kUnitLower, kUnitUpper, LooseBobyqa(kBudget, 3));
  CAPTURE(restarted.message);
  REQUIRE(restarted.phases.size() >= 2);
  REQUIRE(restarted.phases.size() <= 4);  // the first run and at most 3 restarts
  // The first phase is the same deterministic run as without restarts.
  CHECK(restarted.phases[0].evaluations == once.phases[0].evaluations);
  CHECK(restarted.phases[0].best_value == once.phases[0].best_value);
  for (std::size_t p = 1; p < restarted.phases.size(); ++p) {
    CAPTURE(p, restarted.phases[p].message);
    CHECK(StartsWith(restarted.phases[p].message, "restart " + std::to_string(p) + " of bobyqa"));
    CHECK(restarted.phases[p].algorithm == OptimizerAlgorithm::kBobyqa);
  }
  CHECK_THAT(restarted.message, Catch::Contains("; restart 1 of bobyqa: "));
  // Strictly better than one run: the first restart walks on along the valley. A best value
  // never rises (it is the best over all phases), so <= would hold without any restart at all.
  CHECK(restarted.best_value < once.best_value);
  CHECK(restarted.best_value == UnitRosenbrock(restarted.best_x));
  CHECK(restarted.evaluations == calls);
  int local = 0;
  for (const OptimizerPhaseSummary& phase : restarted.phases) local += phase.evaluations;
  CHECK(local == restarted.evaluations);
  CHECK(restarted.evaluations <= kBudget);

  // The count of restarts: here each of the first two restarts gains more than the 1 % f
  // tolerance (observed: 3.99 -> 3.91 -> 3.81), so a limit of 1 or 2 is what stops them.
  for (const int limit : {1, 2}) {
    CAPTURE(limit);
    const OptimizerSummary limited =
        Minimize(UnitRosenbrock, kUnitStart, kUnitLower, kUnitUpper, LooseBobyqa(kBudget, limit));
    CAPTURE(limited.message);
    CHECK(static_cast<int>(limited.phases.size()) == limit + 1);
  }
  // With many restarts allowed, the first that gains no more than 1 % of the best value is the
  // last (observed: the third, 3.81 -> 3.79): the search has converged for good.
  const OptimizerSummary many =
      Minimize(UnitRosenbrock, kUnitStart, kUnitLower, kUnitUpper, LooseBobyqa(kBudget, 100));
  CAPTURE(many.message);
  REQUIRE(many.phases.size() >= 2);
  REQUIRE(static_cast<int>(many.phases.size()) < 101);  // the gain test ended it, not the limit
  CHECK(many.evaluations < kBudget);                    // nor the budget
  double best = many.phases[0].best_value;
  for (std::size_t p = 1; p < many.phases.size(); ++p) {
    CAPTURE(p);
    const double after = std::min(best, many.phases[p].best_value);
    const bool last = p + 1 == many.phases.size();
    // Every restart but the last gained more than the tolerance; the last did not.
    CHECK((best - after > 1e-2 * best) == !last);
    best = after;
  }
  CHECK(many.best_value == best);
}

TEST_CASE("local restarts never spend more than max_evaluations in all",
          "[calibrate][packing_seeds]") {
  // Small budgets with up to 100 restarts: the first run and its restarts share the one budget.
  // BOBYQA's first model alone takes 2n + 1 = 5 evaluations, so these budgets run out after a
  // few phases whatever the tolerance does.
  for (const int budget : {6, 12, 25, 60}) {
    for (const int restarts : {1, 10, 100}) {
      CAPTURE(budget, restarts);
      int calls = 0;
      auto counted = [&calls](const std::vector<double>& u) {
        ++calls;
        return UnitRosenbrock(u);
      };
      OptimizerOptions options = LooseBobyqa(budget, restarts);
      // A loose x tolerance too, so that phases converge in few evaluations and restarts happen.
      options.absolute_x_tolerance = 1e-2;
      const OptimizerSummary summary =
          Minimize(counted, kUnitStart, kUnitLower, kUnitUpper, options);
      CAPTURE(summary.message);
      CHECK(calls <= budget);
      CHECK(summary.evaluations == calls);
      CHECK(static_cast<int>(summary.phases.size()) <= restarts + 1);
      int total = 0;
      for (const OptimizerPhaseSummary& phase : summary.phases) total += phase.evaluations;
      CHECK(total == calls);
    }
  }
  // With a global phase first, its budget is its own: the local phases share max_evaluations.
  OptimizerOptions options = LooseBobyqa(30, 100);
  options.absolute_x_tolerance = 1e-2;
  options.global_algorithm = OptimizerAlgorithm::kDirectL;
  options.global_max_evaluations = 50;
  const OptimizerSummary summary =
      Minimize(UnitRosenbrock, kUnitStart, kUnitLower, kUnitUpper, options);
  CAPTURE(summary.message);
  REQUIRE(summary.phases.size() >= 2);
  CHECK(summary.phases[0].algorithm == OptimizerAlgorithm::kDirectL);
  CHECK(summary.phases[0].evaluations <= 50);
  int local = 0;
  for (std::size_t p = 1; p < summary.phases.size(); ++p) local += summary.phases[p].evaluations;
  CHECK(local <= 30);
  CHECK(summary.evaluations == summary.phases[0].evaluations + local);
}

TEST_CASE("no restart follows a local phase that spent its budget", "[calibrate][packing_seeds]") {
  // Tight tolerances: the first run is cut by its budget of 40, long before converging.
  OptimizerOptions options = LooseBobyqa(40, 5);
  options.relative_f_tolerance = 0.0;
  options.relative_x_tolerance = 1e-12;
  const OptimizerSummary summary =
      Minimize(UnitRosenbrock, kUnitStart, kUnitLower, kUnitUpper, options);
  CAPTURE(summary.message);
  REQUIRE(summary.phases.size() == 1);
  CHECK(summary.status == OptimizerStatus::kMaxEvaluationsReached);
  CHECK(summary.evaluations == 40);
}

}  // namespace triaxcal::calibrate
