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
