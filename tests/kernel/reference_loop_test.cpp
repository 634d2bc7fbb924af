// The benchmark's plain reference loop (kernel/bench/reference_loop.h) must step the same physics
// as the engine, or its speed says nothing about the engine's. Not a timing test.
#include "kernel/bench/reference_loop.h"

#include <catch2/catch.hpp>
#include <cmath>

using namespace triaxcal::kernel;

TEST_CASE("reference loop steps the bench's physics: contacts and platen force as the engine's",
          "[bench]") {
  KernelBenchOptions o;
  o.steps = 2000;
  // A small bench sample (~1,000 spheres): seconds, not the paper size.
  o.sample.diameter = 12e-3;
  o.sample.height = 24e-3;
  o.sample.radius_min = 0.5e-3;
  o.sample.radius_max = 0.8e-3;
  o.sample.growth_steps = 2000;
  const ReferenceLoopResult r = RunReferenceLoop(o);
  REQUIRE(r.particles > 500);
  REQUIRE(r.rebuilds >= 1);
  // The sample stays jammed between the walls: it keeps its contacts (the bench's ~5 per
  // particle), and the platen force it reports is the engine's from the same start. The two runs
  // differ only in the order of floating-point sums, which chaos amplifies over long runs; after
  // 2,000 steps they agree to ~0.01 % (5e-5 measured), and 1 % is far below what a wrong sign or
  // factor in a force gives.
  CHECK(r.touching_per_particle > 4.0);
  CHECK(r.touching_per_particle_end > 4.0);
  REQUIRE(r.engine_top_platen_force_n > 0.0);
  CHECK(std::fabs(r.top_platen_force_n / r.engine_top_platen_force_n - 1.0) < 0.01);
}
