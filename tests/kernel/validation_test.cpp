// Bad physical parameters are refused with the parameter's name, its value and the range.
#include <catch2/catch.hpp>

#include "kernel/core/error.h"
#include "kernel/engine.h"
#include "kernel/protocol/cylindrical_sample.h"

using namespace triaxcal;
using namespace triaxcal::kernel;

TEST_CASE("default options are valid", "[kernel][validation]") {
  CHECK_NOTHROW(EngineOptions().Validate());
  CHECK_NOTHROW(ContactModel().Validate());
  CHECK_NOTHROW(SampleOptions().Validate());
}

TEST_CASE("bad contact and particle parameters are refused by name, value and range",
          "[kernel][validation]") {
  ContactModel model;
  model.linear.normal_stiffness = -6e4;
  CHECK_THROWS_WITH(model.Validate(), "contact.normal_stiffness = -60000: must be > 0");
  model = ContactModel();
  model.linear.friction = -0.1;
  CHECK_THROWS_WITH(model.Validate(), "contact.friction = -0.1: must be >= 0");
  model = ContactModel();
  model.bond.tensile = -1;
  CHECK_THROWS_WITH(model.Validate(), "contact.bond_tensile_strength = -1: must be >= 0");
  model = ContactModel();
  model.linear.normal_damping_ratio = 1.0;
  CHECK_THROWS_WITH(model.Validate(), "contact.normal_damping_ratio = 1: must be in [0, 1)");

  EngineOptions options;
  options.local_damping = 1.2;
  CHECK_THROWS_WITH(options.Validate(), "engine.local_damping = 1.2: must be in [0, 1)");

  Engine engine{EngineOptions(), ContactModel()};
  CHECK_THROWS_WITH(engine.AddParticle(Vec3(), 0.0, 2700), "particle.radius = 0: must be > 0");
  CHECK_THROWS_WITH(engine.AddParticle(Vec3(), 1e-3, -5), "particle.density = -5: must be > 0");
  ContactModel bad;
  bad.linear.shear_stiffness = 0;
  CHECK_THROWS_AS((Engine{EngineOptions(), bad}), ConfigError);
}

TEST_CASE("measured quantities print to their significant digits, in fixed notation",
          "[kernel][validation]") {
  CHECK(FormatMeasured(60000.0) == "60000");  // not 6e+04
  CHECK(FormatMeasured(1234567.0) == "1235000");
  CHECK(FormatMeasured(212.7423486) == "212.7");
  CHECK(FormatMeasured(0.43305, 5) == "0.43305");
  CHECK(FormatMeasured(0.4, 5) == "0.4");  // no trailing zeros
  CHECK(FormatMeasured(1.902409446, 3) == "1.9");
  CHECK(FormatMeasured(-0.5) == "-0.5");
  CHECK(FormatMeasured(0.0) == "0");
  CHECK(FormatMeasured(2.5e-5, 3) == "2.5e-05");  // below 1e-3: exponent notation
}
