// The power-law form of the Hertz law (contact.normal_exponent, kernel/contact/normal_models.h)
// against its analytic answers: Fn = 4/3 E* R*^(2 - alpha) delta^alpha, Mindlin's shear
// stiffness on the same factor, the head-on collision time of a power-law spring, the wall
// tally's tangent stiffness, and the vectorizable power it is computed with.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "kernel/contact/linear_contact.h"
#include "kernel/core/constants.h"
#include "kernel/core/vector_pow.h"
#include "kernel/measure/measurements.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

constexpr double kRadius = 1e-3;       // m
constexpr double kShearModulus = 1e9;  // G, Pa
constexpr double kPoissonRatio = 0.25;
constexpr double kDt = 1e-7;  // s
constexpr double kEStar = kShearModulus / (1.0 - kPoissonRatio);
constexpr double kGStar = kShearModulus / (2.0 * (2.0 - kPoissonRatio));

ContactModel PowerLawModel(double exponent, double friction) {
  ContactModel m = Model(6e4, 6e4 / 1.33, friction);  // kn, ks: unused
  m.linear.model = ContactModelKind::kHertz;
  m.linear.shear_modulus = kShearModulus;
  m.linear.poisson_ratio = kPoissonRatio;
  m.linear.normal_exponent = exponent;
  return m;
}

// 4/3 E* R*^(2 - alpha): the force at unit overlap, N / m^alpha.
double ForceCoefficient(double exponent, double r_star) {
  return 4.0 / 3.0 * kEStar * std::pow(r_star, 2.0 - exponent);
}

// Two spheres overlapping by `overlap` along x, the second sliding along y at `slide` m/s.
ContactForce PairStep(double exponent, double r1, double r2, double overlap, double slide,
                      ContactHistory* h) {
  const Vec3 d(r1 + r2 - overlap, 0, 0);
  const ContactGeometry g = SphereSphereGeometry(d, r1, r2, CentreDistanceOf(d));
  const BodyMotion motion{Vec3(0, slide, 0), Vec3(), Vec3()};
  return LinearContact(g, motion, 1.0, LinearRollingResistance::EffectiveRadius(r1, r2),
                       PowerLawModel(exponent, 0.5).linear, {}, kDt, h);
}

}  // namespace

TEST_CASE("vector power: x^p within 2e-14 of std::pow over a contact's range",
          "[kernel][contact][hertz]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    // Overlap over radius from 1e-12 to 3 (far past any contact), exponents 0 to 2.
    const double x = std::pow(10.0, -12.0 + 12.5 * unit(rng));
    const double p = 2.0 * unit(rng);
    worst = std::max(worst, std::fabs(VectorPow(x, p) / std::pow(x, p) - 1.0));
  }
  CHECK(worst < 2e-14);
  CHECK(VectorPow(1.0, 1.5) == 1.0);
  CHECK(VectorPow(0.25, 0.5) == Approx(0.5).epsilon(1e-15));
  CHECK(VectorPow(0.0, 1.5) < 1e-300);  // a contact that just closed carries nothing
}

TEST_CASE("power law: a static pair's force is 4/3 E* R*^(2 - alpha) delta^alpha",
          "[kernel][contact][hertz]") {
  const double r1 = kRadius, r2 = 1.3 * kRadius;
  const double r_star = r1 * r2 / (r1 + r2);
  for (const double exponent : {1.2, 2.0, 2.5, 3.0}) {
    for (const double overlap : {1e-7, 1e-6, 1e-5}) {
      INFO("exponent " << exponent << ", overlap " << overlap);
      ContactHistory h;
      const ContactForce c = PairStep(exponent, r1, r2, overlap, 0.0, &h);
      const double expected = ForceCoefficient(exponent, r_star) * std::pow(overlap, exponent);
      // Round-off: the overlap (4e-12 of the smallest, times alpha) and the power (2e-14).
      CHECK(c.normal_spring == Approx(expected).epsilon(1e-10));
      CHECK(c.force.x == Approx(-expected).epsilon(1e-10));
    }
    // A tenfold overlap gives 10^alpha times the force.
    ContactHistory h1, h2;
    const double f1 = PairStep(exponent, r1, r2, 1e-6, 0.0, &h1).normal_spring;
    const double f2 = PairStep(exponent, r1, r2, 1e-5, 0.0, &h2).normal_spring;
    CHECK(f2 / f1 == Approx(std::pow(10.0, exponent)).epsilon(1e-10));
  }
  // Next to 3/2 the power path meets Hertz's square root (a separate formula at exactly 3/2).
  ContactHistory hertz, near;
  const double f_hertz = PairStep(1.5, r1, r2, 1e-5, 0.0, &hertz).normal_spring;
  const double f_near = PairStep(1.5 + 1e-12, r1, r2, 1e-5, 0.0, &near).normal_spring;
  CHECK(f_near == Approx(f_hertz).epsilon(1e-10));
}

TEST_CASE("power law: the shear stiffness is 8 G* R* (delta / R*)^(alpha - 1)",
          "[kernel][contact][hertz]") {
  const double r1 = kRadius, r2 = kRadius, overlap = 1e-5, exponent = 2.5;
  const double r_star = r1 * r2 / (r1 + r2);
  const double ks = 8.0 * kGStar * r_star * std::pow(overlap / r_star, exponent - 1.0);
  ContactHistory h;
  const double slide = 1e-4;  // m/s: 1e-11 m a step, far inside the Coulomb limit
  const long steps = 100;
  for (long s = 0; s < steps; ++s) PairStep(exponent, r1, r2, overlap, slide, &h);
  const double fn = ForceCoefficient(exponent, r_star) * std::pow(overlap, exponent);
  REQUIRE(ks * slide * kDt * steps < 0.1 * 0.5 * fn);
  CHECK(h.shear_force.y == Approx(ks * slide * kDt * steps).epsilon(1e-9));
  // Four times the overlap: 4^(alpha - 1) = 8 times the stiffness (Hertz's: 2).
  ContactHistory thin, thick;
  PairStep(exponent, r1, r2, overlap, slide, &thin);
  PairStep(exponent, r1, r2, 4.0 * overlap, slide, &thick);
  CHECK(thick.shear_force.y / thin.shear_force.y == Approx(8.0).epsilon(1e-12));
}

TEST_CASE("power law: a head-on collision lasts 2 sqrt(pi) G(1 + b) / G(1/2 + b) dmax / v",
          "[kernel][physics][hertz]") {
  // A spring Fn = K delta^alpha between masses of reduced mass m*, met at relative speed v:
  // energy gives the largest overlap dmax = ((alpha + 1) m* v^2 / (2 K))^(1 / (alpha + 1)), and
  // the time in contact is 2 dmax / v times the integral of (1 - x^(alpha + 1))^(-1/2) over
  // [0, 1], sqrt(pi) G(1 + b) / G(1/2 + b) with b = 1 / (alpha + 1). At alpha = 3/2 that is
  // Hertz's 2.94 dmax / v (Johnson, Contact Mechanics, 11.24). Elastic: they part at v.
  const double v = 0.1;  // m/s
  const double m_star = 0.5 * SphereMass(kRadius), r_star = 0.5 * kRadius;
  for (const double exponent : {1.5, 2.0, 2.5}) {
    INFO("exponent " << exponent);
    const double k = ForceCoefficient(exponent, r_star);
    const double b = 1.0 / (exponent + 1.0);
    const double dmax = std::pow((exponent + 1.0) * m_star * v * v / (2.0 * k), b);
    const double expected =
        2.0 * dmax / v * std::sqrt(kPi) * std::tgamma(1.0 + b) / std::tgamma(0.5 + b);
    const Collision c = CollideHeadOn(PowerLawModel(exponent, 0.5), kRadius, v, expected / 4000);
    // The step resolves the duration to 1/4000 of it (two steps at the ends): 0.1 %.
    CHECK(c.duration == Approx(expected).epsilon(0.001));
    CHECK(c.restitution == Approx(1.0).margin(1e-3));
  }
}

TEST_CASE("power-law walls: the tally's stiffness is the tangent alpha Fn / delta",
          "[kernel][physics][hertz]") {
  const double overlap = 2e-6, exponent = 2.5;
  Engine engine(UndampedOptions(1e-8), PowerLawModel(exponent, 0.5));
  PlaneWall floor;
  floor.contact = PowerLawModel(exponent, 0.5).linear;
  floor.name = "floor";
  engine.AddPlane(floor);
  engine.AddParticle(Vec3(0, 0, kRadius - overlap), kRadius, kDensity);
  engine.Step();
  const WallTally& tally = engine.walls().tally(0);
  const double force = ForceCoefficient(exponent, kRadius) * std::pow(overlap, exponent);
  REQUIRE(tally.contacts == 1);
  CHECK(tally.normal_force == Approx(force).epsilon(1e-6));  // one 1e-8 s step of motion
  CHECK(tally.stiffness == Approx(exponent * force / overlap).epsilon(1e-6));
  // The servo's secant stiffness at a force inverts the law: F / delta(F).
  const double target_force = 0.3;  // N
  const double delta = std::pow(target_force / ForceCoefficient(exponent, kRadius), 1.0 / exponent);
  CHECK(floor.contact.SecantNormalStiffness(target_force, kRadius) ==
        Approx(target_force / delta).epsilon(1e-12));
}
