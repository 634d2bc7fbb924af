#include "kernel/protocol/cylindrical_sample.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/constants.h"
#include "kernel/core/error.h"
#include "kernel/core/rng.h"
#include "kernel/measure/measurements.h"

namespace triaxcal::kernel {
namespace {

void StopAllMotion(Engine* engine) {
  Particles& p = engine->particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity[i] = Vec3();
    p.angular_velocity[i] = Vec3();
  }
}

}  // namespace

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
  RequirePositive("sample.generation_normal_stiffness", generation_normal_stiffness);
  RequirePositive("sample.generation_stiffness_ratio", generation_stiffness_ratio);
  RequireInRange("sample.growth_steps", growth_steps, 10, 1e8);
  RequireInRange("sample.max_settle_steps", max_settle_steps, 0, 1e9);
  RequirePositive("sample.settle_force_ratio", settle_force_ratio);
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

  AddSampleWalls(0.5 * options.diameter, 0.0, options.height, wall_contact, engine.get());

  // Jittered cubic lattice inside the cylinder, shrunk by the largest radius from every wall.
  const std::vector<double> radii = DrawSampleRadii(options);
  const std::size_t n = radii.size();
  const double inner_radius = 0.5 * options.diameter - options.radius_max;
  const double inner_height = options.height - 2.0 * options.radius_max;
  Rng rng(options.seed ^ 0x9e3779b97f4a7c15ull);
  double spacing = std::cbrt(kPi * inner_radius * inner_radius * inner_height / n);
  std::vector<Vec3> sites;
  for (;;) {
    sites.clear();
    const int nr = static_cast<int>(inner_radius / spacing);
    const int nz = static_cast<int>(inner_height / spacing);
    for (int iz = 0; iz <= nz; ++iz) {
      for (int iy = -nr; iy <= nr; ++iy) {
        for (int ix = -nr; ix <= nr; ++ix) {
          const Vec3 s(ix * spacing, iy * spacing, options.radius_max + iz * spacing);
          if (s.x * s.x + s.y * s.y <= inner_radius * inner_radius) sites.push_back(s);
        }
      }
    }
    if (sites.size() >= n) break;
    spacing *= 0.98;
  }
  // Shuffle the sites (Fisher-Yates with our own RNG, for portability) and take the first n.
  for (std::size_t k = sites.size() - 1; k > 0; --k) {
    const std::size_t m = static_cast<std::size_t>(rng.Uniform() * (k + 1));
    std::swap(sites[k], sites[std::min(m, k)]);
  }
  const double start_scale = std::min(1.0, 0.95 * spacing / (2.0 * options.radius_max));
  const double jitter = 0.5 * (spacing - 2.0 * options.radius_max * start_scale);
  for (std::size_t k = 0; k < n; ++k) {
    Vec3 p = sites[k];
    p.x += jitter * rng.Uniform(-1.0, 1.0);
    p.y += jitter * rng.Uniform(-1.0, 1.0);
    p.z += jitter * rng.Uniform(-1.0, 1.0);
    engine->AddParticle(p, radii[k] * start_scale, options.particle_density);
  }

  // Grow geometrically to full size, then let the packing settle.
  const double factor = std::pow(1.0 / start_scale, 1.0 / options.growth_steps);
  for (long s = 0; s < options.growth_steps; ++s) {
    engine->ScaleRadii(factor);
    engine->Step();
  }
  // Snap to the exact drawn radii (the product of growth factors has round-off).
  Particles& p = engine->particles();
  for (std::size_t i = 0; i < p.size(); ++i) p.SetRadius(i, radii[p.id[i]]);
  engine->ResetTimeStep();
  // Growth leaves rattlers (spheres without contacts) flying inside their cages, where local
  // damping, proportional to force, never stops them. Start the settling from rest.
  StopAllMotion(engine.get());
  long settle = 0;
  double ratio = 1.0;
  while (settle < options.max_settle_steps) {
    engine->Run(100);
    settle += 100;
    ratio = UnbalancedForceRatio(*engine);
    if (ratio < options.settle_force_ratio) break;
  }
  StopAllMotion(engine.get());
  engine->set_contact_model(model);
  if (report != nullptr) {
    report->particles = static_cast<long>(n);
    report->porosity = SamplePorosity(*engine);
    report->growth_steps = options.growth_steps;
    report->settle_steps = settle;
    report->contacts_per_particle = ContactsPerParticle(*engine);
    report->force_ratio = ratio;
  }
  return engine;
}

SampleWalls AddSampleWalls(double radius, double bottom_z, double top_z,
                           const LinearContactParams& wall_contact, Engine* engine) {
  PlaneWall bottom;
  bottom.point = Vec3(0, 0, bottom_z);
  bottom.normal = Vec3(0, 0, 1);
  bottom.half_size = 2.0 * radius;  // side 2 x diameter (FACTS.md)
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
  return 1.0 - SolidVolume(engine) / (kPi * r * r * height);
}

}  // namespace triaxcal::kernel
