// Tests of calibrate/parameter_space: the unit-box map (linear and log), bounds, and the rules a
// parameter specification must follow.
#include "calibrate/fit/parameter_space.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

// A few ulps of log/exp round-off.
constexpr double kRoundTrip = 1e-14;

ParameterSpec Free(const std::string& name, ParameterKind kind, double initial, double lower,
                   double upper, bool log_scale = false) {
  ParameterSpec p;
  p.name = name;
  p.kind = kind;
  p.fixed = false;
  p.value = initial;
  p.lower = lower;
  p.upper = upper;
  p.log_scale = log_scale;
  return p;
}

ParameterSpec Fixed(const std::string& name, ParameterKind kind, double value) {
  ParameterSpec p;
  p.name = name;
  p.kind = kind;
  p.value = value;
  return p;
}

std::string ErrorOf(const ParameterSpec& p) {
  try {
    p.Validate("parameters." + p.name);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST_CASE("linear parameters map their bounds to 0 and 1", "[calibrate][parameter_space]") {
  const ParameterSpace space({Free("friction", ParameterKind::kFriction, 0.3, 0.1, 0.9)});
  REQUIRE(space.dimension() == 1);
  CHECK(space.ToUnit(0, 0.1) == 0.0);
  CHECK(space.ToUnit(0, 0.9) == 1.0);
  CHECK(space.ToUnit(0, 0.5) == Approx(0.5).epsilon(kRoundTrip));
  CHECK(space.FromUnit(0, 0.25) == Approx(0.3).epsilon(kRoundTrip));
  CHECK(space.StartPoint()[0] == Approx(0.25).epsilon(kRoundTrip));
  // Outside the box: clamped, never extrapolated.
  CHECK(space.ToUnit(0, 2.0) == 1.0);
  CHECK(space.FromUnit(0, -0.5) == 0.1);
  CHECK(space.FromUnit(0, 1.5) == 0.9);
}

TEST_CASE("log parameters map the geometric mean to the middle", "[calibrate][parameter_space]") {
  const ParameterSpace space(
      {Free("kn_N_per_m", ParameterKind::kNormalStiffness, 2e4, 1e4, 1e6, true)});
  CHECK(space.ToUnit(0, 1e5) == Approx(0.5).epsilon(kRoundTrip));
  CHECK(space.FromUnit(0, 0.5) == Approx(1e5).epsilon(kRoundTrip));
  // The bounds come back exactly, not as exp(log(x)).
  CHECK(space.FromUnit(0, 0.0) == 1e4);
  CHECK(space.FromUnit(0, 1.0) == 1e6);
  for (double value : {1e4, 3.3e4, 6e4, 2.5e5, 1e6}) {
    CHECK(space.FromUnit(0, space.ToUnit(0, value)) == Approx(value).epsilon(kRoundTrip));
  }
}

TEST_CASE("Values keeps the fixed parameters and places the free ones",
          "[calibrate][parameter_space]") {
  const ParameterSpace space(
      {Fixed("friction", ParameterKind::kFriction, 0.5),
       Free("kn_N_per_m", ParameterKind::kNormalStiffness, 6e4, 1e4, 1e6, true),
       Fixed("kn_over_ks", ParameterKind::kStiffnessRatio, 1.33),
       Free("porosity_a", ParameterKind::kPorosity, 0.4, 0.35, 0.45)});
  REQUIRE(space.free() == std::vector<std::size_t>({1, 3}));
  CHECK(space.Find("kn_over_ks") == 2);
  CHECK(space.Find("nope") == 4);
  const std::vector<double> values = space.Values({1.0, 0.5});
  CHECK(values[0] == 0.5);
  CHECK(values[1] == 1e6);
  CHECK(values[2] == 1.33);
  CHECK(values[3] == Approx(0.4).epsilon(kRoundTrip));
}

TEST_CASE("bad parameter specifications are rejected naming key, value and rule",
          "[calibrate][parameter_space]") {
  CHECK(ErrorOf(Free("friction", ParameterKind::kFriction, 0.5, 0.8, 0.6)) ==
        "parameters.friction.lower = 0.8: must be < parameters.friction.upper = 0.6");
  CHECK(ErrorOf(Free("friction", ParameterKind::kFriction, 0.9, 0.1, 0.6)) ==
        "parameters.friction.initial = 0.9: must be in [0.1, 0.6]");
  CHECK(ErrorOf(Free("friction", ParameterKind::kFriction, 0.5, -0.1, 0.6)) ==
        "parameters.friction.lower = -0.1: must be in [0, 10]");
  CHECK(ErrorOf(Free("kn_N_per_m", ParameterKind::kNormalStiffness, 5e4, 0.0, 1e5)) ==
        "parameters.kn_N_per_m.lower = 0: must be in [1, 1e+12]");
  CHECK(ErrorOf(Free("friction", ParameterKind::kFriction, 0.5, 0.0, 1.0, true)) ==
        "parameters.friction.lower = 0: must be > 0 with parameters.friction.log = true");
  CHECK(ErrorOf(Free("bond_tensile_N", ParameterKind::kBondTensile, 1.0, 0.0, 10.0)) ==
        "parameters.bond_tensile_N.lower = 0: must be > 0 when the bond strength is calibrated "
        "(0 = no bonds is a fixed choice: \"bond_tensile_N\": 0)");
  CHECK(ErrorOf(Fixed("porosity_a", ParameterKind::kPorosity, 0.95)) ==
        "parameters.porosity_a = 0.95: must be in [0.2, 0.9]");
  CHECK(ErrorOf(Fixed("bond_tensile_N", ParameterKind::kBondTensile, 0.0)).empty());
  CHECK_THROWS_WITH(ParameterSpace({Fixed("friction", ParameterKind::kFriction, 0.5),
                                    Fixed("friction", ParameterKind::kFriction, 0.4)}),
                    "parameters.friction: appears twice");
}

}  // namespace
}  // namespace triaxcal::calibrate
