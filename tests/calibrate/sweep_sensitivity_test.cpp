// Tests of calibrate/sweep_sensitivity on analytic responses: for a linear response the OAT slopes
// and their normalised form are exact, Morris mu* = |b_i| (max_i - min_i) and sigma = 0; an
// interaction gives sigma > 0; missing responses are left out; undefined normalisations are empty.
#include "calibrate/study/sweep_sensitivity.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace triaxcal::calibrate {
namespace {

// Rounding of a few additions and one division on values of order 1e2: relative 1e-12 is far
// above it and far below any modelling difference.
constexpr double kRoundingTolerance = 1e-12;

DesignParameter Parameter(const std::string& name, double min, double max, double base,
                          std::vector<double> values = {}) {
  DesignParameter p;
  p.name = name;
  p.min = min;
  p.max = max;
  p.base = base;
  p.values = std::move(values);
  return p;
}

// Responses of every design point: R0 = linear, R1 = a product (interaction), R2 = constant 0.
std::vector<std::vector<double>> Evaluate(const Design& design) {
  std::vector<std::vector<double>> out;
  for (const DesignPoint& point : design.points) {
    const double a = point.values[0], b = point.values[1];
    out.push_back({3.0 + 200.0 * a - 0.5 * b, a * b, 0.0});
  }
  return out;
}

const std::vector<std::string> kNames = {"linear_kPa", "product_kPa", "zero_kPa"};

}  // namespace

TEST_CASE("OAT slopes of a linear response are exact, normalised at the base point",
          "[calibrate][sweep]") {
  DesignOptions options;
  options.kind = DesignKind::kOneAtATime;
  const std::vector<DesignParameter> params = {
      Parameter("friction", 0.3, 0.7, 0.5, {0.3, 0.4, 0.6, 0.7}),
      Parameter("confining_kPa", 50, 300, 100, {50, 300})};
  const Design design = MakeDesign(options, params);
  std::vector<std::string> notes;
  const std::vector<SensitivityRow> rows =
      ComputeSensitivity(design, params, kNames, Evaluate(design), &notes);
  REQUIRE(rows.size() == 6);
  // R = 3 + 200 a - 0.5 b; base a0 = 0.5, b0 = 100: R0 = 53.
  const double r0 = 3.0 + 200.0 * 0.5 - 0.5 * 100.0;
  const SensitivityRow& friction = rows[0];
  CHECK(friction.parameter == "friction");
  CHECK(friction.response == "linear_kPa");
  CHECK(friction.samples == 5);  // the base and four moves
  CHECK(*friction.oat_slope == Approx(200.0).epsilon(kRoundingTolerance));
  CHECK(*friction.oat_slope_normalised == Approx(200.0 * 0.5 / r0).epsilon(kRoundingTolerance));
  const SensitivityRow& confining = rows[3];
  CHECK(*confining.oat_slope == Approx(-0.5).epsilon(kRoundingTolerance));
  CHECK(*confining.oat_slope_normalised == Approx(-0.5 * 100.0 / r0).epsilon(kRoundingTolerance));
  CHECK_FALSE(friction.morris_mu_star);
  // A constant response has slope 0, normalised 0, although R0 = 0.
  CHECK(*rows[2].oat_slope == 0.0);
  CHECK(*rows[2].oat_slope_normalised == 0.0);
  CHECK(notes.empty());
}

TEST_CASE("OAT: missing responses are left out, R0 = 0 leaves the normalised slope empty",
          "[calibrate][sweep]") {
  DesignOptions options;
  options.kind = DesignKind::kOneAtATime;
  const std::vector<DesignParameter> params = {Parameter("friction", 0.3, 0.7, 0.5, {0.3, 0.7}),
                                               Parameter("bond_tensile_N", 0, 2, 0, {1, 2})};
  const Design design = MakeDesign(options, params);
  std::vector<std::vector<double>> responses = Evaluate(design);
  responses[2][0] = std::numeric_limits<double>::quiet_NaN();  // friction 0.7 failed
  std::vector<std::string> notes;
  const std::vector<SensitivityRow> rows =
      ComputeSensitivity(design, params, kNames, responses, &notes);
  CHECK(rows[0].samples == 2);
  CHECK(*rows[0].oat_slope == Approx(200.0).epsilon(kRoundingTolerance));
  // bond_tensile_N's base is 0: the slope exists, its normalised form does not.
  CHECK(*rows[3].oat_slope == Approx(-0.5).epsilon(kRoundingTolerance));
  CHECK_FALSE(rows[3].oat_slope_normalised);
  REQUIRE_FALSE(notes.empty());
  CHECK_THAT(notes.back(), Catch::Contains("base bond_tensile_N = 0"));
}

TEST_CASE(
    "Morris: mu* = |b| (max - min) and sigma = 0 for a linear response; an interaction "
    "spreads the effects",
    "[calibrate][sweep]") {
  DesignOptions options;
  options.kind = DesignKind::kMorris;
  options.trajectories = 8;
  options.levels = 4;
  options.seed = 11;
  const std::vector<DesignParameter> params = {Parameter("friction", 0.2, 0.8, 0.0),
                                               Parameter("confining_kPa", 100, 300, 0.0)};
  const Design design = MakeDesign(options, params);
  const std::vector<SensitivityRow> rows =
      ComputeSensitivity(design, params, kNames, Evaluate(design), nullptr);
  const SensitivityRow& friction = rows[0];
  CHECK(friction.samples == 8);
  CHECK(*friction.morris_mu_star == Approx(200.0 * 0.6).epsilon(kRoundingTolerance));
  CHECK(*friction.morris_mu == Approx(200.0 * 0.6).epsilon(kRoundingTolerance));
  CHECK(*friction.morris_sigma == Approx(0.0).margin(1e-9));
  const SensitivityRow& confining = rows[3];
  CHECK(*confining.morris_mu_star == Approx(0.5 * 200.0).epsilon(kRoundingTolerance));
  CHECK(*confining.morris_mu == Approx(-0.5 * 200.0).epsilon(kRoundingTolerance));
  CHECK(*confining.morris_sigma == Approx(0.0).margin(1e-9));
  CHECK_FALSE(friction.oat_slope);
  // R = a b: EE of a is b (max_a - min_a), which varies with b: sigma > 0, and mu* lies within
  // the range of b (max - min).
  const SensitivityRow& product = rows[1];
  CHECK(*product.morris_sigma > 1.0);
  CHECK(*product.morris_mu_star >= 100.0 * 0.6 - 1e-9);
  CHECK(*product.morris_mu_star <= 300.0 * 0.6 + 1e-9);
}

TEST_CASE("sensitivity.csv has the columns scripts/plot/sweep.py reads first",
          "[calibrate][sweep]") {
  SensitivityRow row;
  row.parameter = "friction";
  row.response = "peak_deviator_kPa";
  row.oat_slope_normalised = 0.75;
  row.oat_slope = 150.0;
  row.samples = 3;
  const std::string csv = SensitivityCsv({row});
  CHECK(csv ==
        "parameter,response,oat_slope_normalised,morris_mu_star,morris_sigma,oat_slope,morris_mu,"
        "samples\nfriction,peak_deviator_kPa,0.75,,,150,,3\n");
}

}  // namespace triaxcal::calibrate
