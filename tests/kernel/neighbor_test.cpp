// The cell grid and Verlet list against brute force, and contact history across rebuilds and
// particle reordering.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <set>

#include "kernel/core/rng.h"
#include "kernel/measure/measurements.h"
#include "kernel/neighbor/cell_grid.h"
#include "kernel/neighbor/contact_list.h"
#include "kernel/protocol/cylindrical_sample.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

// A random polydisperse cloud in a 20 mm box; overlaps allowed (only geometry is tested).
void AddRandomCloud(Engine* engine, int count, std::uint64_t seed) {
  Rng rng(seed);
  for (int k = 0; k < count; ++k) {
    engine->AddParticle(Vec3(rng.Uniform(), rng.Uniform(), rng.Uniform()) * 20e-3,
                        rng.Uniform(0.5e-3, 1.4e-3), kDensity);
  }
}

std::set<std::pair<int, int>> ListedPairsById(const Engine& engine) {
  std::set<std::pair<int, int>> pairs;
  const ContactList& c = engine.contacts();
  const auto& id = engine.particles().id;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const int a = id[c.first[k]], b = id[c.second[k]];
    pairs.emplace(std::min(a, b), std::max(a, b));
  }
  return pairs;
}

}  // namespace

TEST_CASE("the cell grid lists exactly the pairs a brute-force search finds",
          "[kernel][neighbor]") {
  for (bool reorder : {false, true}) {
    EngineOptions options;
    options.reorder_particles = reorder;
    options.threads = 2;
    options.skin = 0.2e-3;
    Engine engine(options, Model(6e4, 4.5e4, 0.5));
    AddRandomCloud(&engine, 1500, 7);
    engine.SetTimeStep(1e-9);  // so the step moves nothing measurable
    engine.Step();
    std::set<std::pair<int, int>> brute;
    const auto& id = engine.particles().id;
    for (const auto& [i, j] : BruteForcePairs(engine.particles(), options.skin)) {
      brute.emplace(std::min(id[i], id[j]), std::max(id[i], id[j]));
    }
    INFO("reorder = " << reorder);
    REQUIRE(brute.size() > 1000);
    CHECK(ListedPairsById(engine) == brute);
    // The list is sorted by (first, second) with first < second: the gather relies on it.
    const ContactList& c = engine.contacts();
    for (std::size_t k = 0; k < c.size(); ++k) {
      REQUIRE(c.first[k] < c.second[k]);
      if (k > 0)
        REQUIRE((c.first[k - 1] < c.first[k] ||
                 (c.first[k - 1] == c.first[k] && c.second[k - 1] < c.second[k])));
    }
  }
}

TEST_CASE("the vector candidate scan lists the pairs of the portable one, in the same order",
          "[kernel][neighbor]") {
  // A polydisperse cloud in cell order (the order the engine's reordering keeps, and the only
  // one the vector scan serves), plus a row of equal spheres spaced exactly 2 r + skin apart:
  // pairs right at the skin's edge, where a different rounding of the test would show. Both
  // scans evaluate the same expression in the same operations, so the lists must be equal.
  if (!CpuRuns(SimdPath::kAvx)) {
    testing::SkipTest("no vector scan here (a CPU without AVX2 and FMA)");
    return;
  }
  constexpr double kSkin = 0.2e-3, kRadius = 1e-3;
  Particles particles;
  Rng rng(11);
  for (int k = 0; k < 1200; ++k) {
    particles.Add(Vec3(rng.Uniform(), rng.Uniform(), rng.Uniform()) * 18e-3,
                  rng.Uniform(0.5e-3, 1.4e-3), kDensity, k);
  }
  for (int k = 0; k < 12; ++k) {
    particles.Add(Vec3(k * (2.0 * kRadius + kSkin), 25e-3, 25e-3), kRadius, kDensity, 1200 + k);
  }
  const double cell = 2.0 * 1.4e-3 + kSkin;
  CellGrid grid;
  grid.Build(particles, cell);
  Particles scratch;
  particles.Permute(grid.items(), 1, &scratch);
  grid.Build(particles, cell);
  for (std::size_t k = 0; k < particles.size(); ++k) {
    REQUIRE(grid.items()[k] == static_cast<std::int32_t>(k));  // cell ordered
  }
  for (int threads : {1, 2}) {
    ContactList portable, vector;
    ContactListScratch s1, s2;
    RebuildContactList(particles, grid, kSkin, {}, threads, &portable, &s1, SimdPath::kPortable);
    RebuildContactList(particles, grid, kSkin, {}, threads, &vector, &s2, SimdPath::kAvx);
    INFO("threads = " << threads);
    REQUIRE(portable.size() > 2000);
    CHECK(vector.size() == portable.size());
    CHECK(vector.first == portable.first);
    CHECK(vector.second == portable.second);
    CHECK(vector.run_begin == portable.run_begin);
  }
}

TEST_CASE("each particle's contribution records form one run in the order its sum adds them",
          "[kernel][neighbor]") {
  // The slots are assigned in parallel, each thread for its share of the list: with 3 threads
  // on 1,500 particles the shares' borders fall inside particles' runs of incoming pairs.
  const int threads = GENERATE(1, 2, 3);
  EngineOptions options;
  options.skin = 0.2e-3;
  options.threads = threads;
  Engine engine(options, Model(6e4, 4.5e4, 0.5));
  AddRandomCloud(&engine, 1500, 11);
  engine.SetTimeStep(1e-9);
  engine.Step();
  INFO("threads = " << threads);
  const ContactList& c = engine.contacts();
  const std::size_t n = engine.particles().size(), pairs = c.size();
  REQUIRE(pairs > 1000);
  // Expected run of particle i: slots of the pairs where i is first, then where it is second,
  // each in list order (the fixed summation order that thread-count independence rests on).
  std::vector<std::vector<std::int32_t>> own(n), incoming(n);
  for (std::size_t k = 0; k < pairs; ++k) {
    own[c.first[k]].push_back(c.own_slot[k]);
    incoming[c.second[k]].push_back(c.incoming_slot[k]);
  }
  REQUIRE(c.run_begin.size() == n + 1);
  CHECK(c.run_begin[0] == 0);
  // One thread writes every record: no gaps. More threads: gaps of zero records between the
  // groups that different threads write, which no pair writes and which the sums add.
  if (threads == 1) CHECK(static_cast<std::size_t>(c.run_begin[n]) == 2 * pairs);
  std::vector<char> written(c.contribution.size(), 0);
  for (std::size_t k = 0; k < pairs; ++k) written[c.own_slot[k]] = written[c.incoming_slot[k]] = 1;
  std::size_t gaps = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::int32_t> run = own[i];
    run.insert(run.end(), incoming[i].begin(), incoming[i].end());
    INFO("particle " << i);
    // In order, inside the run, and the run's other slots zero records.
    REQUIRE(std::is_sorted(run.begin(), run.end()));
    REQUIRE(std::adjacent_find(run.begin(), run.end()) == run.end());
    if (!run.empty()) {
      REQUIRE(run.front() >= c.run_begin[i]);
      REQUIRE(run.back() < c.run_begin[i + 1]);
    }
    for (std::int32_t slot = c.run_begin[i]; slot < c.run_begin[i + 1]; ++slot) {
      if (written[slot]) continue;
      ++gaps;
      const Contribution& r = c.contribution[slot];
      REQUIRE(
          (r.fx == 0.0 && r.fy == 0.0 && r.fz == 0.0 && r.tx == 0.0 && r.ty == 0.0 && r.tz == 0.0));
      REQUIRE(!std::signbit(r.fx));  // +0: adding it leaves a sum bit for bit as it was
    }
    REQUIRE(static_cast<std::size_t>(c.run_begin[i + 1] - c.run_begin[i]) >= run.size());
  }
  if (threads == 1) CHECK(gaps == 0);
  if (threads > 1) CHECK(gaps > 0);
  // Padding pairs write past every run, each to slots of its own.
  std::set<std::int32_t> padding_slots;
  for (std::size_t k = pairs; k < c.own_slot.size(); ++k) {
    padding_slots.insert(c.own_slot[k]);
    padding_slots.insert(c.incoming_slot[k]);
  }
  CHECK(padding_slots.size() == 2 * (c.own_slot.size() - pairs));
  if (!padding_slots.empty()) CHECK(*padding_slots.begin() >= static_cast<std::int32_t>(2 * pairs));
  if (!padding_slots.empty()) {
    CHECK(*padding_slots.rbegin() < static_cast<std::int32_t>(c.contribution.size()));
  }
}

TEST_CASE(
    "a rebuild for more threads zeroes the gaps between records that different threads "
    "write",
    "[kernel][neighbor]") {
  // Records left from an earlier list lie where the new list's gaps are: a rebuild must write
  // +0 there (the sums add them), not leave the old values.
  constexpr double kSkin = 0.2e-3;
  Particles particles;
  Rng rng(5);
  for (int k = 0; k < 1500; ++k) {
    particles.Add(Vec3(rng.Uniform(), rng.Uniform(), rng.Uniform()) * 18e-3,
                  rng.Uniform(0.5e-3, 1.4e-3), kDensity, k);
  }
  CellGrid grid;
  grid.Build(particles, 2.0 * 1.4e-3 + kSkin);
  Particles scratch;
  particles.Permute(grid.items(), 1, &scratch);
  grid.Build(particles, 2.0 * 1.4e-3 + kSkin);
  for (int threads : {2, 3}) {
    ContactList list;
    ContactListScratch s;
    RebuildContactList(particles, grid, kSkin, {}, 1, &list, &s);
    REQUIRE(list.size() > 1000);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::fill(list.contribution.begin(), list.contribution.end(),
              Contribution{nan, nan, nan, nan, nan, nan});
    RebuildContactList(particles, grid, kSkin, {}, threads, &list, &s);
    std::vector<char> written(list.contribution.size(), 0);
    for (std::size_t k = 0; k < list.size(); ++k) {
      written[list.own_slot[k]] = written[list.incoming_slot[k]] = 1;
    }
    INFO("threads = " << threads);
    std::size_t gaps = 0;
    for (std::int32_t slot = 0; slot < list.run_begin.back(); ++slot) {
      if (written[slot]) continue;
      ++gaps;
      const Contribution& r = list.contribution[slot];
      INFO("slot " << slot);
      REQUIRE(
          (r.fx == 0.0 && r.fy == 0.0 && r.fz == 0.0 && r.tx == 0.0 && r.ty == 0.0 && r.tz == 0.0));
      REQUIRE(!std::signbit(r.fx));
    }
    CHECK(gaps > 0);
  }
}

TEST_CASE("contact history survives rebuilds and reordering", "[kernel][neighbor]") {
  // The same sheared packing run twice: rebuilding at every step must give the same motion as
  // rebuilding only when the skin requires it.
  auto run = [](bool rebuild_every_step, bool reorder, int steps) {
    EngineOptions options;
    options.threads = 1;
    options.reorder_particles = reorder;
    const SampleOptions sample = SmallSampleOptions();
    const ContactModel model = Model(6e4, 4.5e4, 0.5);
    LinearContactParams wall = model.linear;
    wall.friction = 0.3;  // frictional walls, so wall contacts carry shear history too
    auto built = BuildCylindricalSample(sample, options, model, wall, nullptr);
    Engine& engine = *built;
    // Compress: contacts load, slide and rearrange.
    engine.planes()[1].velocity = Vec3(0, 0, -0.2);
    engine.ResetTiming();
    for (int s = 0; s < steps; ++s) {
      if (rebuild_every_step) engine.RequestRebuild();
      engine.Step();
    }
    REQUIRE(ActiveContactCount(engine) > 100);
    std::vector<Vec3> by_id(engine.particles().size());
    for (std::size_t i = 0; i < by_id.size(); ++i) {
      by_id[engine.particles().id[i]] = engine.particles().position[i];
    }
    return std::make_pair(by_id, engine.timing().rebuilds);
  };
  SECTION("without reordering the sums keep their order: bitwise the same") {
    const auto [lazy, lazy_rebuilds] = run(false, false, 2000);
    const auto [eager, eager_rebuilds] = run(true, false, 2000);
    REQUIRE(eager_rebuilds > 5 * lazy_rebuilds);
    REQUIRE(lazy_rebuilds > 2);
    CHECK(lazy == eager);
  }
  SECTION("with reordering only the order of sums differs: the same to round-off") {
    // Round-off differences grow in a dense packing (it is chaotic), so compare after a short
    // run: 200 steps keep them far below 1e-12 of the particle size.
    const auto [lazy, lazy_rebuilds] = run(false, true, 200);
    const auto [eager, eager_rebuilds] = run(true, true, 200);
    REQUIRE(eager_rebuilds == 200);
    double worst = 0.0;
    for (std::size_t i = 0; i < lazy.size(); ++i) {
      worst = std::max(worst, Norm(lazy[i] - eager[i]));
    }
    CHECK(worst < 1e-3 * 1e-12);
  }
}

TEST_CASE("a bond stays listed when its particles drift beyond the skin", "[kernel][neighbor]") {
  EngineOptions options = UndampedOptions(0.0);
  options.skin = 0.05e-3;
  // Soft springs, so the bond stretches to several skins: peak stretch u / sqrt(kn / m*).
  ContactModel model = Model(600, 450, 0.5);
  model.bond.tensile = 1e6;  // unbreakable here
  model.bond.shear = 1e6;
  Engine engine(options, model);
  engine.AddParticle(Vec3(-1e-3, 0, 0), 1e-3, kDensity);
  engine.AddParticle(Vec3(1e-3, 0, 0), 1e-3, kDensity);
  engine.Step();
  REQUIRE(engine.InstallBonds(1e-9) == 1);
  // Pull them apart fast: the bond stretches far beyond the skin, then pulls them back.
  engine.particles().velocity[0] = Vec3(-2.0, 0, 0);
  engine.particles().velocity[1] = Vec3(2.0, 0, 0);
  double max_gap = 0.0;
  for (int s = 0; s < 4000; ++s) {
    engine.Step();
    const Particles& p = engine.particles();
    max_gap = std::max(max_gap, Norm(p.position[1] - p.position[0]) - 2e-3);
  }
  CHECK(max_gap > 4 * options.skin);
  CHECK(engine.timing().rebuilds > 2);
  REQUIRE(engine.contacts().size() == 1);
  CHECK(engine.contacts().bonded[0] == 1);
}
