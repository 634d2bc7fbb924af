// Tests of calibrate/objective: the strain grid, truncation, and each misfit term against a hand
// calculation on curves with known answers.
#include "calibrate/fit/objective.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

// Round-off of a handful of additions and one division: far below any misfit that matters.
constexpr double kTight = 1e-12;

// q rises linearly to 100 kPa at 2 % and stays there up to 10 %; eps_v = 0.1 x strain. Rows every
// 0.5 %. A drained test named "ref".
LabTest PlateauCurve(double q_scale = 1.0, double eps_v_scale = 1.0) {
  LabTest t;
  t.test_id = "ref";
  t.metadata_path = "ref.json";
  t.drainage = Drainage::kDrained;
  t.confining_kPa = 100.0;
  for (int i = 0; i <= 20; ++i) {
    const double e = 0.5 * i;
    t.axial_strain_pct.push_back(e);
    t.deviator_kPa.push_back(q_scale * (e < 2.0 ? 50.0 * e : 100.0));
    t.volumetric_strain_pct.push_back(eps_v_scale * 0.1 * e);
    t.excess_pore_pressure_kPa.push_back(0.0);
  }
  return t;
}

ObjectiveOptions Weights(double q, double peak, double modulus, double volumetric = 0.0) {
  ObjectiveOptions o;
  o.grid_points = 21;
  o.deviator_weight = q;
  o.peak_weight = peak;
  o.modulus_weight = modulus;
  o.volumetric_weight = volumetric;
  return o;
}

std::string ErrorOf(const ObjectiveOptions& o) {
  try {
    o.Validate();
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST_CASE("the common strain grid is evenly spaced and includes both ends",
          "[calibrate][objective]") {
  const std::vector<double> grid = CommonStrainGrid(0.0, 15.0, 31);
  REQUIRE(grid.size() == 31);
  CHECK(grid.front() == 0.0);
  CHECK(grid.back() == 15.0);
  CHECK(grid[1] == Approx(0.5).epsilon(kTight));
  CHECK_THROWS_WITH(CommonStrainGrid(5.0, 5.0, 10), "strain grid [5, 5] %: must have start < end");
  CHECK_THROWS_WITH(CommonStrainGrid(0.0, 5.0, 1), "strain grid points = 1: must be >= 2");
}

TEST_CASE("TruncateCurve keeps the rows up to the end and interpolates the last one",
          "[calibrate][objective]") {
  const LabTest cut = TruncateCurve(PlateauCurve(), 1.25);
  REQUIRE(cut.axial_strain_pct == std::vector<double>({0.0, 0.5, 1.0, 1.25}));
  CHECK(cut.deviator_kPa.back() == Approx(62.5).epsilon(kTight));
  CHECK(cut.volumetric_strain_pct.back() == Approx(0.125).epsilon(kTight));
  // An end on a row adds nothing.
  CHECK(TruncateCurve(PlateauCurve(), 1.0).axial_strain_pct.size() == 3);
}

TEST_CASE("a curve compared with itself has zero misfit", "[calibrate][objective]") {
  const ObjectiveOptions o = Weights(1.0, 1.0, 1.0, 1.0);
  const ReferenceCurve ref = MakeReferenceCurve(PlateauCurve(), 10.0, o, "ref");
  CHECK(ref.peak_kPa == 100.0);
  CHECK(ref.strain_at_peak_pct == 2.0);
  // E50: q = 50 kPa at 1 % -> 50 kPa / 1 % = 5 MPa.
  CHECK(ref.modulus_MPa == Approx(5.0).epsilon(kTight));
  const ConditionFit fit = CompareWithReference(ref, PlateauCurve(), o);
  REQUIRE(fit.ok);
  CHECK(fit.objective == 0.0);
  CHECK(fit.residuals.size() == 21 + 2 + 21);
  CHECK(ResidualNames(ref, o).size() == fit.residuals.size());
}

TEST_CASE("a deviator 10 % too high gives the hand-computed terms", "[calibrate][objective]") {
  // q_sim = 1.1 q_ref: every q error is 0.1 q_ref; the peak and E50 are both 10 % high.
  const ObjectiveOptions o = Weights(2.0, 3.0, 5.0);
  const ReferenceCurve ref = MakeReferenceCurve(PlateauCurve(), 10.0, o, "ref");
  const ConditionFit fit = CompareWithReference(ref, PlateauCurve(1.1), o);
  REQUIRE(fit.ok);
  // RMSE = 0.1 sqrt(mean q_ref^2) on the 21-point grid 0, 0.5, ..., 10 %.
  double mean_square = 0.0;
  for (int i = 0; i <= 20; ++i) {
    const double e = 0.5 * i;
    const double q = e < 2.0 ? 50.0 * e : 100.0;
    mean_square += q * q / 21.0;
  }
  const double nrmse = 0.1 * std::sqrt(mean_square) / 100.0;
  CHECK(fit.deviator_rmse_kPa == Approx(0.1 * std::sqrt(mean_square)).epsilon(kTight));
  CHECK(fit.deviator_nrmse == Approx(nrmse).epsilon(kTight));
  CHECK(fit.peak_relative_error == Approx(0.1).epsilon(kTight));
  CHECK(fit.modulus_relative_error == Approx(0.1).epsilon(kTight));
  CHECK(fit.objective == Approx(2.0 * nrmse * nrmse + 3.0 * 0.01 + 5.0 * 0.01).epsilon(kTight));
  double sum = 0.0;
  for (double r : fit.residuals) sum += r * r;
  CHECK(sum == Approx(fit.objective).epsilon(kTight));
}

TEST_CASE("the initial tangent modulus can replace E50", "[calibrate][objective]") {
  ObjectiveOptions o = Weights(0.0, 0.0, 1.0);
  o.modulus = ModulusKind::kInitialTangent;
  o.initial_tangent_strain_pct = 0.5;
  const ReferenceCurve ref = MakeReferenceCurve(PlateauCurve(), 10.0, o, "ref");
  // Chord over 0-0.5 %: 25 kPa / 0.5 % = 5 MPa.
  CHECK(ref.modulus_MPa == Approx(5.0).epsilon(kTight));
  const ConditionFit fit = CompareWithReference(ref, PlateauCurve(0.8), o);
  REQUIRE(fit.ok);
  CHECK(fit.modulus_relative_error == Approx(-0.2).epsilon(kTight));
  CHECK(fit.objective == Approx(0.04).epsilon(kTight));
}

TEST_CASE("the volumetric NRMSE is normalised by the largest eps_v, floored",
          "[calibrate][objective]") {
  const ObjectiveOptions o = Weights(0.0, 0.0, 0.0, 1.0);
  // eps_v up to 1 %: the scale is 1 %; doubled eps_v gives errors of 0.1 x strain %.
  const ReferenceCurve ref = MakeReferenceCurve(PlateauCurve(), 10.0, o, "ref");
  CHECK(ref.second_scale == Approx(1.0).epsilon(kTight));
  const ConditionFit fit = CompareWithReference(ref, PlateauCurve(1.0, 2.0), o);
  double mean_square = 0.0;
  for (int i = 0; i <= 20; ++i) mean_square += std::pow(0.1 * 0.5 * i, 2) / 21.0;
  CHECK(fit.second_nrmse == Approx(std::sqrt(mean_square)).epsilon(kTight));
  CHECK(fit.objective == Approx(mean_square).epsilon(kTight));
  // A reference that barely changes volume (eps_v <= 0.01 %) is normalised by the floor.
  const ReferenceCurve flat = MakeReferenceCurve(PlateauCurve(1.0, 0.01), 10.0, o, "flat");
  CHECK(flat.second_scale == kVolumetricScaleFloorPct);
}

TEST_CASE("the grid ends at the shorter of the two curves", "[calibrate][objective]") {
  const ObjectiveOptions o = Weights(1.0, 1.0, 1.0);
  const ReferenceCurve ref = MakeReferenceCurve(PlateauCurve(), 4.0, o, "ref");
  CHECK(ref.grid_pct.back() == 4.0);
  // A simulation that ended before the grid's end cannot be compared.
  const ConditionFit fit = CompareWithReference(ref, TruncateCurve(PlateauCurve(), 3.0), o);
  CHECK_FALSE(fit.ok);
  CHECK(fit.failure == "simulated curve spans 0-3 %, the comparison needs 0-4 %");
}

TEST_CASE("a failed condition makes the candidate's objective the penalty",
          "[calibrate][objective]") {
  const ObjectiveOptions o = Weights(1.0, 1.0, 1.0);
  const ReferenceCurve ref = MakeReferenceCurve(PlateauCurve(), 10.0, o, "ref");
  ConditionFit good = CompareWithReference(ref, PlateauCurve(1.1), o);
  LabTest one_row = PlateauCurve();
  one_row.axial_strain_pct.resize(1);
  one_row.deviator_kPa.resize(1);
  const ConditionFit bad = CompareWithReference(ref, one_row, o);
  CHECK_FALSE(bad.ok);
  CHECK(bad.failure == "simulated curve has 1 rows");
  CHECK(CombineObjective({good, good}, o) == Approx(good.objective).epsilon(kTight));
  CHECK(CombineObjective({good, bad}, o) == o.failure_penalty);
}

TEST_CASE("a reference without a positive peak is refused naming the condition",
          "[calibrate][objective]") {
  const ObjectiveOptions o = Weights(1.0, 1.0, 1.0);
  CHECK_THROWS_WITH(MakeReferenceCurve(PlateauCurve(0.0), 10.0, o, "TX-99"),
                    "condition 'TX-99' (ref.json): peak deviator 0 kPa up to 10 %: must be > 0");
}

TEST_CASE("default objective options are valid, bad ones are rejected by key",
          "[calibrate][objective]") {
  CHECK(ErrorOf(ObjectiveOptions()).empty());
  ObjectiveOptions o;
  o.grid_points = 3;
  CHECK(ErrorOf(o) == "objective.grid_points = 3: must be an integer in [5, 10000]");
  o = ObjectiveOptions();
  o.peak_weight = -1.0;
  CHECK(ErrorOf(o) == "objective.weights.peak = -1: must be >= 0");
  o = ObjectiveOptions();
  o.deviator_weight = o.peak_weight = o.modulus_weight = 0.0;
  CHECK(ErrorOf(o) == "objective.weights: all weights are 0: at least one must be > 0");
  o = ObjectiveOptions();
  o.failure_penalty = 0.0;
  CHECK(ErrorOf(o) == "objective.failure_penalty = 0: must be > 0");
}

}  // namespace
}  // namespace triaxcal::calibrate
