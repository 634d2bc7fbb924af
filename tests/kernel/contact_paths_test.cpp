// One contact law (kernel/contact/contact_law.h), three force loops: the scalar LinearContact
// (wall contacts, damped pairs), the SIMD pass (undamped_pair_kernel.cpp) and the benchmark's
// reference loop (ReferencePairLoad). They run the same stage functions, so on the same pairs
// they must give the same bits: forces, torques, shear springs, flags and bond breaks, with no
// tolerance. Here on random kinematics and histories (loose and tight contacts, sliding and
// sticking springs, bonds that hold, break in tension and break in shear), on pairs at the
// rounding edge of touching, and with the SIMD pass on its AVX and its portable path.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <vector>

#include "kernel/bench/reference_loop.h"
#include "kernel/contact/linear_contact.h"
#include "kernel/contact/undamped_pair_kernel.h"
#include "kernel/core/rng.h"
#include "kernel/neighbor/cell_grid.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;

namespace {

constexpr double kDt = 2e-6;      // s
constexpr double kSkin = 0.2e-3;  // m

struct Scene {
  Particles particles;
  ContactList list;
};

Vec3 RandomVector(Rng* rng, double scale) {
  return Vec3(rng->Uniform(-scale, scale), rng->Uniform(-scale, scale),
              rng->Uniform(-scale, scale));
}

// Lists the scene's pairs and gives each a random shear spring (none in one pair of five, else
// up to well past the Coulomb limit of the tightest contact, ~12 N) and, with bonds, a bond in
// three pairs of five.
void ListPairs(bool with_bonds, Rng* rng, Scene* s) {
  CellGrid grid;
  grid.Build(s->particles, 2.0 * 1.41e-3 + kSkin);
  RebuildContactList(s->particles, grid, kSkin, {}, 1, &s->list);
  for (std::size_t k = 0; k < s->list.size(); ++k) {
    const double scale = rng->Uniform() < 0.2 ? 0.0 : rng->Uniform(0.0, 15.0);
    s->list.shear_x[k] = scale * rng->Uniform(-1, 1);
    s->list.shear_y[k] = scale * rng->Uniform(-1, 1);
    s->list.shear_z[k] = scale * rng->Uniform(-1, 1);
    s->list.bonded[k] = with_bonds && rng->Uniform() < 0.6;
  }
}

void AddMoving(const Vec3& at, double radius, Rng* rng, Scene* s) {
  const std::int32_t id = static_cast<std::int32_t>(s->particles.size());
  s->particles.Add(at, radius, 2700, id);
  s->particles.velocity[id] = RandomVector(rng, 0.05);
  s->particles.angular_velocity[id] = RandomVector(rng, 50.0);
}

// A jumble of spheres of radius ~1 mm on a grid of spacing 1.9 mm, jittered, so that neighbours
// overlap by up to ~0.4 mm or stand apart within the skin; random velocities, spins and springs.
Scene JumbleScene(bool with_bonds) {
  Scene s;
  Rng rng(42);
  for (int x = 0; x < 6; ++x) {
    for (int y = 0; y < 6; ++y) {
      for (int z = 0; z < 6; ++z) {
        const Vec3 at = Vec3(1.9e-3 * x, 1.9e-3 * y, 1.9e-3 * z) + RandomVector(&rng, 0.1e-3);
        AddMoving(at, rng.Uniform(0.9e-3, 1.1e-3), &rng, &s);
      }
    }
  }
  ListPairs(with_bonds, &rng, &s);
  return s;
}

constexpr int kEdgePairs = 1000;

// Isolated pairs (10 mm apart) whose centre distance is within a few units in the last place of
// r1 + r2, in random directions: pairs that touch by a rounding error or miss by one.
Scene EdgeScene() {
  Scene s;
  Rng rng(7);
  for (int p = 0; p < kEdgePairs; ++p) {
    const double r1 = rng.Uniform(0.85e-3, 1.41e-3), r2 = rng.Uniform(0.85e-3, 1.41e-3);
    const Vec3 u = RandomVector(&rng, 1.0);
    const double steps = std::floor(rng.Uniform(-6.0, 7.0));  // units of 2^-53 of the reach
    const double distance = (r1 + r2) * (1.0 + steps * std::ldexp(1.0, -53));
    const Vec3 at(10e-3 * (p % 10), 10e-3 * (p / 10 % 10), 10e-3 * (p / 100));
    AddMoving(at, r1, &rng, &s);
    AddMoving(at + u * (distance / Norm(u)), r2, &rng, &s);
  }
  ListPairs(false, &rng, &s);
  return s;
}

// What one loop made of pair k.
struct PairOutcome {
  Vec3 force, torque_first, torque_second, shear, rolling;
  std::uint8_t bonded = 0, active = 0;
  bool sliding = false;  // at the Coulomb limit (the scalar law's outcome only)
};

PairOutcome FromSimdPass(const ContactList& list, std::size_t k) {
  PairOutcome o;
  o.force = list.force(k);
  const Contribution& a = list.contribution[list.own_slot[k]];
  const Contribution& b = list.contribution[list.incoming_slot[k]];
  o.torque_first = Vec3(a.tx, a.ty, a.tz);
  o.torque_second = Vec3(b.tx, b.ty, b.tz);
  o.shear = Vec3(list.shear_x[k], list.shear_y[k], list.shear_z[k]);
  o.rolling = Vec3(list.rolling_x[k], list.rolling_y[k], list.rolling_z[k]);
  o.bonded = list.bonded[k];
  o.active = list.active[k];
  return o;
}

// The engine's scalar loop on pair k (Engine::ComputePairForces without dashpots).
PairOutcome FromScalarLaw(const Particles& p, const ContactList& list, std::size_t k,
                          const LinearContactParams& law, const BondStrength& bond,
                          BondBreaks* breaks) {
  const std::int32_t i = list.first[k], j = list.second[k];
  const Vec3 d = p.position[j] - p.position[i];
  const ContactGeometry g = SphereSphereGeometry(d, p.radius[i], p.radius[j], CentreDistanceOf(d));
  const BodyMotion motion{p.velocity[j] - p.velocity[i], p.angular_velocity[i],
                          p.angular_velocity[j]};
  ContactHistory h = list.history(k);
  const ContactForce c = LinearContact(
      g, motion, p.inv_mass[i] + p.inv_mass[j],
      LinearRollingResistance::EffectiveRadius(p.radius[i], p.radius[j]), law, bond, kDt, &h);
  breaks->tensile += c.event == ContactEvent::kBondBrokeInTension;
  breaks->shear += c.event == ContactEvent::kBondBrokeInShear;
  PairOutcome o;
  o.force = c.force;
  o.torque_first = c.torque_first;
  o.torque_second = c.torque_second;
  o.shear = h.shear_force;
  o.rolling = h.rolling_moment;
  o.bonded = h.bonded;
  o.active = h.active;
  o.sliding = h.active && !h.bonded &&
              Norm(h.shear_force) >= law.friction * c.normal_spring * (1.0 - 1e-12);
  return o;
}

PairOutcome FromReferenceLoop(const Particles& p, ContactList list, std::size_t k,
                              const LinearContactParams& law) {
  const ContactLoad load = ReferencePairLoad(p, LinearContactLaw(law, {}, kDt), k, &list);
  PairOutcome o;
  o.force = load.force;
  o.torque_first = load.torque_first;
  o.torque_second = load.torque_second;
  o.shear = Vec3(list.shear_x[k], list.shear_y[k], list.shear_z[k]);
  o.rolling = Vec3(list.rolling_x[k], list.rolling_y[k], list.rolling_z[k]);
  o.active = list.active[k];
  return o;
}

// Equal values: the loops may differ in the sign of a zero (a spring zeroed by a select is
// x * 0, by an early return +0), which no later sum or product can tell.
bool Same(const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

void CheckSame(const PairOutcome& got, const PairOutcome& want) {
  CHECK(got.active == want.active);
  CHECK(got.bonded == want.bonded);
  CHECK(Same(got.force, want.force));
  CHECK(Same(got.shear, want.shear));
  CHECK(Same(got.rolling, want.rolling));
  CHECK(Same(got.torque_first, want.torque_first));
  CHECK(Same(got.torque_second, want.torque_second));
}

// The paper's contact law.
LinearContactParams SceneLaw() { return testing::Model(6e4, 6e4 / 1.33, 0.5).linear; }

// Strengths inside the range of the scene's forces, so bonds hold, and break both ways.
BondStrength SceneBond() { return BondStrength{3.0, 8.0}; }  // tensile, shear, N

struct Tally {
  int touching = 0, sliding = 0, bonded_after = 0, rolling = 0;
  BondBreaks breaks;
};

// Gives every listed pair a random rolling spring, up to past the rolling limit of the tightest
// contact at mu_r 0.3 (~3e-4 N m), from a generator of its own (the scenes stay as they were).
void AddRollingSprings(Scene* s) {
  Rng rng(99);
  for (std::size_t k = 0; k < s->list.size(); ++k) {
    const double scale = rng.Uniform() < 0.2 ? 0.0 : rng.Uniform(0.0, 5e-3);
    s->list.rolling_x[k] = scale * rng.Uniform(-1, 1);
    s->list.rolling_y[k] = scale * rng.Uniform(-1, 1);
    s->list.rolling_z[k] = scale * rng.Uniform(-1, 1);
  }
}

// Runs the SIMD pass on the scene and compares every pair with the scalar law and, unbonded and
// without rolling friction, with the reference loop.
// The scene's law as Hertz-Mindlin, with grains as stiff as the paper's springs at the scene's
// overlaps (G = 50 MPa: ~3e4 N/m at 0.1 mm).
LinearContactParams HertzSceneLaw() {
  LinearContactParams law = SceneLaw();
  law.model = ContactModelKind::kHertz;
  law.shear_modulus = 50e6;
  law.poisson_ratio = 0.25;
  return law;
}

// The same law in its power-law form, of exponent 2.5 (normal_models.h), with G raised so that
// its stiffness at the scene's overlaps is of the same order.
LinearContactParams PowerLawSceneLaw() {
  LinearContactParams law = HertzSceneLaw();
  law.normal_exponent = 2.5;
  law.shear_modulus = 2e9;
  return law;
}

Tally CompareLoops(Scene scene, bool with_bonds, double rolling_friction = 0.0, bool hertz = false,
                   bool power_law = false) {
  if (rolling_friction > 0.0) AddRollingSprings(&scene);
  const ContactList before = scene.list;
  LinearContactParams law = power_law ? PowerLawSceneLaw() : (hertz ? HertzSceneLaw() : SceneLaw());
  law.rolling_friction = rolling_friction;
  const BondStrength bond = with_bonds ? SceneBond() : BondStrength();
  std::vector<PackedParticle> packed;
  const BondBreaks simd_breaks = ComputeUndampedPairForces(scene.particles, law, bond, kDt, 2,
                                                           with_bonds, &scene.list, &packed);
  Tally tally;
  for (std::size_t k = 0; k < before.size(); ++k) {
    INFO("pair " << k);
    const PairOutcome scalar = FromScalarLaw(scene.particles, before, k, law, bond, &tally.breaks);
    CheckSame(FromSimdPass(scene.list, k), scalar);
    if (!with_bonds && rolling_friction == 0.0 && !hertz) {
      CheckSame(FromReferenceLoop(scene.particles, before, k, law), scalar);
    }
    tally.touching += scalar.active;
    tally.bonded_after += scalar.bonded;
    tally.sliding += scalar.sliding;
    tally.rolling += SquaredNorm(scalar.rolling) > 0.0;
  }
  CHECK(simd_breaks.tensile == tally.breaks.tensile);
  CHECK(simd_breaks.shear == tally.breaks.shear);
  return tally;
}

}  // namespace

TEST_CASE("scalar, SIMD and reference loops give the same bits on unbonded pairs",
          "[kernel][contact]") {
  const Scene scene = JumbleScene(false);
  const Tally t = CompareLoops(scene, false);
  // The scene exercises what it is meant to: touching and apart, sliding.
  CHECK(t.touching > 50);
  CHECK(t.touching < static_cast<int>(scene.list.size()));
  CHECK(t.sliding > 10);
}

TEST_CASE("scalar and SIMD loops give the same bits with rolling resistance",
          "[kernel][contact][rolling]") {
  for (const bool with_bonds : {false, true}) {
    INFO("bonds: " << with_bonds);
    const Tally t = CompareLoops(JumbleScene(with_bonds), with_bonds, 0.3);
    CHECK(t.touching > 50);
    CHECK(t.rolling > 50);  // the rolling springs carry moments
  }
}

TEST_CASE("scalar and SIMD loops give the same bits with the Hertz-Mindlin law",
          "[kernel][contact][hertz]") {
  for (const bool with_bonds : {false, true}) {
    for (const double rolling_friction : {0.0, 0.3}) {
      INFO("bonds: " << with_bonds << ", rolling friction " << rolling_friction);
      const Tally t = CompareLoops(JumbleScene(with_bonds), with_bonds, rolling_friction, true);
      CHECK(t.touching > 50);
      CHECK(t.sliding > 10);
      if (with_bonds) CHECK(t.breaks.tensile + t.breaks.shear > 5);
    }
  }
}

TEST_CASE("scalar and SIMD loops give the same bits with the power-law contact",
          "[kernel][contact][hertz]") {
  for (const bool with_bonds : {false, true}) {
    for (const double rolling_friction : {0.0, 0.3}) {
      INFO("bonds: " << with_bonds << ", rolling friction " << rolling_friction);
      const Tally t =
          CompareLoops(JumbleScene(with_bonds), with_bonds, rolling_friction, true, true);
      CHECK(t.touching > 50);
      CHECK(t.sliding > 10);
      if (with_bonds) CHECK(t.breaks.tensile + t.breaks.shear > 5);
    }
  }
}

TEST_CASE("scalar and SIMD loops give the same bits on bonded pairs", "[kernel][contact][bond]") {
  const Tally t = CompareLoops(JumbleScene(true), true);
  CHECK(t.breaks.tensile > 5);
  CHECK(t.breaks.shear > 5);
  CHECK(t.bonded_after > 20);
}

// Two ways to ask "do they touch?" of the same pair, dist2 < (r1 + r2)^2 and
// (r1 + r2) - sqrt(dist2) > 0, disagree for pairs within rounding of touching; the SIMD pass once
// asked the first and the scalar law the second, so their flags could differ. Every loop now asks
// Touching() of the same overlap.
TEST_CASE("every loop agrees on touching at the rounding edge", "[kernel][contact]") {
  const Scene scene = EdgeScene();
  const Particles& p = scene.particles;
  int edge = 0, touching = 0;
  for (std::size_t k = 0; k < scene.list.size(); ++k) {
    const std::int32_t i = scene.list.first[k], j = scene.list.second[k];
    const Vec3 d = p.position[j] - p.position[i];
    const double reach = p.radius[i] + p.radius[j];
    const double overlap =
        SphereSphereGeometry(d, p.radius[i], p.radius[j], CentreDistanceOf(d)).overlap;
    edge += (SquaredNorm(d) < reach * reach) != Touching(overlap);
    touching += Touching(overlap);
  }
  // The scene holds pairs on both sides, and pairs where the two tests disagree.
  // (About one pair in forty falls between the two tests: 23 here.)
  REQUIRE(scene.list.size() == kEdgePairs);
  CHECK(touching > kEdgePairs / 4);
  CHECK(touching < 3 * kEdgePairs / 4);
  CHECK(edge > 5);
  const Tally t = CompareLoops(scene, false);
  CHECK(t.touching == touching);
}

namespace {

bool SameBits(const void* a, const void* b, std::size_t bytes) {
  return std::memcmp(a, b, bytes) == 0;
}

template <class T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && SameBits(a.data(), b.data(), a.size() * sizeof(T));
}

}  // namespace

// The AVX gather and scatter (packed rows, in-register transposes) must move exactly the values
// the portable loops move, and the loops compiled for AVX2 or AVX-512 must compute what the
// build's own compile computes, so the pass gives the same bits on every path: no tolerance.
TEST_CASE("the force pass gives the same bits on the AVX and the portable path",
          "[kernel][contact]") {
  std::vector<SimdPath> paths;
  for (const SimdPath path : {SimdPath::kAvx, SimdPath::kAvx512}) {
    if (CpuRuns(path)) paths.push_back(path);
  }
  if (paths.empty()) {
    testing::SkipTest("no AVX path here (a CPU without AVX2 and FMA)");
    return;
  }
  const BondStrength bond = SceneBond();
  for (const SimdPath path : paths) {
    for (const bool with_bonds : {false, true}) {
      for (const double rolling_friction : {0.0, 0.3}) {
        for (const int kind : {0, 1, 2}) {  // linear, Hertz-Mindlin, its power-law form
          INFO(SimdPathName(path) << ", bonds: " << with_bonds << ", rolling friction "
                                  << rolling_friction << ", law " << kind);
          LinearContactParams law =
              kind == 2 ? PowerLawSceneLaw() : (kind == 1 ? HertzSceneLaw() : SceneLaw());
          law.rolling_friction = rolling_friction;
          Scene fast = JumbleScene(with_bonds);
          Scene portable = JumbleScene(with_bonds);
          if (rolling_friction > 0.0) {
            AddRollingSprings(&fast);
            AddRollingSprings(&portable);
          }
          std::vector<PackedParticle> packed_fast, packed_portable;
          const BondBreaks breaks_fast = ComputeUndampedPairForces(
              fast.particles, law, bond, kDt, 2, with_bonds, &fast.list, &packed_fast, false, path);
          const BondBreaks breaks_portable = ComputeUndampedPairForces(
              portable.particles, law, bond, kDt, 2, with_bonds, &portable.list, &packed_portable,
              false, SimdPath::kPortable);
          CHECK(breaks_fast.tensile == breaks_portable.tensile);
          CHECK(breaks_fast.shear == breaks_portable.shear);
          CHECK(SameBits(packed_fast, packed_portable));
          CHECK(SameBits(fast.list.shear_x, portable.list.shear_x));
          CHECK(SameBits(fast.list.shear_y, portable.list.shear_y));
          CHECK(SameBits(fast.list.shear_z, portable.list.shear_z));
          CHECK(SameBits(fast.list.rolling_x, portable.list.rolling_x));
          CHECK(SameBits(fast.list.rolling_y, portable.list.rolling_y));
          CHECK(SameBits(fast.list.rolling_z, portable.list.rolling_z));
          CHECK(SameBits(fast.list.active, portable.list.active));
          CHECK(SameBits(fast.list.bonded, portable.list.bonded));
          CHECK(SameBits(fast.list.contribution, portable.list.contribution));
        }
      }
    }
  }
}
