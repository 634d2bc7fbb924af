// The engine against analytic answers: collisions, restitution, sliding to rolling, a bonded
// pair, resting contact, and conservation laws. Each tolerance states its reason.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "kernel/measure/measurements.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

constexpr double kRadius = 1e-3;  // m
constexpr double kKn = 6e4;       // N/m, Table 2

struct CollisionResult {
  double contact_time = 0.0;  // s
  double restitution = 0.0;   // separation speed / approach speed
};

// Two equal spheres approach head-on at +-0.05 m/s along x (CollideHeadOn).
CollisionResult HeadOnCollision(double damping_ratio, double steps_per_contact) {
  const double m_eff = 0.5 * SphereMass(kRadius);
  const double omega = std::sqrt(kKn / m_eff);
  const double t_contact = 3.14159265358979 / omega;  // undamped estimate, for the step only
  ContactModel model = Model(kKn, kKn / 1.33, 0.5);
  model.linear.normal_damping_ratio = damping_ratio;
  const Collision c = CollideHeadOn(model, kRadius, 0.1, t_contact / steps_per_contact);
  return {c.duration, c.restitution};
}

}  // namespace

TEST_CASE("undamped head-on collision: duration pi sqrt(m*/kn), restitution 1",
          "[kernel][physics]") {
  const CollisionResult r = HeadOnCollision(0.0, 2000);
  const double m_eff = 0.5 * SphereMass(kRadius);
  // Counting steps in contact resolves the duration to one step (1/2000 = 0.05 %): 1 % is loose.
  CHECK(r.contact_time == Approx(3.14159265358979 * std::sqrt(m_eff / kKn)).epsilon(0.01));
  // Leapfrog is symplectic: the only energy error is the half-step at entry and exit, O(dt).
  CHECK(r.restitution == Approx(1.0).margin(1e-3));
}

TEST_CASE("viscous normal damping: restitution exp(-pi zeta / sqrt(1 - zeta^2))",
          "[kernel][physics]") {
  for (double zeta : {0.05, 0.2, 0.5}) {
    const CollisionResult r = HeadOnCollision(zeta, 2000);
    const double expected = std::exp(-3.14159265358979 * zeta / std::sqrt(1 - zeta * zeta));
    INFO("zeta = " << zeta);
    // The analytic value assumes contact ends at zero overlap, as ours does; 2 % covers the
    // one-step resolution of the exit.
    CHECK(r.restitution == Approx(expected).epsilon(0.02));
  }
}

TEST_CASE("a sphere sliding on a plane starts rolling at t = 2 v0 / (7 mu g) with v = 5 v0 / 7",
          "[kernel][physics]") {
  const double mu = 0.3, g = 9.81, v0 = 0.2;
  const double mass = SphereMass(kRadius);
  const double t_roll = 2 * v0 / (7 * mu * g);
  EngineOptions options = UndampedOptions(0.0);
  options.gravity = Vec3(0, 0, -g);
  Engine engine(options, Model(kKn, kKn / 1.33, mu));
  PlaneWall floor;
  floor.contact.normal_stiffness = kKn;
  floor.contact.shear_stiffness = kKn / 1.33;
  floor.contact.friction = mu;
  // Critical damping in the normal direction holds the sphere at its equilibrium overlap.
  floor.contact.normal_damping_ratio = 0.9;
  floor.name = "floor";
  engine.AddPlane(floor);
  const double rest_overlap = mass * g / kKn;
  engine.AddParticle(Vec3(0, 0, kRadius - rest_overlap), kRadius, kDensity);
  engine.particles().velocity[0] = Vec3(v0, 0, 0);
  engine.SetTimeStep(t_roll / 20000);
  double t_slip_end = -1.0, v_at_roll = 0.0;
  double previous_slip = v0, previous_v = v0;
  for (long s = 0; s < 40000; ++s) {
    engine.Step();
    const Particles& p = engine.particles();
    // Slip speed of the contact point: v - omega_y R (rolling without slip when zero).
    const double slip = p.velocity[0].x - p.angular_velocity[0].y * kRadius;
    if (slip <= 0.0) {
      const double f = previous_slip / (previous_slip - slip);  // interpolate inside the step
      t_slip_end = engine.time() - engine.time_step() * (1.0 - f);
      v_at_roll = previous_v + f * (p.velocity[0].x - previous_v);
      break;
    }
    previous_slip = slip;
    previous_v = p.velocity[0].x;
  }
  REQUIRE(t_slip_end > 0.0);
  // The shear spring's elastic stage delays the onset of full friction by ~mu m g / (ks v0)
  // worth of slip (~1e-4 of t_roll here); 1 % is the project's tolerance with ample margin.
  CHECK(t_slip_end == Approx(t_roll).epsilon(0.01));
  CHECK(v_at_roll == Approx(5.0 * v0 / 7.0).epsilon(0.01));
}

TEST_CASE("a sphere resting on a plane under gravity settles at overlap m g / kn",
          "[kernel][physics]") {
  const double g = 9.81;
  EngineOptions options;
  options.gravity = Vec3(0, 0, -g);
  options.reorder_particles = false;
  options.threads = 1;
  Engine engine(options, Model(kKn, kKn / 1.33, 0.5));
  PlaneWall floor;
  floor.contact.normal_stiffness = kKn;
  floor.contact.shear_stiffness = kKn / 1.33;
  floor.name = "floor";
  engine.AddPlane(floor);
  engine.AddParticle(Vec3(0, 0, kRadius + 2e-6), kRadius, kDensity);
  engine.Run(20000);
  const double overlap = kRadius - engine.particles().position[0].z;
  // Local damping removes the bouncing; the static equilibrium is exact, so only the residual
  // oscillation remains (decays by (1 - alpha) per half period): 1e-6 relative is loose.
  CHECK(overlap == Approx(SphereMass(kRadius) * g / kKn).epsilon(1e-6));
  CHECK(engine.planes()[0].tally.normal_force == Approx(SphereMass(kRadius) * g).epsilon(1e-6));
  CHECK(engine.planes()[0].tally.contacts == 1);
}

TEST_CASE("a bonded pair flying apart: holds below its tensile strength, breaks above it",
          "[kernel][physics][bond]") {
  // Two bonded spheres separating at relative speed u stretch the bond to a peak tension
  // u sqrt(kn m*) (undamped oscillator), so u decides analytically whether the bond breaks.
  const double tensile = 0.5;  // N
  const double m_eff = 0.5 * SphereMass(kRadius);
  const double u_break = tensile / std::sqrt(kKn * m_eff);
  for (double fraction : {0.99, 1.01}) {
    ContactModel model = Model(kKn, kKn / 1.33, 0.5);
    model.bond.tensile = tensile;
    model.bond.shear = tensile;
    const double t_contact = 3.14159265358979 * std::sqrt(m_eff / kKn);
    Engine engine(UndampedOptions(t_contact / 2000), model);
    engine.AddParticle(Vec3(-kRadius, 0, 0), kRadius, kDensity);
    engine.AddParticle(Vec3(kRadius, 0, 0), kRadius, kDensity);
    engine.Step();
    REQUIRE(engine.InstallBonds(1e-9) == 1);
    const double u = fraction * u_break;
    engine.particles().velocity[0] = Vec3(-0.5 * u, 0, 0);
    engine.particles().velocity[1] = Vec3(0.5 * u, 0, 0);
    engine.Run(4000);  // two half-periods
    INFO("fraction of the breaking speed: " << fraction);
    if (fraction < 1.0) {
      CHECK(engine.bond_breaks().tensile == 0);
      CHECK(engine.contacts().bonded[0] == 1);
    } else {
      CHECK(engine.bond_breaks().tensile == 1);
      // After the break no force acts: the spheres fly apart at constant speed.
      const Vec3 v1 = engine.particles().velocity[1];
      engine.Run(10);
      CHECK(engine.particles().velocity[1].x == v1.x);
    }
  }
}

TEST_CASE("without damping or walls, momentum is conserved and energy drift falls with dt",
          "[kernel][physics][conservation]") {
  auto run = [](double dt_fraction, Vec3* momentum_error, double* energy_error) {
    // Frictionless: Coulomb sliding dissipates energy, and only the normal springs then store it.
    Engine engine(UndampedOptions(0.0), Model(kKn, kKn / 1.33, 0.0));
    // A 4 x 4 x 4 cloud of spheres with random velocities colliding with each other.
    std::uint64_t state = 12345;
    auto uniform = [&state]() {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      return static_cast<double>(state >> 11) * 0x1.0p-53;
    };
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k) {
          engine.AddParticle(Vec3(i, j, k) * 2.05e-3, kRadius * (0.85 + 0.15 * uniform()),
                             kDensity);
        }
    for (std::size_t i = 0; i < engine.particles().size(); ++i) {
      engine.particles().velocity[i] = Vec3(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
      engine.particles().angular_velocity[i] = Vec3(uniform() - 0.5, 0, 0) * 100.0;
    }
    engine.SetTimeStep(dt_fraction * engine.CriticalTimeStep());
    const Vec3 p0 = LinearMomentum(engine);
    const double e0 = KineticEnergy(engine) + ContactStrainEnergy(engine);
    const long steps = static_cast<long>(std::lround(2e-3 / engine.time_step()));  // 2 ms
    double worst = 0.0;
    for (long s = 0; s < steps; ++s) {
      engine.Step();
      worst = std::max(worst, std::fabs(KineticEnergy(engine) + ContactStrainEnergy(engine) - e0));
    }
    REQUIRE(engine.contacts().size() > 0);
    *momentum_error = LinearMomentum(engine) - p0;
    *energy_error = worst / e0;
  };
  Vec3 dp_coarse, dp_fine;
  double de_coarse = 0.0, de_fine = 0.0;
  run(0.1, &dp_coarse, &de_coarse);
  run(0.025, &dp_fine, &de_fine);
  // Momentum (friction does not matter here, but the test is frictionless): each pair force enters
  // both particles with opposite signs, so the total changes only by round-off: 64 particles of
  // ~1e-5 kg at ~0.5 m/s give |p| ~ 1e-5; allow 1e-15 kg m/s.
  CHECK(Norm(dp_coarse) < 1e-15);
  CHECK(Norm(dp_fine) < 1e-15);
  // Energy: the error of a symplectic step falls with dt (dt/4 should reduce it ~4 to 16 times;
  // ask for at least 3 to be robust to where collisions fall in the steps).
  INFO("relative energy error at 0.1 and 0.025 of the critical step: " << de_coarse << ", "
                                                                       << de_fine);
  CHECK(de_fine < de_coarse / 3.0);
  CHECK(de_coarse < 0.05);
}

TEST_CASE("a time step above critical is refused with the limit in the message",
          "[kernel][validation]") {
  Engine engine(UndampedOptions(0.0), Model(kKn, kKn / 1.33, 0.5));
  engine.AddParticle(Vec3(), kRadius, kDensity);
  const double critical = engine.CriticalTimeStep();
  CHECK_THROWS_WITH(engine.SetTimeStep(1.5 * critical),
                    Catch::Contains("engine.time_step") && Catch::Contains("critical"));
  CHECK_NOTHROW(engine.SetTimeStep(0.5 * critical));
}

TEST_CASE("the critical step is 1 / omega of the fastest one-contact mode, rotation included",
          "[kernel][validation]") {
  // omega^2 = max(kn, (1 + m r^2 / I) ks) / m with I = 0.4 m r^2 (engine.cpp): 3.5 ks / m once
  // kn / ks < 3.5. Only round-off separates the formula from the code: 1e-12.
  const double mass = SphereMass(kRadius);
  auto critical = [&](double kn, double ks, const PlaneWall* wall) {
    Engine engine(UndampedOptions(0.0), Model(kn, ks, 0.5));
    if (wall) engine.AddPlane(*wall);
    engine.AddParticle(Vec3(0, 0, 1e-2), 1.2 * kRadius, kDensity);  // the heavier one
    engine.AddParticle(Vec3(), kRadius, kDensity);
    return engine.CriticalTimeStep();
  };
  SECTION("kn / ks = 1.33: the tangential spring and rotation, 1.62 times faster than normal") {
    CHECK(critical(kKn, kKn / 1.33, nullptr) ==
          Approx(std::sqrt(mass / (3.5 * kKn / 1.33))).epsilon(1e-12));
  }
  SECTION("kn / ks = 5: the normal spring, sqrt(m_min / kn), bit for bit as before") {
    CHECK(critical(kKn, kKn / 5.0, nullptr) == std::sqrt(mass / kKn));
  }
  SECTION("a stiffer wall sets it, its shear spring with rotation too") {
    PlaneWall wall;
    wall.contact.normal_stiffness = 2.0 * kKn;
    wall.contact.shear_stiffness = 2.0 * kKn;  // 3.5 x 2 kn: the fastest
    CHECK(critical(kKn, kKn / 5.0, &wall) == Approx(std::sqrt(mass / (7.0 * kKn))).epsilon(1e-12));
    wall.contact.shear_stiffness = 0.1 * kKn;  // now its normal spring, 2 kn
    CHECK(critical(kKn, kKn / 5.0, &wall) == Approx(std::sqrt(mass / (2.0 * kKn))).epsilon(1e-12));
  }
  SECTION("no particles: no limit") {
    Engine engine(UndampedOptions(0.0), Model(kKn, kKn, 0.5));
    CHECK(engine.CriticalTimeStep() == std::numeric_limits<double>::infinity());
  }
}

TEST_CASE("a sphere on a plane rocks stably just below 2 x the critical step, not just above",
          "[kernel][physics]") {
  // One sticking wall contact, kn / ks = 1.33: the fastest mode is the shear spring against the
  // rotation it drives, omega^2 = 3.5 ks / m (the normal mode, kn / m, is 1.62 times slower).
  // The critical step is 1 / omega, and central differences are stable up to 2 / omega: at
  // 0.97 of that the motion stays bounded, at 1.03 it grows by ~1.6 a step. The contact point is
  // at r - m g / (2 kn), 1e-6 r nearer the centre than the formula's r: negligible against 3 %.
  const double g = 9.81, ks = kKn / 1.33;
  const double mass = SphereMass(kRadius);
  auto largest_energy_ratio = [&](double step_over_limit) {
    EngineOptions options = UndampedOptions(0.0);
    options.gravity = Vec3(0, 0, -g);
    Engine engine(options, Model(kKn, ks, 0.5));
    PlaneWall floor;
    floor.contact.normal_stiffness = kKn;
    floor.contact.shear_stiffness = ks;
    floor.contact.friction = 1e6;  // sticks: the linear spring is the whole law
    floor.name = "floor";
    engine.AddPlane(floor);
    engine.AddParticle(Vec3(0, 0, kRadius - mass * g / kKn), kRadius, kDensity);
    const double critical = engine.CriticalTimeStep();
    REQUIRE(critical == Approx(std::sqrt(mass / (3.5 * ks))).epsilon(1e-12));
    // The engine refuses any step above 1 / omega, so the step stays at that and the shear
    // springs stiffen instead (omega dt depends on ks dt^2 only); the normal spring and with it
    // the resting overlap stay, at omega_n dt = sqrt(1.33 / 3.5) = 0.62.
    engine.SetTimeStep(critical);
    const double scale = (2.0 * step_over_limit) * (2.0 * step_over_limit);
    ContactModel stiffer = engine.contact_model();
    stiffer.linear.shear_stiffness *= scale;
    engine.set_contact_model(stiffer);
    engine.planes()[0].contact.shear_stiffness *= scale;
    engine.Run(1);
    engine.particles().velocity[0] = Vec3(1e-6, 0, 0);  // a small push along the floor
    const double initial = KineticEnergy(engine);
    double largest = initial;
    for (int k = 0; k < 400; ++k) {
      engine.Step();
      largest = std::max(largest, KineticEnergy(engine));
    }
    return largest / initial;
  };
  // Bounded: the half-step kinetic energy of a leapfrog oscillator swings more near its limit
  // (up to ~1 / (1 - (omega dt / 2)^2), 17 at 0.97); unstable: 1.6^400.
  CHECK(largest_energy_ratio(0.97) < 50.0);
  CHECK(largest_energy_ratio(1.03) > 1e10);
}
