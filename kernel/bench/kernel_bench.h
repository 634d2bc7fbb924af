// The kernel benchmark (`triaxcal bench`): the paper's sample (about 9,000 spheres, radius
// 0.85-1.41 mm, density 2700 kg/m^3, kn = 6e4 N/m, kn/ks = 1.33, mu = 0.5, local damping 0.7,
// cylinder 39.1 x 80 mm) jammed at porosity ~0.40, then compressed axially while the stepping
// is timed. A benchmark, never a test: it reports, it does not assert.
#pragma once

#include <memory>

#include "kernel/engine.h"
#include "kernel/protocol/cylindrical_sample.h"

namespace triaxcal::kernel {

struct KernelBenchOptions {
  int threads = 1;
  long steps = 5000;
  // Platen speed during the timed steps, as an axial strain rate, 1/s (about I = 1e-3).
  double axial_strain_rate = 2.0;
  // Contact-bond strength, N (tensile and shear): > 0 installs a bond at every contact of the
  // jammed packing before the timed steps (Table 2 prints 5 kN: none breaks), so the bonded
  // contact law is what is timed. 0 = no bonds, the benchmark.
  double bond_strength = 0.0;
  // The contact law timed, set on the jammed packing before the timed steps (the sample is
  // always made with the linear law, so every law is timed on the same packing): the model
  // (Hertz-Mindlin with G = 100 MPa, nu = 0.3, the walls too) and the rolling friction mu_r
  // (0 = none). The time step is re-derived for the law (Engine::ResetTimeStep).
  ContactModelKind model = ContactModelKind::kLinear;
  double rolling_friction = 0.0;
  // The Hertz law's exponent: 3/2 Hertz-Mindlin, another its power-law form (normal_models.h).
  double normal_exponent = kHertzExponent;
  // Grown in fixed walls (radius expansion at the generation friction), so the builder alone
  // gives a jammed packing to time, the same sample the bench has always timed.
  SampleOptions sample = [] {
    SampleOptions s;
    s.method = PreparationMethod::kRadiusExpansion;
    s.growth_steps = 4000;  // the bench's sample since it exists
    return s;
  }();
  void Validate() const;
};

struct KernelBenchResult {
  long particles = 0;
  int threads = 0;
  long steps = 0;
  double porosity = 0.0;
  double contacts_per_particle = 0.0;  // at the start of the timed steps
  double contacts_per_particle_end = 0.0;
  double time_step_s = 0.0;
  double wall_time_s = 0.0;  // timed steps only
  double cpu_time_s = 0.0;   // CPU time of all threads during the timed steps
  double particle_steps_per_s = 0.0;
  double generation_time_s = 0.0;
  StepTiming timing;  // of the timed steps
  long listed_pairs = 0;
  long bonds_installed = 0;
  long bonds_broken = 0;  // during the timed steps
};

// The bench's sample in a new engine, platens moving, after one untimed step (so the contact list
// and the walls' state are current). `report` may be null.
std::unique_ptr<Engine> BuildBenchEngine(const KernelBenchOptions& options,
                                         SampleReport* report = nullptr);

KernelBenchResult RunKernelBench(const KernelBenchOptions& options);

}  // namespace triaxcal::kernel
