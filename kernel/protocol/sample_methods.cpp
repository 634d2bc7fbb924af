#include "kernel/protocol/sample_methods.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "kernel/core/constants.h"
#include "kernel/core/error.h"
#include "kernel/core/rng.h"
#include "kernel/measure/measurements.h"
#include "kernel/protocol/consolidation.h"

namespace triaxcal::kernel {
namespace {

// Spheres placed so far, binned in cubic cells for the overlap tests of random placement.
class PlacementGrid {
 public:
  PlacementGrid(double half_width, double height, double cell)
      : half_width_(half_width), cell_(cell) {
    nx_ = std::max(1, static_cast<int>(std::ceil(2.0 * half_width / cell)));
    nz_ = std::max(1, static_cast<int>(std::ceil(height / cell)));
    cells_.resize(static_cast<std::size_t>(nx_) * nx_ * nz_);
  }
  bool Overlaps(const Vec3& c, double r) const {
    int ix, iy, iz;
    CellOf(c, &ix, &iy, &iz);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = ix + dx, y = iy + dy, z = iz + dz;
          if (x < 0 || y < 0 || z < 0 || x >= nx_ || y >= nx_ || z >= nz_) continue;
          for (const std::size_t k : cells_[Index(x, y, z)]) {
            const double reach = r + radii_[k];
            if (SquaredNorm(centres_[k] - c) < reach * reach) return true;
          }
        }
      }
    }
    return false;
  }
  void Add(const Vec3& c, double r) {
    int ix, iy, iz;
    CellOf(c, &ix, &iy, &iz);
    cells_[Index(ix, iy, iz)].push_back(centres_.size());
    centres_.push_back(c);
    radii_.push_back(r);
  }

 private:
  void CellOf(const Vec3& c, int* ix, int* iy, int* iz) const {
    *ix = std::clamp(static_cast<int>((c.x + half_width_) / cell_), 0, nx_ - 1);
    *iy = std::clamp(static_cast<int>((c.y + half_width_) / cell_), 0, nx_ - 1);
    *iz = std::clamp(static_cast<int>(c.z / cell_), 0, nz_ - 1);
  }
  std::size_t Index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * nx_ + y) * nx_ + x;
  }
  double half_width_, cell_;
  int nx_ = 1, nz_ = 1;
  std::vector<std::vector<std::size_t>> cells_;
  std::vector<Vec3> centres_;
  std::vector<double> radii_;
};

// A uniform random centre for a sphere of radius r inside a cylinder of radius R and height H
// (the sphere wholly inside).
Vec3 RandomCentre(Rng* rng, double R, double H, double r) {
  const double reach = R - r;
  for (;;) {
    const double x = rng->Uniform(-reach, reach), y = rng->Uniform(-reach, reach);
    const double z = rng->Uniform(r, H - r);
    if (x * x + y * y <= reach * reach) return Vec3(x, y, z);
  }
}

// Largest overlap of any listed particle pair, m.
double LargestOverlap(const Engine& engine) {
  double largest = 0.0;
  ForEachListedPair(engine, [&](double ri, double rj, double d) {
    largest = std::max(largest, ri + rj - d);
  });
  return largest;
}

}  // namespace

void StopAllMotion(Engine* engine) {
  Particles& p = engine->particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity[i] = Vec3();
    p.angular_velocity[i] = Vec3();
  }
}

void GrowByRadiusExpansion(const SampleOptions& options, const LinearContactParams& wall_contact,
                           Engine* engine, SampleReport* report) {
  AddSampleWalls(0.5 * options.diameter, 0.0, options.height, wall_contact, engine);

  // Jittered cubic lattice filling the whole vessel: every site half a spacing from the walls,
  // so the small spheres start inside and the growth presses the outer ones against the walls.
  // (Sites kept r_max from the walls left a gap that jammed spheres never closed: a wall layer
  // ~0.08 looser than a servo-compacted packing's and a core denser than the target.)
  const std::vector<double> radii = DrawSampleRadii(options);
  const std::size_t n = radii.size();
  const double radius = 0.5 * options.diameter;
  Rng rng(options.seed ^ 0x9e3779b97f4a7c15ull);
  double spacing = std::cbrt(kPi * radius * radius * options.height / n);
  std::vector<Vec3> sites;
  for (;;) {
    sites.clear();
    const double inner_radius = radius - 0.5 * spacing;
    const int nr = static_cast<int>(inner_radius / spacing) + 1;
    const int nz = static_cast<int>((options.height - spacing) / spacing + 1e-9);
    for (int iz = 0; iz <= nz; ++iz) {
      for (int iy = -nr; iy <= nr; ++iy) {
        for (int ix = -nr; ix <= nr; ++ix) {
          const Vec3 s(ix * spacing, iy * spacing, 0.5 * spacing + iz * spacing);
          if (s.x * s.x + s.y * s.y <= inner_radius * inner_radius) sites.push_back(s);
        }
      }
    }
    if (sites.size() >= n) break;
    spacing *= 0.99;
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
  SampleGauge gauge(engine);
  const ServoOptions servo;
  for (long s = 0; s < options.growth_steps; ++s) {
    engine->ScaleRadii(factor);
    if (options.growth_wall_stress > 0.0) {
      if (engine->time_step() <= 0.0) engine->ResetTimeStep();
      const double max_speed =
          ServoMaxSpeed(*engine, servo, options.growth_wall_stress, wall_contact);
      gauge.ServoPlatens(options.growth_wall_stress, servo, max_speed);
      gauge.ServoLateral(options.growth_wall_stress, servo,
                         max_speed * gauge.radius() / (0.5 * gauge.height()));
    }
    engine->Step();
  }
  for (PlaneWall* wall : {&gauge.top(), &gauge.bottom()}) wall->velocity = Vec3();
  gauge.lateral().radial_velocity = 0.0;
  // Snap to the exact drawn radii (the product of growth factors has round-off).
  Particles& p = engine->particles();
  for (std::size_t i = 0; i < p.size(); ++i) p.SetRadius(i, radii[p.id[i]]);
  engine->ResetTimeStep();
  // Growth leaves rattlers (spheres without contacts) flying inside their cages, where local
  // damping, proportional to force, never stops them. Start the settling from rest.
  StopAllMotion(engine);
  long settle = 0;
  double ratio = 1.0;
  while (settle < options.max_settle_steps) {
    engine->Run(100);
    settle += 100;
    ratio = UnbalancedForceRatio(*engine);
    if (ratio < options.settle_force_ratio) break;
  }
  StopAllMotion(engine);
  if (report != nullptr) {
    report->growth_steps = options.growth_steps;
    report->settle_steps = settle;
    report->force_ratio = ratio;
  }
}

void PlaceLooseCloud(const SampleOptions& options, const LinearContactParams& wall_contact,
                     Engine* engine) {
  std::vector<double> radii = DrawSampleRadii(options);
  // The vessel scaled alike in all directions so that these spheres fill it to cloud_porosity.
  const double scale = std::cbrt((1.0 - options.porosity) / (1.0 - options.cloud_porosity));
  const double R = 0.5 * options.diameter * scale, H = options.height * scale;
  AddSampleWalls(R, 0.0, H, wall_contact, engine);
  std::sort(radii.begin(), radii.end(), std::greater<double>());
  Rng rng(options.seed ^ 0x51ed2701a3c5f00dull);
  PlacementGrid grid(R, H, 2.0 * options.radius_max);
  constexpr int kMaxTries = 100000;
  for (std::size_t k = 0; k < radii.size(); ++k) {
    const double r = radii[k];
    int tries = 0;
    Vec3 c = RandomCentre(&rng, R, H, r);
    while (grid.Overlaps(c, r)) {
      if (++tries == kMaxTries) {
        throw ConfigError("sample.cloud_porosity = " + FormatValue(options.cloud_porosity) +
                          ": sphere " + std::to_string(k + 1) + " of " +
                          std::to_string(radii.size()) + " found no free place in " +
                          std::to_string(kMaxTries) + " tries; use a looser cloud");
      }
      c = RandomCentre(&rng, R, H, r);
    }
    grid.Add(c, r);
    engine->AddParticle(c, r, options.particle_density);
  }
  engine->ResetTimeStep();
}

void DistributeAndRelax(const SampleOptions& options, const LinearContactParams& wall_contact,
                        Engine* engine, SampleReport* report) {
  const std::vector<double> radii = DrawSampleRadii(options);
  const double R = 0.5 * options.diameter, H = options.height;
  AddSampleWalls(R, 0.0, H, wall_contact, engine);
  Rng rng(options.seed ^ 0x2545f4914f6cdd1dull);
  for (const double r : radii) {
    engine->AddParticle(RandomCentre(&rng, R, H, r), r, options.particle_density);
  }
  engine->ResetTimeStep();
  // Relax as PFC's `cycle ... calm`: steps with the velocities zeroed every calm_interval, a
  // damped descent towards the nearest equilibrium that keeps overlapping spheres from flying
  // apart. Done when the overlaps are small or the forces balance (a jammed, over-dense
  // packing keeps overlaps; the servo then lets it expand to the confining stress).
  //
  // The relaxation is frictionless (friction comes back for the consolidation). Relaxed with
  // friction 0.5, the random overlaps pushed apart into a frictional loose packing whatever the
  // nominal porosity (paper size, 300 kPa: nominal 0.32 -> 0.416, 0.45 -> 0.424); frictionless,
  // a nominal porosity below random close packing relaxes into a dense, uniformly compressed
  // packing that unloads nearly elastically, and one above it into a loose cloud that the
  // servo then compacts at the preparation's friction.
  const ContactModel model = engine->contact_model();
  ContactModel frictionless = model;
  frictionless.linear.friction = 0.0;
  engine->set_contact_model(frictionless);
  const double overlap_limit = options.relax_overlap_fraction * options.radius_min;
  constexpr long kCheckInterval = 100;
  long steps = 0;
  while (steps < options.relax_steps) {
    for (long s = 0; s < kCheckInterval; ++s, ++steps) {
      engine->Step();
      if ((steps + 1) % options.calm_interval == 0) StopAllMotion(engine);
    }
    if (LargestOverlap(*engine) < overlap_limit) break;
    if (UnbalancedForceRatio(*engine) < options.settle_force_ratio) break;
  }
  StopAllMotion(engine);
  engine->set_contact_model(model);
  if (report != nullptr) {
    report->growth_steps = 0;
    report->settle_steps = steps;
  }
}

}  // namespace triaxcal::kernel
