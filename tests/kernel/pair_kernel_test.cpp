// The SIMD force pass (kernel/contact/undamped_pair_kernel.cpp) is the contact law of
// linear_contact.h with its branches turned into selects. Here both evaluate the same pairs, with
// random kinematics and histories, loose and tight contacts, sliding and sticking springs, bonds
// that hold, break in tension and break in shear, and must agree.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <vector>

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

// A jumble of spheres of radius ~1 mm on a grid of spacing 1.9 mm, jittered, so that neighbours
// overlap by up to ~0.4 mm or stand apart within the skin; random velocities, spins and springs.
Scene MakeScene(bool with_bonds) {
  Scene s;
  Rng rng(42);
  for (int x = 0; x < 6; ++x) {
    for (int y = 0; y < 6; ++y) {
      for (int z = 0; z < 6; ++z) {
        const Vec3 at(1.9e-3 * x + rng.Uniform(-0.1e-3, 0.1e-3),
                      1.9e-3 * y + rng.Uniform(-0.1e-3, 0.1e-3),
                      1.9e-3 * z + rng.Uniform(-0.1e-3, 0.1e-3));
        s.particles.Add(at, rng.Uniform(0.9e-3, 1.1e-3), 2700, x * 36 + y * 6 + z);
        const std::size_t i = s.particles.size() - 1;
        s.particles.velocity[i] =
            Vec3(rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05));
        s.particles.angular_velocity[i] =
            Vec3(rng.Uniform(-50, 50), rng.Uniform(-50, 50), rng.Uniform(-50, 50));
      }
    }
  }
  CellGrid grid;
  grid.Build(s.particles, 2.0 * 1.1e-3 + kSkin);
  RebuildContactList(s.particles, grid, kSkin, {}, 1, &s.list);
  for (std::size_t k = 0; k < s.list.size(); ++k) {
    // Springs from nothing up to well past the Coulomb limit of the tightest contact (~12 N).
    const double scale = rng.Uniform() < 0.2 ? 0.0 : rng.Uniform(0.0, 15.0);
    s.list.shear_x[k] = scale * rng.Uniform(-1, 1);
    s.list.shear_y[k] = scale * rng.Uniform(-1, 1);
    s.list.shear_z[k] = scale * rng.Uniform(-1, 1);
    s.list.bonded[k] = with_bonds && rng.Uniform() < 0.6;
  }
  return s;
}

struct PairOutcome {
  Vec3 force, torque_first, torque_second, shear;
  std::uint8_t bonded = 0, active = 0;
  bool sliding = false;  // at the Coulomb limit (from the law)
};

PairOutcome FromKernel(const ContactList& list, std::size_t k) {
  PairOutcome o;
  o.force = list.force(k);
  const Contribution& a = list.contribution[list.own_slot[k]];
  const Contribution& b = list.contribution[list.incoming_slot[k]];
  o.torque_first = Vec3(a.tx, a.ty, a.tz);
  o.torque_second = Vec3(b.tx, b.ty, b.tz);
  o.shear = Vec3(list.shear_x[k], list.shear_y[k], list.shear_z[k]);
  o.bonded = list.bonded[k];
  o.active = list.active[k];
  return o;
}

PairOutcome FromLaw(const Particles& p, const ContactList& list, std::size_t k,
                    const LinearContactParams& law, const BondStrength& bond, BondBreaks* breaks) {
  const std::int32_t i = list.first[k], j = list.second[k];
  const Vec3 d = p.position[j] - p.position[i];
  const double dist = Norm(d);
  const Vec3 n = d * (1.0 / dist);
  const double overlap = p.radius[i] + p.radius[j] - dist;
  const double arm_i = p.radius[i] - 0.5 * overlap, arm_j = p.radius[j] - 0.5 * overlap;
  const Vec3 vrel = p.velocity[j] - p.velocity[i] -
                    Cross(p.angular_velocity[i] * arm_i + p.angular_velocity[j] * arm_j, n);
  ContactHistory h = list.history(k);
  const ContactForce c =
      LinearContact(n, overlap, vrel, p.inv_mass[i] + p.inv_mass[j], law, bond, kDt, &h);
  breaks->tensile += c.event == ContactEvent::kBondBrokeInTension;
  breaks->shear += c.event == ContactEvent::kBondBrokeInShear;
  PairOutcome o;
  o.force = c.force;
  o.torque_first = Cross(n, c.tangential) * arm_i;
  o.torque_second = Cross(n, c.tangential) * arm_j;
  o.shear = h.shear_force;
  o.bonded = h.bonded;
  o.active = h.active;
  o.sliding = h.active && !h.bonded &&
              Norm(h.shear_force) >= law.friction * c.normal_spring * (1.0 - 1e-12);
  return o;
}

// Agreement to 1e-12 of the largest force in play: the two differ only in rounding (the kernel
// may fuse multiply-adds differently), ~1e-16 relative per operation over ~50 operations.
void RequireSame(const Vec3& a, const Vec3& b, double scale) {
  CHECK(std::fabs(a.x - b.x) <= 1e-12 * scale);
  CHECK(std::fabs(a.y - b.y) <= 1e-12 * scale);
  CHECK(std::fabs(a.z - b.z) <= 1e-12 * scale);
}

// The paper's contact law.
LinearContactParams SceneLaw() {
  LinearContactParams law;
  law.normal_stiffness = 6e4;
  law.shear_stiffness = 6e4 / 1.33;
  law.friction = 0.5;
  return law;
}

// Strengths inside the range of the scene's forces, so bonds hold, and break both ways.
BondStrength SceneBond() {
  BondStrength bond;
  bond.tensile = 3.0;
  bond.shear = 8.0;
  return bond;
}

void CompareKernelWithLaw(bool with_bonds) {
  Scene scene = MakeScene(with_bonds);
  const ContactList before = scene.list;
  const LinearContactParams law = SceneLaw();
  const BondStrength bond = SceneBond();
  std::vector<PackedParticle> packed;
  const BondBreaks kernel_breaks = ComputeUndampedPairForces(scene.particles, law, bond, kDt, 2,
                                                             with_bonds, &scene.list, &packed);

  BondBreaks law_breaks;
  int touching = 0, sliding = 0, bonded_after = 0;
  for (std::size_t k = 0; k < before.size(); ++k) {
    const PairOutcome want = FromLaw(scene.particles, before, k, law, bond, &law_breaks);
    const PairOutcome got = FromKernel(scene.list, k);
    INFO("pair " << k);
    CHECK(got.active == want.active);
    CHECK(got.bonded == want.bonded);
    RequireSame(got.force, want.force, 15.0);
    RequireSame(got.shear, want.shear, 15.0);
    RequireSame(got.torque_first, want.torque_first, 15.0 * 1.1e-3);
    RequireSame(got.torque_second, want.torque_second, 15.0 * 1.1e-3);
    touching += want.active;
    bonded_after += want.bonded;
    sliding += want.sliding;
  }
  CHECK(kernel_breaks.tensile == law_breaks.tensile);
  CHECK(kernel_breaks.shear == law_breaks.shear);
  // The scene exercises what it is meant to.
  CHECK(touching > 50);
  CHECK(sliding > 10);
  CHECK(touching < static_cast<int>(before.size()));
  if (with_bonds) {
    CHECK(law_breaks.tensile > 5);
    CHECK(law_breaks.shear > 5);
    CHECK(bonded_after > 20);
  }
}

}  // namespace

TEST_CASE("the SIMD force pass agrees with the contact law on unbonded pairs",
          "[kernel][contact]") {
  CompareKernelWithLaw(false);
}

TEST_CASE("the SIMD force pass agrees with the contact law on bonded pairs", "[kernel][contact]") {
  CompareKernelWithLaw(true);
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
// the portable loops move, so the pass gives the same bits on either path: no tolerance. On a
// build without the AVX path both runs take the portable one and the test says so.
TEST_CASE("the force pass gives the same bits on the AVX and the portable path",
          "[kernel][contact]") {
  if (kFastestSimdPath == SimdPath::kPortable) {
    // Both runs would take the portable path: a comparison of it with itself.
    testing::SkipTest("built without the AVX path (needs -march=native on an AVX2 CPU)");
    return;
  }
  const LinearContactParams law = SceneLaw();
  const BondStrength bond = SceneBond();
  for (const bool with_bonds : {false, true}) {
    INFO("bonds: " << with_bonds);
    Scene fast = MakeScene(with_bonds);
    Scene portable = MakeScene(with_bonds);
    std::vector<PackedParticle> packed_fast, packed_portable;
    const BondBreaks breaks_fast =
        ComputeUndampedPairForces(fast.particles, law, bond, kDt, 2, with_bonds, &fast.list,
                                  &packed_fast, false, kFastestSimdPath);
    const BondBreaks breaks_portable =
        ComputeUndampedPairForces(portable.particles, law, bond, kDt, 2, with_bonds, &portable.list,
                                  &packed_portable, false, SimdPath::kPortable);
    CHECK(breaks_fast.tensile == breaks_portable.tensile);
    CHECK(breaks_fast.shear == breaks_portable.shear);
    CHECK(SameBits(packed_fast, packed_portable));
    CHECK(SameBits(fast.list.shear_x, portable.list.shear_x));
    CHECK(SameBits(fast.list.shear_y, portable.list.shear_y));
    CHECK(SameBits(fast.list.shear_z, portable.list.shear_z));
    CHECK(SameBits(fast.list.active, portable.list.active));
    CHECK(SameBits(fast.list.bonded, portable.list.bonded));
    CHECK(SameBits(fast.list.contribution, portable.list.contribution));
  }
}
