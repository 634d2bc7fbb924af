// The threads' ranges of particles: whole blocks of kMoveBlock (so that every block of the
// particle update is whole but the array's last, whatever the split), in order, covering all.
#include "kernel/state/particle_split.h"

#include <catch2/catch.hpp>
#include <vector>

using namespace triaxcal::kernel;

namespace {

void CheckRanges(const ParticleRanges& r, long n, int team) {
  REQUIRE(r.start.size() == static_cast<std::size_t>(team) + 1);
  CHECK(r.start.front() == 0);
  CHECK(r.start.back() == n);
  for (int t = 0; t < team; ++t) {
    CHECK(r.start[t] <= r.start[t + 1]);
    if (t > 0) CHECK(r.start[t] % kMoveBlock == 0);
    CHECK(r.Begin(n, t, team) == r.start[t]);
  }
}

}  // namespace

TEST_CASE("particle ranges follow the threads' shares in whole blocks", "[kernel][split]") {
  SECTION("equal shares give the equal split") {
    for (long n : {1L, 7L, 8967L, 9000L}) {
      for (int team : {1, 2, 3}) {
        const ParticleRanges r = ParticleRanges::Proportional(n, std::vector<double>(team, 1.0));
        INFO("n = " << n << ", team = " << team);
        CheckRanges(r, n, team);
        for (int t = 0; t <= team; ++t) CHECK(r.start[t] == ParticleSplit(n, t, team));
      }
    }
  }
  SECTION("uneven shares: at the block below") {
    const ParticleRanges r = ParticleRanges::Proportional(8967, {1.0, 3.0});
    CheckRanges(r, 8967, 2);
    // 2242 blocks; a quarter of them is 560.5: 560 blocks, 2240 particles.
    CHECK(r.start[1] == 2240);
    const ParticleRanges three = ParticleRanges::Proportional(1000, {2.0, 1.0, 1.0});
    CheckRanges(three, 1000, 3);
    CHECK(three.start[1] == 500);
    CHECK(three.start[2] == 748);  // 187.5 blocks: 187 * 4
  }
  SECTION("ranges made for another count or team fall back to the equal split") {
    const ParticleRanges r = ParticleRanges::Proportional(8967, {1.0, 3.0});
    CHECK(r.Begin(9000, 1, 2) == ParticleSplit(9000, 1, 2));
    CHECK(r.Begin(8967, 1, 3) == ParticleSplit(8967, 1, 3));
    CHECK(ParticleRanges().Begin(8967, 1, 2) == ParticleSplit(8967, 1, 2));
  }
}
