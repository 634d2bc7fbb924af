#include "kernel/neighbor/contact_list.h"

#include <omp.h>

#include <algorithm>
#include <utility>

#include "kernel/core/error.h"
#include "kernel/state/particle_split.h"

#if defined(TRIAXCAL_HAVE_AVX_PATH)
#include <immintrin.h>
#endif

namespace triaxcal::kernel {
namespace {

// Whether pair p of the list has a history worth handing over. Read from the arrays, not from a
// ContactHistory copy: GCC tests a copy's two flag bytes with one 16-bit load of the two byte
// stores just made, a failed store-to-load forwarding that cost ~4 % of the bench's whole run.
bool WorthKeeping(const ContactList& list, std::size_t p) {
  return (list.bonded[p] | list.active[p]) != 0 || list.shear_x[p] != 0.0 ||
         list.shear_y[p] != 0.0 || list.shear_z[p] != 0.0;
}

// The list being replaced, as the rebuild reads it: its pairs in the particles' current
// indices. Old particle o is now new_index(o); the particle now at i was old_index(i) (empty maps
// mean no reordering); old particles number old_count (particles added since have no pairs).
struct OldList {
  const ContactList& list;
  const std::int32_t* new_of_old;  // null: identity
  const std::int32_t* old_of_new;  // null: identity
  std::int32_t old_count;

  std::int32_t new_index(std::int32_t o) const { return new_of_old ? new_of_old[o] : o; }
  std::int32_t old_index(std::int32_t i) const { return old_of_new ? old_of_new[i] : i; }
  // The old pairs whose first particle is the particle now at i: [*from, *to).
  void PairsOf(std::int32_t i, std::int32_t* from, std::int32_t* to) const {
    const std::int32_t o = old_index(i);
    *from = o < old_count ? list.own_begin[o] : 0;
    *to = o < old_count ? list.own_begin[o + 1] : 0;
  }
};

using Candidate = ContactListScratch::Candidate;

// Whether particle j's surface is closer than the skin to that of the particle at xi, radius ri.
inline bool WithinSkin(const Vec3* __restrict position, const double* __restrict radius,
                       const Vec3& xi, double ri, double skin, std::int32_t j) {
  const double reach = ri + radius[j] + skin;
  return SquaredNorm(position[j] - xi) < reach * reach;
}

// The candidates j in [from, to) within the skin of particle i (at xi, radius ri), appended to
// found[count...] in increasing order; returns the new count. Every candidate is written and the
// count advanced by the test's outcome: about one candidate in ten is a pair, a branch the
// predictor misses often. found must have room for to - from more entries.
std::size_t ScanRangePortable(const Vec3* __restrict position, const double* __restrict radius,
                              const Vec3& xi, double ri, double skin, std::int32_t from,
                              std::int32_t to, std::int32_t* __restrict found, std::size_t count) {
  for (std::int32_t j = from; j < to; ++j) {
    found[count] = j;
    count += WithinSkin(position, radius, xi, ri, skin, j);
  }
  return count;
}

#if defined(TRIAXCAL_HAVE_AVX_PATH)
// For each 4-bit mask, the lanes whose bit is set, packed to the front (the rest repeat 0).
alignas(16) constexpr std::int32_t kPackedLanes[16][4] = {
    {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {2, 0, 0, 0}, {0, 2, 0, 0},
    {1, 2, 0, 0}, {0, 1, 2, 0}, {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0},
    {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};
// For each 4-bit mask, its number of set bits (a table: __builtin_popcount needs POPCNT, which
// the AVX path's target does not name, or becomes a library call).
constexpr std::size_t kLanesSet[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

// ScanRangePortable four candidates at a time, from the component arrays x, y, z, r (positions
// and radii, padded with three entries past the last particle): the same test in the same
// operations ((dx dx + dy dy) + dz dz < ((ri + rj) + skin)^2, dx = xj - xi), so the same pairs.
// The last group of four is masked to the range. found needs 3 entries of room beyond the
// scalar version's (whole 16-byte stores of four indices).
TRIAXCAL_AVX_FUNCTION std::size_t ScanRangeAvx(
    const double* __restrict x, const double* __restrict y, const double* __restrict z,
    const double* __restrict r, const Vec3& xi, double ri, double skin, std::int32_t from,
    std::int32_t to, std::int32_t* __restrict found, std::size_t count) {
  const __m256d vx = _mm256_set1_pd(xi.x), vy = _mm256_set1_pd(xi.y), vz = _mm256_set1_pd(xi.z);
  const __m256d vr = _mm256_set1_pd(ri), vskin = _mm256_set1_pd(skin);
  for (std::int32_t j = from; j < to; j += 4) {
    const __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(x + j), vx);
    const __m256d dy = _mm256_sub_pd(_mm256_loadu_pd(y + j), vy);
    const __m256d dz = _mm256_sub_pd(_mm256_loadu_pd(z + j), vz);
    const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                     _mm256_mul_pd(dz, dz));
    const __m256d reach = _mm256_add_pd(_mm256_add_pd(vr, _mm256_loadu_pd(r + j)), vskin);
    const int in_range = to - j >= 4 ? 0xF : (1 << (to - j)) - 1;
    const int within =
        _mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(reach, reach), _CMP_LT_OQ)) & in_range;
    const __m128i lanes = _mm_load_si128(reinterpret_cast<const __m128i*>(kPackedLanes[within]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(found + count),
                     _mm_add_epi32(_mm_set1_epi32(j), lanes));
    count += kLanesSet[within];
  }
  return count;
}
#endif

// Partners j > i of particle i within the skin, in increasing order, when particles are in cell
// order. Then the cells with higher indices than i's own (the only ones holding higher particle
// indices) are the upper half of its neighbourhood: the rest of its own row of cells along x,
// the row above in y, and the three rows in the layer above in z. Each row of up to three
// cells holds consecutive particle indices, so the search is five index ranges, without the
// grid's item list.
void ScanCellOrdered(const Particles& p, const CellGrid& grid, double skin,
                     const ContactListScratch& components, SimdPath path, std::int32_t i,
                     std::vector<std::int32_t>* out) {
  const int nx = grid.nx(), ny = grid.ny(), nz = grid.nz();
  const std::int32_t* start = grid.cell_start().data();
  int cx, cy, cz;
  grid.CellCoords(grid.cell_of_particle()[i], &cx, &cy, &cz);
  const int x_lo = std::max(cx - 1, 0), x_hi = std::min(cx + 1, nx - 1);
  std::int32_t from[5], to[5];
  int ranges = 0;
  const auto add_range = [&](std::int32_t a, std::int32_t b) {
    from[ranges] = a;
    to[ranges] = b;
    ++ranges;
  };
  add_range(i + 1, start[(cz * ny + cy) * nx + x_hi + 1]);
  if (cy + 1 < ny) {
    const int row = (cz * ny + cy + 1) * nx;
    add_range(start[row + x_lo], start[row + x_hi + 1]);
  }
  if (cz + 1 < nz) {
    for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, ny - 1); ++y) {
      const int row = ((cz + 1) * ny + y) * nx;
      add_range(start[row + x_lo], start[row + x_hi + 1]);
    }
  }
  std::size_t candidates = 0;
  for (int r = 0; r < ranges; ++r) candidates += static_cast<std::size_t>(to[r] - from[r]);
  const std::size_t base = out->size();
  out->resize(base + candidates + 3);  // + 3: the vector scan's last store of four
  std::int32_t* __restrict found = out->data() + base;
  std::size_t count = 0;
  const Vec3 xi = p.position[i];
  const double ri = p.radius[i];
  const Vec3* position = p.position.data();
  const double* radius = p.radius.data();
  for (int r = 0; r < ranges; ++r) {
#if defined(TRIAXCAL_HAVE_AVX_PATH)
    if (UsesAvxIntrinsics(path)) {
      count = ScanRangeAvx(components.x.data(), components.y.data(), components.z.data(),
                           components.r.data(), xi, ri, skin, from[r], to[r], found, count);
      continue;
    }
#endif
    count = ScanRangePortable(position, radius, xi, ri, skin, from[r], to[r], found, count);
  }
#if !defined(TRIAXCAL_HAVE_AVX_PATH)
  (void)components;
  (void)path;
#endif
  out->resize(base + count);
}

// The same for particles in any order: all 27 cells through the grid's item list, then sorted.
void ScanAnyOrder(const Particles& p, const CellGrid& grid, double skin, std::int32_t i,
                  std::vector<std::int32_t>* out) {
  const std::size_t base = out->size();
  const Vec3 xi = p.position[i];
  const double ri = p.radius[i];
  int cx, cy, cz;
  grid.CellCoords(grid.cell_of_particle()[i], &cx, &cy, &cz);
  const auto& start = grid.cell_start();
  const auto& items = grid.items();
  const Vec3* position = p.position.data();
  const double* radius = p.radius.data();
  for (int z = std::max(cz - 1, 0); z <= std::min(cz + 1, grid.nz() - 1); ++z) {
    for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, grid.ny() - 1); ++y) {
      for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, grid.nx() - 1); ++x) {
        const int c = (z * grid.ny() + y) * grid.nx() + x;
        for (std::int32_t k = start[c]; k < start[c + 1]; ++k) {
          const std::int32_t j = items[k];
          if (j > i && WithinSkin(position, radius, xi, ri, skin, j)) out->push_back(j);
        }
      }
    }
  }
  std::sort(out->begin() + static_cast<std::ptrdiff_t>(base), out->end());
}

bool LowerThenUpper(const ContactListScratch::SwappedPair& a,
                    const ContactListScratch::SwappedPair& b) {
  return a.lower != b.lower ? a.lower < b.lower : a.upper < b.upper;
}

// Hands history h of the pair (i, j) to the share's entry for partner j among particle i's
// pairs found[base, found_end); a bonded pair beyond the skin is appended (returns true).
bool HandOver(std::int32_t j, const ContactHistory& h, std::size_t base, std::size_t found_end,
              ContactListScratch::ThreadShare* share) {
  std::vector<std::int32_t>& second = share->second;
  const auto first_found = second.begin() + static_cast<std::ptrdiff_t>(base);
  const auto last_found = second.begin() + static_cast<std::ptrdiff_t>(found_end);
  const auto it = std::lower_bound(first_found, last_found, j);
  if (it != last_found && *it == j) {
    share->history[static_cast<std::size_t>(it - second.begin())] = h;
  } else if (h.bonded) {
    second.push_back(j);
    share->history.push_back(h);
    return true;
  }
  return false;
}

// Appends particle i's pairs to the share: partners j > i within the skin, each with its
// handed-over history (empty if it had none worth keeping), plus bonded partners beyond the
// skin; sorted by j. The histories come from i's own old pairs whose partner still comes after
// it, and from the swapped pairs (ContactListScratch::swapped) whose lower particle it now is;
// `next_swapped` is the share's cursor into those.
void CollectPairs(const Particles& p, const CellGrid& grid, double skin, bool cell_ordered,
                  const ContactListScratch& scratch, const OldList& old, SimdPath path,
                  std::int32_t i, std::size_t* next_swapped,
                  ContactListScratch::ThreadShare* share) {
  std::vector<std::int32_t>& second = share->second;
  const std::size_t base = second.size();
  if (cell_ordered) {
    ScanCellOrdered(p, grid, skin, scratch, path, i, &second);
  } else {
    ScanAnyOrder(p, grid, skin, i, &second);
  }
  const std::size_t found = second.size();
  share->history.resize(found);  // new entries value-initialised: no history
  // Hand over histories; keep bonded pairs that drifted beyond the skin.
  bool appended = false;
  std::int32_t from, to;
  old.PairsOf(i, &from, &to);
  for (std::int32_t q = from; q < to; ++q) {
    if (!WorthKeeping(old.list, q)) continue;
    const std::int32_t j = old.new_index(old.list.second[q]);
    if (j < i) continue;  // swapped: handed over by particle j
    appended |= HandOver(j, old.list.history(q), base, found, share);
  }
  const std::vector<ContactListScratch::SwappedPair>& swapped = scratch.swapped;
  for (; *next_swapped < swapped.size() && swapped[*next_swapped].lower == i; ++*next_swapped) {
    const ContactListScratch::SwappedPair& s = swapped[*next_swapped];
    ContactHistory h = old.list.history(s.old_pair);
    // The history holds the shear force and the rolling moment on the first particle; the new
    // first particle is the old second, which feels the opposite ones.
    h.shear_force = -h.shear_force;
    h.rolling_moment = -h.rolling_moment;
    appended |= HandOver(s.upper, h, base, found, share);
  }
  if (appended) {  // rare: merge the bonded ones into partner order
    std::vector<Candidate>& sorted = share->candidates;
    sorted.clear();
    for (std::size_t k = base; k < second.size(); ++k) {
      sorted.push_back({second[k], share->history[k]});
    }
    std::sort(sorted.begin(), sorted.end(),
              [](const Candidate& a, const Candidate& b) { return a.j < b.j; });
    for (std::size_t k = base; k < second.size(); ++k) {
      second[k] = sorted[k - base].j;
      share->history[k] = sorted[k - base].history;
    }
  }
  share->first.resize(second.size(), i);
}

}  // namespace

void RebuildContactList(const Particles& particles, const CellGrid& grid, double skin,
                        const std::vector<std::int32_t>& new_index_of_old, int threads,
                        ContactList* list, ContactListScratch* scratch, SimdPath path,
                        const ParticleRanges& ranges) {
  const std::size_t n = particles.size();
  // The old list is read while the new one is collected, and replaced only after every thread
  // is done with it.
  const std::int32_t old_count =
      list->own_begin.empty() ? 0 : static_cast<std::int32_t>(list->own_begin.size() - 1);
  if (!new_index_of_old.empty()) scratch->old_of_new.resize(n);
  const OldList old{*list, new_index_of_old.empty() ? nullptr : new_index_of_old.data(),
                    new_index_of_old.empty() ? nullptr : scratch->old_of_new.data(), old_count};

  // Particle index order equals cell order when the grid lists particles 0, 1, 2, ... in turn.
  bool cell_ordered = true;
  for (std::size_t k = 0; k < n && cell_ordered; ++k) {
    cell_ordered = grid.items()[k] == static_cast<std::int32_t>(k);
  }
  threads = std::max(1, threads);
  if (scratch->shares.size() < static_cast<std::size_t>(threads)) scratch->shares.resize(threads);
  scratch->own_count.resize(n);
  scratch->own_offset.resize(n);
  scratch->separated.resize(n);
  std::int32_t* __restrict own_count = scratch->own_count.data();
  list->run_begin.resize(n + 1);
  std::int32_t* __restrict run_begin = list->run_begin.data();
  // Resizing keeps the old pairs' starts (read below) until the slots are assigned.
  list->own_begin.resize(std::max<std::size_t>(n + 1, list->own_begin.size()));
  const bool component_arrays = cell_ordered && UsesAvxIntrinsics(path);
  if (component_arrays) {  // padded for the scan's last group of four (values never used)
    for (auto* v : {&scratch->x, &scratch->y, &scratch->z, &scratch->r}) {
      v->resize(n + 3);
      std::fill(v->begin() + static_cast<std::ptrdiff_t>(n), v->end(), 0.0);
    }
  }

  // Each thread collects the pairs of a contiguous range of particles; the ranges are joined in
  // particle order, so the list is the same for any thread count. Then each thread copies its
  // share into the list and gives its pairs their contribution slots: particle i's run holds
  // its own pairs (first == i), then its incoming ones (second == i), each in list order, the
  // order its sum adds them. Every step is the serial algorithm's, split at the share borders.
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const int team = omp_get_num_threads();
    // The particle update's ranges, so that each thread lays out the records that it sums.
    const long count = static_cast<long>(n);
    const std::size_t begin = static_cast<std::size_t>(ranges.Begin(count, t, team));
    const std::size_t end = static_cast<std::size_t>(ranges.Begin(count, t + 1, team));
    ContactListScratch::ThreadShare& share = scratch->shares[t];
    share.first.clear();
    share.second.clear();
    share.history.clear();
    share.swapped.clear();
    if (old.old_of_new != nullptr) {
      // Each thread inverts the map for its range of old particles.
      const std::size_t old_begin = new_index_of_old.size() * t / team;
      const std::size_t old_end = new_index_of_old.size() * (t + 1) / team;
      for (std::size_t o = old_begin; o < old_end; ++o) {
        scratch->old_of_new[new_index_of_old[o]] = static_cast<std::int32_t>(o);
      }
#pragma omp barrier
    }
    // Old pairs whose particles swapped order (reordering moved the second before the first):
    // their history goes to the new lower particle, found here in the upper one's old pairs.
    for (std::size_t i = begin; i < end; ++i) {
      std::int32_t from, to;
      old.PairsOf(static_cast<std::int32_t>(i), &from, &to);
      for (std::int32_t q = from; q < to; ++q) {
        const std::int32_t j = old.new_index(list->second[q]);
        if (j < static_cast<std::int32_t>(i) && WorthKeeping(*list, q)) {
          share.swapped.push_back({j, static_cast<std::int32_t>(i), q});
        }
      }
    }
    if (component_arrays) {
      const Vec3* position = particles.position.data();
      for (std::size_t i = begin; i < end; ++i) {
        scratch->x[i] = position[i].x;
        scratch->y[i] = position[i].y;
        scratch->z[i] = position[i].z;
        scratch->r[i] = particles.radius[i];
      }
    }
#pragma omp barrier
#pragma omp single
    {
      // All swapped pairs by lower particle (then upper: every pair once, so a total order
      // whatever the thread count). Few: a pair swaps only when a rebuild moves one of its
      // particles into another cell.
      std::vector<ContactListScratch::SwappedPair>& swapped = scratch->swapped;
      swapped.clear();
      for (int s = 0; s < team; ++s) {
        const auto& part = scratch->shares[s].swapped;
        swapped.insert(swapped.end(), part.begin(), part.end());
      }
      std::sort(swapped.begin(), swapped.end(), LowerThenUpper);
    }  // implied barrier: the swapped pairs and the component arrays are complete
    std::size_t next_swapped = static_cast<std::size_t>(
        std::lower_bound(scratch->swapped.begin(), scratch->swapped.end(),
                         static_cast<std::int32_t>(begin),
                         [](const ContactListScratch::SwappedPair& a, std::int32_t lower) {
                           return a.lower < lower;
                         }) -
        scratch->swapped.begin());
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t before = share.second.size();
      CollectPairs(particles, grid, skin, cell_ordered, *scratch, old, path,
                   static_cast<std::int32_t>(i), &next_swapped, &share);
      own_count[i] = static_cast<std::int32_t>(share.second.size() - before);
    }
    share.incoming.assign(n, 0);
    // Through raw pointers: through the vectors, GCC reloaded their data pointers after every
    // increment (an int store it could not tell from them), ten times slower.
    const std::size_t share_pairs = share.second.size();
    const std::int32_t* __restrict partner = share.second.data();
    std::int32_t* __restrict incoming_count = share.incoming.data();
    for (std::size_t m = 0; m < share_pairs; ++m) ++incoming_count[partner[m]];
#pragma omp barrier
#pragma omp single
    {
      std::size_t pairs = 0;
      for (int s = 0; s < team; ++s) {
        scratch->shares[s].offset = pairs;
        pairs += scratch->shares[s].first.size();
      }
      list->Resize(pairs);
    }  // implied barrier: the list has its size
    const std::size_t offset = share.offset;
    std::copy(share.first.begin(), share.first.end(), list->first.begin() + offset);
    std::copy(share.second.begin(), share.second.end(), list->second.begin() + offset);
    {
      const ContactHistory* __restrict from = share.history.data();
      double* __restrict shear_x = list->shear_x.data() + offset;
      double* __restrict shear_y = list->shear_y.data() + offset;
      double* __restrict shear_z = list->shear_z.data() + offset;
      double* __restrict rolling_x = list->rolling_x.data() + offset;
      double* __restrict rolling_y = list->rolling_y.data() + offset;
      double* __restrict rolling_z = list->rolling_z.data() + offset;
      std::uint8_t* __restrict bonded = list->bonded.data() + offset;
      std::uint8_t* __restrict active = list->active.data() + offset;
      for (std::size_t m = 0; m < share_pairs; ++m) {
        shear_x[m] = from[m].shear_force.x;
        shear_y[m] = from[m].shear_force.y;
        shear_z[m] = from[m].shear_force.z;
        rolling_x[m] = from[m].rolling_moment.x;
        rolling_y[m] = from[m].rolling_moment.y;
        rolling_z[m] = from[m].rolling_moment.z;
        bonded[m] = from[m].bonded;
        active[m] = from[m].active;
      }
    }
    // Run lengths of this thread's particles, and where in its run each group of records
    // starts: its own pairs', then each share's incoming pairs' (shares before it first); each
    // share's incoming count becomes its group's offset. Groups that different threads write
    // are kept kRecordSeparation records apart (ContactList), and so are consecutive runs.
    std::int32_t* __restrict own_offset = scratch->own_offset.data();
    std::uint8_t* __restrict separated = scratch->separated.data();
    std::int32_t records = 0;
    int last_writer = t == 0 ? -1 : team;  // the previous range's last run: another writer
    for (std::size_t i = begin; i < end; ++i) {
      std::int32_t at = 0;
      bool gaps = false;
      const auto place = [&](int writer, std::int32_t count) {
        if (count > 0) {
          if (last_writer >= 0 && last_writer != writer) {
            at += kRecordSeparation;
            gaps = true;
          }
          last_writer = writer;
        }
        const std::int32_t group = at;
        at += count;
        return group;
      };
      own_offset[i] = place(t, own_count[i]);
      for (int s = 0; s < team; ++s) {
        std::int32_t& count = scratch->shares[s].incoming[i];
        count = place(s, count);
      }
      separated[i] = gaps;
      records += at;
      run_begin[i + 1] = records;  // within this range; the earlier ranges' records added below
    }
    share.records = records;
#pragma omp barrier
    // Each range's run starts, offset by the records of the ranges before it: the serial prefix
    // sum's integers, computed where they are used.
    std::int32_t before = 0;
    for (int s = 0; s < t; ++s) before += scratch->shares[s].records;
    if (t == 0) run_begin[0] = 0;
    for (std::size_t i = begin; i < end; ++i) run_begin[i + 1] += before;
#pragma omp barrier
#pragma omp single
    list->PlaceRecords(static_cast<std::size_t>(run_begin[n]));
    // implied barrier: the records have their size
    std::int32_t* __restrict own_slot = list->own_slot.data() + offset;
    std::int32_t* __restrict incoming_slot = list->incoming_slot.data() + offset;
    std::int32_t* __restrict next_incoming = share.incoming.data();
    std::size_t m = 0;
    std::int32_t* __restrict own_begin = list->own_begin.data();
    Contribution* __restrict contribution = list->contribution.data();
    for (std::size_t i = begin; i < end; ++i) {
      // The gaps hold zero records, which no pair writes and the sums add (+0 leaves a sum
      // that starts from +0 as it is, bit for bit).
      if (separated[i]) {
        std::fill(contribution + run_begin[i], contribution + run_begin[i + 1], Contribution{});
      }
      own_begin[i] = static_cast<std::int32_t>(offset + m);
      for (std::int32_t r = 0; r < own_count[i]; ++r, ++m) {
        own_slot[m] = run_begin[i] + own_offset[i] + r;
        const std::int32_t j = share.second[m];
        incoming_slot[m] = run_begin[j] + next_incoming[j]++;
      }
    }
    if (t == team - 1) own_begin[n] = static_cast<std::int32_t>(offset + m);
  }
  list->own_begin.resize(n + 1);
}

void RebuildContactList(const Particles& particles, const CellGrid& grid, double skin,
                        const std::vector<std::int32_t>& new_index_of_old, int threads,
                        ContactList* list) {
  ContactListScratch scratch;
  RebuildContactList(particles, grid, skin, new_index_of_old, threads, list, &scratch);
}

void ContactList::Resize(std::size_t pairs) {
  pair_count = pairs;
  const std::size_t padded = (pairs + kPairPadding - 1) / kPairPadding * kPairPadding;
  first.resize(padded);
  second.resize(padded);
  for (auto* v : {&shear_x, &shear_y, &shear_z, &rolling_x, &rolling_y, &rolling_z}) {
    v->resize(padded);
  }
  own_slot.resize(padded);
  incoming_slot.resize(padded);
  bonded.resize(padded);
  active.resize(padded);
  // Padding pairs repeat pair 0 (or particle 0 with itself in an empty list); their records are
  // placed by PlaceRecords.
  for (std::size_t k = pairs; k < padded; ++k) {
    first[k] = pairs > 0 ? first[0] : 0;
    second[k] = pairs > 0 ? second[0] : 0;
    bonded[k] = 0;
  }
}

void ContactList::PlaceRecords(std::size_t run_records) {
  const std::size_t padded = first.size();
  contribution.resize(run_records + 2 * (padded - pair_count));
  // The padding pairs' results go to records of their own after every particle's run, and are
  // never read.
  for (std::size_t k = pair_count; k < padded; ++k) {
    own_slot[k] = static_cast<std::int32_t>(run_records + 2 * (k - pair_count));
    incoming_slot[k] = static_cast<std::int32_t>(run_records + 2 * (k - pair_count) + 1);
  }
}

std::vector<std::pair<std::int32_t, std::int32_t>> BruteForcePairs(const Particles& p,
                                                                   double skin) {
  std::vector<std::pair<std::int32_t, std::int32_t>> pairs;
  const std::int32_t n = static_cast<std::int32_t>(p.size());
  for (std::int32_t i = 0; i < n; ++i) {
    for (std::int32_t j = i + 1; j < n; ++j) {
      const double reach = p.radius[i] + p.radius[j] + skin;
      if (SquaredNorm(p.position[j] - p.position[i]) < reach * reach) pairs.emplace_back(i, j);
    }
  }
  return pairs;
}

}  // namespace triaxcal::kernel
