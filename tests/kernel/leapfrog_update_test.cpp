// The particle update (kernel/state/leapfrog_update.cpp) has an AVX path that moves four
// particles at a time and a portable one; the engine uses the first for whole blocks and the
// second for the array's partial last block, so thread-count independence needs both to give the
// same bits. The physics of the update is tested through the engine (engine_physics_test.cpp).
#include "kernel/state/leapfrog_update.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstring>
#include <vector>

#include "kernel/core/rng.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;

namespace {

struct State {
  std::vector<Vec3> force, torque, velocity, angular_velocity, position, reference;
  std::vector<double> inv_mass, inv_inertia, radius;
  std::vector<PackedParticle> rows;

  MotionArrays arrays() {
    return {force.data(),    torque.data(),    velocity.data(), angular_velocity.data(),
            position.data(), reference.data(), inv_mass.data(), inv_inertia.data(),
            radius.data(),   rows.data()};
  }
};

// Random state with the cases the update branches on made common: components at rest (local
// damping does nothing there), negative zeros, forces against and along the motion.
State RandomState(int n) {
  Rng rng(7);
  auto value = [&rng](double scale) {
    const double u = rng.Uniform();
    if (u < 0.15) return 0.0;
    if (u < 0.2) return -0.0;
    return scale * rng.Uniform(-1.0, 1.0);
  };
  auto vec = [&value](double scale) { return Vec3(value(scale), value(scale), value(scale)); };
  State s;
  for (int i = 0; i < n; ++i) {
    s.force.push_back(vec(10.0));
    s.torque.push_back(vec(1e-2));
    s.velocity.push_back(vec(0.1));
    s.angular_velocity.push_back(vec(50.0));
    s.position.push_back(Vec3(rng.Uniform(0, 0.04), rng.Uniform(0, 0.04), rng.Uniform(0, 0.08)));
    s.reference.push_back(s.position.back() + Vec3(value(1e-4), value(1e-4), value(1e-4)));
    s.inv_mass.push_back(1.0 / rng.Uniform(1e-5, 3e-5));
    s.inv_inertia.push_back(1.0 / rng.Uniform(4e-12, 2e-11));
    s.radius.push_back(rng.Uniform(0.85e-3, 1.41e-3));
  }
  // Rows filled with a pattern that no update writes, so a row left unwritten shows.
  s.rows.assign(n, PackedParticle{-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1});
  return s;
}

bool SameBits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

}  // namespace

TEST_CASE("the particle update gives the same bits on the AVX and the portable path", "[kernel]") {
  if (!CpuRuns(SimdPath::kAvx)) {
    // Both runs would take the portable path: a comparison of it with itself. (The AVX-512 path
    // moves particles with the AVX path's code.)
    testing::SkipTest("no AVX path here (a CPU without AVX2 and FMA)");
    return;
  }
  const int n = 4 * 25 + 3;  // whole blocks and a partial one
  for (const bool gravity : {false, true}) {
    INFO("gravity: " << gravity);
    MotionParams m;
    m.dt = 2.1e-6;
    m.local_damping = 0.7;
    if (gravity) m.gravity = Vec3(0.0, 0.0, -9.81);
    State fast = RandomState(n), portable = RandomState(n);
    const MotionArrays a = fast.arrays(), b = portable.arrays();
    for (long first = 0; first < n; first += kMoveBlock) {
      const long count = std::min<long>(kMoveBlock, n - first);
      const double d2_fast = MoveParticleBlock(a, m, first, count, SimdPath::kAvx);
      const double d2_portable = MoveParticleBlock(b, m, first, count, SimdPath::kPortable);
      CHECK(std::memcmp(&d2_fast, &d2_portable, sizeof(double)) == 0);
    }
    CHECK(SameBits(fast.force, portable.force));
    CHECK(SameBits(fast.velocity, portable.velocity));
    CHECK(SameBits(fast.angular_velocity, portable.angular_velocity));
    CHECK(SameBits(fast.position, portable.position));
    // Both write every moved particle's rows, with the same bits (unused lanes 0), and the rows
    // hold the state just computed.
    CHECK(std::memcmp(fast.rows.data(), portable.rows.data(), n * sizeof(PackedParticle)) == 0);
    for (int i = 0; i < n; ++i) {
      const PackedParticle& r = fast.rows[i];
      INFO("particle " << i);
      CHECK(std::memcmp(&r.x, &fast.position[i], sizeof(Vec3)) == 0);
      CHECK(std::memcmp(&r.vx, &fast.velocity[i], sizeof(Vec3)) == 0);
      CHECK(std::memcmp(&r.wx, &fast.angular_velocity[i], sizeof(Vec3)) == 0);
      CHECK(r.radius == fast.radius[i]);
      CHECK(r.unused_v == 0.0);
      CHECK(r.unused_w == 0.0);
    }
    // The update did something: a real test, not two copies left alone.
    const State untouched = RandomState(n);
    CHECK_FALSE(SameBits(fast.position, untouched.position));
  }
}
