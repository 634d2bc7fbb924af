// The Hertz-Mindlin law (contact.model "hertz", kernel/contact/normal_models.h) against its
// analytic answers: the static force-overlap curve, the head-on collision time, Mindlin's
// tangential stiffness on a loaded pair and Coulomb sliding at mu Fn.
#include <catch2/catch.hpp>
#include <cmath>

#include "kernel/contact/linear_contact.h"
#include "kernel/measure/measurements.h"
#include "kernel/protocol/triaxial_test.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

constexpr double kRadius = 1e-3;       // m
constexpr double kShearModulus = 1e8;  // G, Pa
constexpr double kPoissonRatio = 0.3;  // nu
constexpr double kDt = 1e-7;           // s

// E* and G* of two grains of the same material, Pa.
constexpr double kEStar = kShearModulus / (1.0 - kPoissonRatio);
constexpr double kGStar = kShearModulus / (2.0 * (2.0 - kPoissonRatio));

ContactModel HertzModel(double friction) {
  ContactModel m = Model(6e4, 6e4 / 1.33, friction);  // kn, ks: unused by the Hertz law
  m.linear.model = ContactModelKind::kHertz;
  m.linear.shear_modulus = kShearModulus;
  m.linear.poisson_ratio = kPoissonRatio;
  return m;
}

// Two spheres of radii r1 and r2 overlapping by `overlap` along x, the second sliding past the
// first at `slide` m/s along y, both not spinning: the scalar law, one step.
ContactForce PairStep(double r1, double r2, double overlap, double slide, double friction,
                      ContactHistory* h) {
  const Vec3 d(r1 + r2 - overlap, 0, 0);
  const ContactGeometry g = SphereSphereGeometry(d, r1, r2, CentreDistanceOf(d));
  const BodyMotion motion{Vec3(0, slide, 0), Vec3(), Vec3()};
  return LinearContact(g, motion, 1.0, LinearRollingResistance::EffectiveRadius(r1, r2),
                       HertzModel(friction).linear, {}, kDt, h);
}

}  // namespace

TEST_CASE("Hertz: a static pair's force is 4/3 E* sqrt(R*) delta^(3/2)",
          "[kernel][contact][hertz]") {
  const double r1 = kRadius, r2 = 1.3 * kRadius;
  const double r_star = r1 * r2 / (r1 + r2);
  for (const double overlap : {1e-7, 1e-6, 1e-5, 3e-5}) {
    INFO("overlap " << overlap);
    ContactHistory h;
    const ContactForce c = PairStep(r1, r2, overlap, 0.0, 0.5, &h);
    const double expected = 4.0 / 3.0 * kEStar * std::sqrt(r_star) * std::pow(overlap, 1.5);
    // Round-off only: the overlap is a difference of ~2 mm lengths (rounding ~4e-19 m, 4e-12 of
    // the smallest overlap, 6e-12 of its force), then a square root and a few products: 1e-10.
    CHECK(c.normal_spring == Approx(expected).epsilon(1e-10));
    CHECK(c.force.x == Approx(-expected).epsilon(1e-10));  // pushes the first body back
  }
  // A tenfold overlap gives 10^1.5 times the force: not the linear law's tenfold.
  ContactHistory h1, h2;
  const double f1 = PairStep(r1, r2, 1e-6, 0.0, 0.5, &h1).normal_spring;
  const double f2 = PairStep(r1, r2, 1e-5, 0.0, 0.5, &h2).normal_spring;
  CHECK(f2 / f1 == Approx(std::pow(10.0, 1.5)).epsilon(1e-10));
}

TEST_CASE("Mindlin: a loaded pair's shear stiffness is 8 G* sqrt(R* delta), sliding at mu Fn",
          "[kernel][contact][hertz]") {
  const double r1 = kRadius, r2 = kRadius, overlap = 1e-5;
  const double r_star = r1 * r2 / (r1 + r2);
  const double ks = 8.0 * kGStar * std::sqrt(r_star * overlap);
  const double fn = 4.0 / 3.0 * kEStar * std::sqrt(r_star) * std::pow(overlap, 1.5);
  const double mu = 0.5;
  SECTION("sticking: the spring grows by ks per unit of tangential displacement") {
    ContactHistory h;
    const double slide = 1e-3;  // m/s: 1e-10 m a step
    const long steps = 100;
    for (long s = 0; s < steps; ++s) PairStep(r1, r2, overlap, slide, mu, &h);
    const double displacement = slide * kDt * steps;
    REQUIRE(ks * displacement < 0.1 * mu * fn);  // well inside the Coulomb limit
    CHECK(h.shear_force.y == Approx(ks * displacement).epsilon(1e-9));
    CHECK(h.shear_force.x == 0.0);
    CHECK(h.shear_force.z == 0.0);
  }
  SECTION("past the limit: the shear force is mu Fn") {
    ContactHistory h;
    const double slide = 1.0;  // m/s: 1e-7 m a step, a tenth of the elastic range a step
    for (long s = 0; s < 100; ++s) PairStep(r1, r2, overlap, slide, mu, &h);
    CHECK(Norm(h.shear_force) == Approx(mu * fn).epsilon(1e-12));
  }
  SECTION("the linear law at the same kn would differ: the stiffness follows the overlap") {
    ContactHistory thin, thick;
    PairStep(r1, r2, overlap, 1e-3, mu, &thin);
    PairStep(r1, r2, 4.0 * overlap, 1e-3, mu, &thick);
    CHECK(thick.shear_force.y / thin.shear_force.y == Approx(2.0).epsilon(1e-12));
  }
}

TEST_CASE("Hertz: a head-on collision lasts 2.87 (m*^2 / (R* E*^2 v))^(1/5)",
          "[kernel][physics][hertz]") {
  // Two equal spheres meeting head-on at relative speed v: the classical Hertz impact time,
  // 2.868 (m*^2 / (R* E*^2 v))^(1/5) (Johnson, Contact Mechanics, eq. 11.24), elastic: they part
  // at the speed they met.
  const double v = 0.1;  // m/s, each sphere at v / 2
  const double m_star = 0.5 * SphereMass(kRadius), r_star = 0.5 * kRadius;
  const double expected = 2.868 * std::pow(m_star * m_star / (r_star * kEStar * kEStar * v), 0.2);
  const Collision hertz = CollideHeadOn(HertzModel(0.5), kRadius, v, expected / 4000);
  // The step resolves the duration to 1/4000; the constant 2.868 is given to 4 digits: 0.5 %.
  CHECK(hertz.duration == Approx(expected).epsilon(0.005));
  CHECK(hertz.restitution == Approx(1.0).margin(1e-3));
  // The linear law's duration, pi sqrt(m* / kn), is another number at the paper's kn.
  const Collision linear = CollideHeadOn(Model(6e4, 6e4 / 1.33, 0.5), kRadius, v, expected / 4000);
  CHECK(std::fabs(linear.duration / expected - 1.0) > 0.05);
}

TEST_CASE("Hertz walls: the servo reads each wall contact's tangent stiffness 3/2 Fn / delta",
          "[kernel][physics][hertz]") {
  // A sphere pressed into a Hertz floor by `overlap`: the floor's tally sums dFn / d(delta) =
  // 2 E* sqrt(R delta) (R* of a wall contact is the sphere's radius), 3/2 of the secant, which
  // the servo divides the stress error by; the linear law's kn there would misjudge a stiff Hertz
  // wall (G = 1 GPa, 100 kPa: the tangent is ~2.5 times the default kn) and overdrive it.
  const double overlap = 2e-6;
  Engine engine(UndampedOptions(1e-8), HertzModel(0.5));
  PlaneWall floor;
  floor.contact = HertzModel(0.5).linear;
  floor.name = "floor";
  engine.AddPlane(floor);
  engine.AddParticle(Vec3(0, 0, kRadius - overlap), kRadius, kDensity);
  engine.Step();
  const WallTally& tally = engine.walls().tally(0);
  const double force = 4.0 / 3.0 * kEStar * std::sqrt(kRadius) * std::pow(overlap, 1.5);
  REQUIRE(tally.contacts == 1);
  CHECK(tally.normal_force == Approx(force).epsilon(1e-6));  // one 1e-8 s step of motion
  CHECK(tally.stiffness == Approx(2.0 * kEStar * std::sqrt(kRadius * overlap)).epsilon(1e-6));
  CHECK(tally.stiffness == Approx(1.5 * force / overlap).epsilon(1e-6));
  // The servo's speed cap takes the walls' secant stiffness at the force a contact carries
  // under the target stress: below the linear default's where the Hertz wall is stiffer.
  const double d = 2.0 * kRadius, target = 1e5;
  const double secant = floor.contact.SecantNormalStiffness(target * d * d, kRadius);
  const double delta =
      std::cbrt(std::pow(target * d * d / (4.0 / 3.0 * kEStar * std::sqrt(kRadius)), 2));
  CHECK(secant == Approx(target * d * d / delta).epsilon(1e-12));
  LinearContactParams linear = floor.contact;
  linear.model = ContactModelKind::kLinear;
  CHECK(linear.SecantNormalStiffness(target * d * d, kRadius) == linear.normal_stiffness);
}

TEST_CASE("a stiff Hertz sample consolidates and holds its porosity", "[kernel][protocol][hertz]") {
  // G = 1 GPa: Hertz contacts about twice as stiff as the linear default at 100 kPa. With its
  // gain sized from the linear kn, the servo overdrove the walls of the paper's sample, whose
  // consolidation never converged (platens at 99.5 and 89 kPa after 200,000 steps,
  // experiments/contact_models/pressure_hertz.json); this small sample converged even so, so
  // here it guards the Hertz path of preparation, servo and porosity check as a whole.
  TriaxialOptions o = SmallTriaxialTest(16e-3);
  o.contact.linear.model = ContactModelKind::kHertz;
  o.contact.linear.shear_modulus = 1e9;
  o.wall_contact = o.contact.linear;
  o.wall_contact.friction = 0.0;
  o.sample.porosity = 0.41;
  o.sample.porosity_tolerance = 0.005;
  o.axial_strain_end = 0.002;
  o.engine.threads = 1;
  const TriaxialResult r = RunTriaxialTest(o);
  INFO(r.message);
  REQUIRE(r.status == TriaxialStatus::kCompleted);
  CHECK(std::fabs(r.porosity_consolidated - 0.41) <= 0.005);
  // The consolidation ended at the confining stress: the curve's first row (within 2 %, the
  // servo's own tolerance and a step of motion).
  CHECK(r.curve.front().radial_stress == Approx(100e3).epsilon(0.02));
}
