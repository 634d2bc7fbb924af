#include "kernel/protocol/cylindrical_sample.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/constants.h"
#include "kernel/core/error.h"
#include "kernel/core/rng.h"
#include "kernel/measure/measurements.h"
#include "kernel/protocol/sample_methods.h"

namespace triaxcal::kernel {
std::string PreparationMethodName(PreparationMethod method) {
  switch (method) {
    case PreparationMethod::kRadiusExpansion:
      return "radius_expansion";
    case PreparationMethod::kCompaction:
      return "compaction";
    case PreparationMethod::kDistribute:
      return "distribute";
  }
  return "unknown";
}

std::string PreparationFrictionName(PreparationMethod method) {
  return method == PreparationMethod::kCompaction ? "compaction_friction" : "generation_friction";
}

void SampleOptions::Validate() const {
  RequirePositive("sample.diameter", diameter);
  RequirePositive("sample.height", height);
  RequirePositive("sample.radius_min", radius_min);
  if (!(radius_max >= radius_min)) {
    throw ConfigError("sample.radius_max = " + FormatValue(radius_max) +
                      ": must be >= sample.radius_min = " + FormatValue(radius_min));
  }
  if (!(2.0 * radius_max < 0.5 * std::min(diameter, height))) {
    throw ConfigError("sample.radius_max = " + FormatValue(radius_max) +
                      ": must be < a quarter of the specimen's smaller dimension");
  }
  RequirePositive("sample.particle_density", particle_density);
  RequireInRange("sample.porosity", porosity, 0.2, 0.9);
  RequireNonNegative("sample.generation_friction", generation_friction);
  RequirePositive("sample.max_generation_friction", max_generation_friction);
  RequireInRange("sample.porosity_tolerance", porosity_tolerance, 1e-5, 0.05);
  RequirePositive("sample.approach_normal_stiffness", approach_normal_stiffness);
  RequirePositive("sample.approach_stiffness_ratio", approach_stiffness_ratio);
  RequireNonNegative("sample.approach_friction", approach_friction);
  RequireInRange("sample.growth_steps", growth_steps, 10, 1e8);
  RequireInRange("sample.max_settle_steps", max_settle_steps, 0, 1e9);
  RequirePositive("sample.settle_force_ratio", settle_force_ratio);
  RequireNonNegative("sample.growth_wall_stress", growth_wall_stress);
  RequireInRange("sample.cloud_porosity", cloud_porosity, std::max(0.62, porosity), 0.95);
  RequireInRange("sample.relax_steps", relax_steps, 0, 1e9);
  RequireInRange("sample.calm_interval", calm_interval, 1, 1e6);
  RequirePositive("sample.relax_overlap_fraction", relax_overlap_fraction);
  if (method == PreparationMethod::kDistribute && auto_generation_friction) {
    throw ConfigError(
        "sample.generation_friction = \"auto\": the distribute method takes the porosity as "
        "nominal and searches nothing; give a number");
  }
}

std::vector<double> DrawSampleRadii(const SampleOptions& options) {
  const double cylinder = kPi * 0.25 * options.diameter * options.diameter * options.height;
  const double solid_target = (1.0 - options.porosity) * cylinder;
  Rng rng(options.seed);
  std::vector<double> radii;
  double solid = 0.0;
  for (;;) {
    const double r = rng.Uniform(options.radius_min, options.radius_max);
    const double v = 4.0 / 3.0 * kPi * r * r * r;
    // Keep the sphere if that brings the solid volume closer to the target than leaving it out.
    if (solid + 0.5 * v > solid_target) break;
    radii.push_back(r);
    solid += v;
  }
  return radii;
}

std::unique_ptr<Engine> BuildCylindricalSample(const SampleOptions& options,
                                               const EngineOptions& engine_options,
                                               const ContactModel& model,
                                               const LinearContactParams& wall_contact,
                                               SampleReport* report) {
  options.Validate();
  ContactModel growth_model = model;
  growth_model.linear.friction = options.generation_friction;
  auto engine = std::make_unique<Engine>(engine_options, growth_model);
  if (options.method == PreparationMethod::kCompaction) {
    PlaceLooseCloud(options, wall_contact, engine.get());
  } else if (options.method == PreparationMethod::kDistribute) {
    DistributeAndRelax(options, wall_contact, engine.get(), report);
  } else {
    GrowByRadiusExpansion(options, wall_contact, engine.get(), report);
  }
  engine->set_contact_model(model);
  if (report != nullptr) {
    report->particles = static_cast<long>(engine->particles().size());
    report->porosity = SamplePorosity(*engine);
    report->contacts_per_particle = ContactsPerParticle(*engine);
  }
  return engine;
}

SampleWalls AddSampleWalls(double radius, double bottom_z, double top_z,
                           const LinearContactParams& wall_contact, Engine* engine) {
  PlaneWall bottom;
  bottom.point = Vec3(0, 0, bottom_z);
  bottom.normal = Vec3(0, 0, 1);
  bottom.half_size = 2.0 * radius;  // side 2 x diameter (docs/paper_facts.md)
  bottom.contact = wall_contact;
  bottom.name = "bottom";
  PlaneWall top = bottom;
  top.point = Vec3(0, 0, top_z);
  top.normal = Vec3(0, 0, -1);
  top.name = "top";
  CylinderWall lateral;
  lateral.radius = radius;
  lateral.contact = wall_contact;
  lateral.name = "lateral";
  SampleWalls walls;
  walls.bottom = engine->AddPlane(bottom);
  walls.top = engine->AddPlane(top);
  walls.lateral = engine->AddCylinder(lateral);
  return walls;
}

double SamplePorosity(const Engine& engine, const SampleWalls& walls) {
  const double height = engine.planes()[walls.top].point.z - engine.planes()[walls.bottom].point.z;
  const double r = engine.cylinders()[walls.lateral].radius;
  return 1.0 - (SolidVolume(engine) - OverlapVolume(engine)) / (kPi * r * r * height);
}

}  // namespace triaxcal::kernel
