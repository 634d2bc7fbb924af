#include "kernel/bench/kernel_bench.h"

#include <omp.h>
#include <time.h>

#include "kernel/core/error.h"
#include "kernel/measure/measurements.h"

namespace triaxcal::kernel {
namespace {

// CPU time of the whole process (all threads), s: on a busy machine it shows the work done even
// when the wall clock also counts time the process waited for a core.
double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

}  // namespace

void KernelBenchOptions::Validate() const {
  RequireInRange("bench.threads", threads, 1, 1024);
  RequireInRange("bench.steps", steps, 1, 1e9);
  RequireNonNegative("bench.axial_strain_rate", axial_strain_rate);
  RequireNonNegative("bench.bond_strength", bond_strength);
  RequireNonNegative("bench.rolling_friction", rolling_friction);
  RequireInRange("bench.normal_exponent", normal_exponent, kMinNormalExponent, kMaxNormalExponent);
  sample.Validate();
}

std::unique_ptr<Engine> BuildBenchEngine(const KernelBenchOptions& options, SampleReport* report) {
  options.Validate();
  EngineOptions engine_options;
  engine_options.threads = options.threads;
  engine_options.local_damping = 0.7;
  ContactModel model;
  model.linear.normal_stiffness = 6e4;
  model.linear.shear_stiffness = 6e4 / 1.33;
  model.linear.friction = 0.5;
  LinearContactParams wall = model.linear;
  wall.friction = 0.0;
  auto engine = BuildCylindricalSample(options.sample, engine_options, model, wall, report);

  // Compress: both platens move towards the middle at half the axial speed each.
  const double height = options.sample.height;
  const double speed = 0.5 * options.axial_strain_rate * height;
  const SampleWalls walls;
  engine->planes()[walls.bottom].velocity = Vec3(0, 0, speed);
  engine->planes()[walls.top].velocity = Vec3(0, 0, -speed);
  engine->Step();  // one untimed step so the list and the walls' state are current
  return engine;
}

KernelBenchResult RunKernelBench(const KernelBenchOptions& options) {
  KernelBenchResult result;
  const double t0 = omp_get_wtime();
  SampleReport report;
  auto engine = BuildBenchEngine(options, &report);
  result.generation_time_s = omp_get_wtime() - t0;

  if (options.bond_strength > 0.0) {
    ContactModel bonded = engine->contact_model();
    bonded.bond.tensile = bonded.bond.shear = options.bond_strength;
    engine->set_contact_model(bonded);
    result.bonds_installed = engine->InstallBonds(0.0);
  }
  if (options.model != ContactModelKind::kLinear || options.rolling_friction > 0.0) {
    ContactModel law = engine->contact_model();
    law.linear.model = options.model;
    law.linear.rolling_friction = options.rolling_friction;
    law.linear.normal_exponent = options.normal_exponent;
    engine->set_contact_model(law);
    for (PlaneWall& wall : engine->planes()) {
      wall.contact.model = options.model;
      wall.contact.normal_exponent = options.normal_exponent;
    }
    for (CylinderWall& wall : engine->cylinders()) {
      wall.contact.model = options.model;
      wall.contact.normal_exponent = options.normal_exponent;
    }
    engine->ResetTimeStep();
  }
  const BondBreaks breaks_before = engine->bond_breaks();
  result.contacts_per_particle = ContactsPerParticle(*engine);
  engine->ResetTiming();
  const double t1 = omp_get_wtime();
  const double c1 = ProcessCpuSeconds();
  engine->Run(options.steps);
  result.wall_time_s = omp_get_wtime() - t1;
  result.cpu_time_s = ProcessCpuSeconds() - c1;

  result.particles = report.particles;
  result.threads = engine->threads();
  result.steps = options.steps;
  result.porosity = report.porosity;
  result.contacts_per_particle_end = ContactsPerParticle(*engine);
  result.time_step_s = engine->time_step();
  result.particle_steps_per_s =
      static_cast<double>(result.particles) * options.steps / result.wall_time_s;
  result.timing = engine->timing();
  result.listed_pairs = static_cast<long>(engine->contacts().size());
  result.bonds_broken = engine->bond_breaks().tensile + engine->bond_breaks().shear -
                        breaks_before.tensile - breaks_before.shear;
  return result;
}

}  // namespace triaxcal::kernel
