// Tests of calibrate/sweep_design: each design has the right number of points inside the bounds;
// OAT moves one parameter at a time from the base; the grid is the full factorial; the Latin
// hypercube puts exactly one point in every stratum of every dimension; Morris trajectories move
// one factor per step by +/- delta on the p-level grid; seeds reproduce designs.
#include "calibrate/study/sweep_design.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

DesignParameter Range(const std::string& name, double min, double max,
                      ParameterScale scale = ParameterScale::kLinear) {
  DesignParameter p;
  p.name = name;
  p.min = min;
  p.max = max;
  p.scale = scale;
  return p;
}

DesignParameter Values(const std::string& name, std::vector<double> values, double base = 0.0) {
  DesignParameter p;
  p.name = name;
  p.values = std::move(values);
  p.min = p.values.front();
  p.max = p.values.back();
  p.base = base;
  return p;
}

// Unit coordinates are computed as level / (p - 1), so a level read back is within rounding of
// an integer; 1e-9 is far above that rounding and far below a level's spacing.
constexpr double kLevelTolerance = 1e-9;

std::string ErrorOf(const DesignOptions& options, const std::vector<DesignParameter>& params) {
  try {
    MakeDesign(options, params);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

}  // namespace

TEST_CASE("OAT: the base point, then each parameter alone at each of its other values",
          "[calibrate][sweep]") {
  DesignOptions options;
  options.kind = DesignKind::kOneAtATime;
  // friction's values include its base (0.5), which is not repeated.
  const std::vector<DesignParameter> params = {Values("friction", {0.3, 0.5, 0.7}, 0.5),
                                               Values("kn_N_per_m", {3e4, 1.2e5}, 6e4)};
  const Design design = MakeDesign(options, params);
  REQUIRE(design.points.size() == 1 + 2 + 2);
  CHECK(design.points[0].values == std::vector<double>{0.5, 6e4});
  CHECK(design.points[0].changed == -1);
  for (std::size_t n = 1; n < design.points.size(); ++n) {
    const DesignPoint& point = design.points[n];
    REQUIRE(point.changed >= 0);
    for (std::size_t i = 0; i < params.size(); ++i) {
      if (static_cast<int>(i) == point.changed) {
        CHECK(point.values[i] != params[i].base);
      } else {
        CHECK(point.values[i] == params[i].base);
      }
    }
  }
  CHECK(design.points[1].values == std::vector<double>{0.3, 6e4});
  CHECK(design.points[2].values == std::vector<double>{0.7, 6e4});
  CHECK(design.points[4].values == std::vector<double>{0.5, 1.2e5});
}

TEST_CASE("grid: the full factorial, the last parameter fastest", "[calibrate][sweep]") {
  DesignOptions options;
  options.kind = DesignKind::kGrid;
  const std::vector<DesignParameter> params = {Values("porosity", {0.38, 0.40, 0.42, 0.44}),
                                               Values("confining_kPa", {100, 200, 300})};
  const Design design = MakeDesign(options, params);
  REQUIRE(design.points.size() == 12);
  std::set<std::vector<double>> distinct;
  for (const DesignPoint& point : design.points) distinct.insert(point.values);
  CHECK(distinct.size() == 12);
  CHECK(design.points[0].values == std::vector<double>{0.38, 100});
  CHECK(design.points[1].values == std::vector<double>{0.38, 200});
  CHECK(design.points[3].values == std::vector<double>{0.40, 100});
  CHECK(design.points[11].values == std::vector<double>{0.44, 300});
}

TEST_CASE("evenly spaced values include both ends, in the parameter's scale",
          "[calibrate][sweep]") {
  const std::vector<double> linear = EvenlySpacedValues(Range("friction", 0.2, 0.8), 4);
  REQUIRE(linear.size() == 4);
  CHECK(linear[0] == 0.2);
  CHECK(linear[1] == Approx(0.4).epsilon(1e-12));
  CHECK(linear[3] == 0.8);
  const std::vector<double> log =
      EvenlySpacedValues(Range("kn_N_per_m", 1e4, 1e6, ParameterScale::kLog), 3);
  CHECK(log[0] == 1e4);
  CHECK(log[1] == Approx(1e5).epsilon(1e-12));
  CHECK(log[2] == 1e6);
}

TEST_CASE("Latin hypercube: one point in every stratum of every dimension, inside the bounds",
          "[calibrate][sweep]") {
  DesignOptions options;
  options.kind = DesignKind::kLatinHypercube;
  options.points = 17;
  options.seed = 42;
  const std::vector<DesignParameter> params = {Range("friction", 0.2, 0.8),
                                               Range("kn_N_per_m", 1e4, 1e6, ParameterScale::kLog),
                                               Range("porosity", 0.37, 0.45)};
  const Design design = MakeDesign(options, params);
  REQUIRE(design.points.size() == 17);
  for (std::size_t i = 0; i < params.size(); ++i) {
    std::vector<int> count(options.points, 0);
    for (const DesignPoint& point : design.points) {
      const double u = point.unit[i];
      REQUIRE(u >= 0.0);
      REQUIRE(u < 1.0);
      ++count[static_cast<int>(std::floor(u * options.points))];
      CHECK(point.values[i] >= params[i].min);
      CHECK(point.values[i] <= params[i].max);
      // The value is the unit coordinate mapped through the parameter's scale.
      CHECK(point.values[i] == Approx(ValueAtUnit(params[i], u)).epsilon(1e-15));
    }
    for (int s = 0; s < options.points; ++s) {
      INFO("dimension " << i << ", stratum " << s);
      CHECK(count[s] == 1);
    }
  }
  // On the log scale the strata are equal in log(kn): stratum s spans 1e4 * 100^(s/n) ...
  for (const DesignPoint& point : design.points) {
    const double u = std::log(point.values[1] / 1e4) / std::log(100.0);
    CHECK(u == Approx(point.unit[1]).margin(1e-12));
  }
  // The same seed gives the same design; another seed another one.
  CHECK(MakeDesign(options, params).points[5].values == design.points[5].values);
  options.seed = 43;
  CHECK(MakeDesign(options, params).points[5].values != design.points[5].values);
}

TEST_CASE("Morris: r trajectories of k + 1 points, each step one factor by +/- delta on the grid",
          "[calibrate][sweep]") {
  DesignOptions options;
  options.kind = DesignKind::kMorris;
  options.trajectories = 6;
  options.levels = 4;
  options.seed = 3;
  const std::vector<DesignParameter> params = {
      Range("friction", 0.2, 0.8), Range("kn_N_per_m", 3e4, 1.2e5, ParameterScale::kLog),
      Range("porosity", 0.37, 0.45), Range("confining_kPa", 100, 300)};
  const std::size_t k = params.size();
  const Design design = MakeDesign(options, params);
  REQUIRE(design.points.size() == options.trajectories * (k + 1));
  // delta = p / (2 (p - 1)) = 2/3 for p = 4.
  CHECK(design.morris_delta == Approx(2.0 / 3.0).epsilon(1e-15));
  std::set<std::vector<double>> starts;
  for (int t = 0; t < options.trajectories; ++t) {
    std::set<int> moved;
    for (std::size_t s = 0; s <= k; ++s) {
      const DesignPoint& point = design.points[t * (k + 1) + s];
      CHECK(point.trajectory == t);
      CHECK(point.step == static_cast<int>(s));
      for (std::size_t i = 0; i < k; ++i) {
        // On the p-level grid, inside [0, 1], and the value the unit coordinate maps to.
        const double level = point.unit[i] * (options.levels - 1);
        CHECK(level == Approx(std::round(level)).margin(kLevelTolerance));
        CHECK(point.unit[i] >= 0.0);
        CHECK(point.unit[i] <= 1.0);
        CHECK(point.values[i] == ValueAtUnit(params[i], point.unit[i]));
      }
      if (s == 0) {
        CHECK(point.changed == -1);
        starts.insert(point.unit);
        continue;
      }
      const DesignPoint& before = design.points[t * (k + 1) + s - 1];
      REQUIRE(point.changed >= 0);
      CHECK(moved.insert(point.changed).second);  // each factor moves once per trajectory
      for (std::size_t i = 0; i < k; ++i) {
        const double step = point.unit[i] - before.unit[i];
        if (static_cast<int>(i) == point.changed) {
          CHECK(step == Approx(point.direction * design.morris_delta).margin(kLevelTolerance));
        } else {
          CHECK(step == 0.0);
        }
      }
    }
    CHECK(moved.size() == k);
  }
  CHECK(starts.size() > 1);  // random starts
  CHECK(MakeDesign(options, params).points[9].values == design.points[9].values);
}

TEST_CASE("designs refuse options they cannot use, naming the key", "[calibrate][sweep]") {
  DesignOptions options;
  options.kind = DesignKind::kLatinHypercube;
  options.points = 1;
  CHECK(ErrorOf(options, {Range("friction", 0.2, 0.8)}) ==
        "design.points = 1: must be >= 2 for a Latin hypercube");
  options.kind = DesignKind::kMorris;
  options.levels = 5;
  CHECK(ErrorOf(options, {Range("friction", 0.2, 0.8)}) ==
        "design.levels = 5: must be an even number >= 2 (Morris levels)");
  options.levels = 4;
  options.trajectories = 1;
  CHECK_THAT(ErrorOf(options, {Range("friction", 0.2, 0.8)}),
             Catch::StartsWith("design.trajectories = 1: must be >= 2"));
  options.trajectories = 4;
  CHECK(ErrorOf(options, {Range("kn_N_per_m", 0.0, 1e5, ParameterScale::kLog)}) ==
        "parameters.kn_N_per_m.min = 0: must be > 0 on a log scale");
  options.kind = DesignKind::kGrid;
  CHECK_THAT(ErrorOf(options, {Range("friction", 0.2, 0.8)}),
             Catch::StartsWith("parameters.friction: a grid design needs values"));
}

}  // namespace triaxcal::calibrate
