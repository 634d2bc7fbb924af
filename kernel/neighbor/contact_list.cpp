#include "kernel/neighbor/contact_list.h"

#include <omp.h>

#include <algorithm>
#include <utility>

#include "kernel/core/error.h"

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

// Buckets the old list's histories worth keeping by the current index of their lower particle,
// each with its partner's current index (scratch->bucket_*).
void BucketOldHistory(const ContactList& old, std::size_t n,
                      const std::vector<std::int32_t>& new_index_of_old,
                      ContactListScratch* scratch) {
  std::vector<std::int32_t>& begin = scratch->bucket_begin;
  std::vector<std::int32_t>& lower = scratch->lower_of_old;
  begin.assign(n + 1, 0);
  lower.assign(old.size(), -1);
  auto remap = [&](std::int32_t k) { return new_index_of_old.empty() ? k : new_index_of_old[k]; };
  for (std::size_t p = 0; p < old.size(); ++p) {
    if (!WorthKeeping(old, p)) continue;
    lower[p] = std::min(remap(old.first[p]), remap(old.second[p]));
    ++begin[lower[p] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) begin[i + 1] += begin[i];
  scratch->bucket_partner.resize(begin[n]);
  scratch->bucket_history.resize(begin[n]);
  scratch->bucket_fill.assign(begin.begin(), begin.end() - 1);
  for (std::size_t p = 0; p < old.size(); ++p) {
    if (lower[p] < 0) continue;
    const std::int32_t a = remap(old.first[p]), c = remap(old.second[p]);
    const std::int32_t slot = scratch->bucket_fill[lower[p]]++;
    scratch->bucket_partner[slot] = std::max(a, c);
    ContactHistory& h = scratch->bucket_history[slot];
    h = old.history(p);
    // The history holds the shear force on the first particle; when reordering swapped the
    // roles, the new first particle feels the opposite force.
    if (a > c) h.shear_force = -h.shear_force;
  }
}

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

// ScanRangePortable four candidates at a time, from the component arrays x, y, z, r (positions
// and radii, padded with three entries past the last particle): the same test in the same
// operations ((dx dx + dy dy) + dz dz < ((ri + rj) + skin)^2, dx = xj - xi), so the same pairs.
// The last group of four is masked to the range. found needs 3 entries of room beyond the
// scalar version's (whole 16-byte stores of four indices).
std::size_t ScanRangeAvx(const double* __restrict x, const double* __restrict y,
                         const double* __restrict z, const double* __restrict r, const Vec3& xi,
                         double ri, double skin, std::int32_t from, std::int32_t to,
                         std::int32_t* __restrict found, std::size_t count) {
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
    count += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(within)));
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
    if (path == SimdPath::kAvx) {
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

// Appends particle i's pairs to the share: partners j > i within the skin, each with its
// handed-over history (empty if it had none worth keeping), plus bonded partners beyond the
// skin; sorted by j.
void CollectPairs(const Particles& p, const CellGrid& grid, double skin, bool cell_ordered,
                  const ContactListScratch& old, SimdPath path, std::int32_t i,
                  ContactListScratch::ThreadShare* share) {
  std::vector<std::int32_t>& second = share->second;
  const std::size_t base = second.size();
  if (cell_ordered) {
    ScanCellOrdered(p, grid, skin, old, path, i, &second);
  } else {
    ScanAnyOrder(p, grid, skin, i, &second);
  }
  const std::size_t found = second.size();
  share->history.resize(found);  // new entries value-initialised: no history
  // Hand over histories; keep bonded pairs that drifted beyond the skin.
  bool appended = false;
  for (std::int32_t s = old.bucket_begin[i]; s < old.bucket_begin[i + 1]; ++s) {
    const std::int32_t j = old.bucket_partner[s];
    const ContactHistory& h = old.bucket_history[s];
    const auto first_found = second.begin() + static_cast<std::ptrdiff_t>(base);
    const auto last_found = second.begin() + static_cast<std::ptrdiff_t>(found);
    const auto it = std::lower_bound(first_found, last_found, j);
    if (it != last_found && *it == j) {
      share->history[static_cast<std::size_t>(it - second.begin())] = h;
    } else if (h.bonded) {
      second.push_back(j);
      share->history.push_back(h);
      appended = true;
    }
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
                        ContactList* list, ContactListScratch* scratch, SimdPath path) {
  const std::size_t n = particles.size();
  BucketOldHistory(*list, n, new_index_of_old, scratch);

  // Particle index order equals cell order when the grid lists particles 0, 1, 2, ... in turn.
  bool cell_ordered = true;
  for (std::size_t k = 0; k < n && cell_ordered; ++k) {
    cell_ordered = grid.items()[k] == static_cast<std::int32_t>(k);
  }
  threads = std::max(1, threads);
  if (scratch->shares.size() < static_cast<std::size_t>(threads)) scratch->shares.resize(threads);
  scratch->own_count.resize(n);
  std::int32_t* __restrict own_count = scratch->own_count.data();
  list->run_begin.resize(n + 1);
  std::int32_t* __restrict run_begin = list->run_begin.data();
  const bool component_arrays = cell_ordered && path == SimdPath::kAvx;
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
    const std::size_t begin = n * t / team, end = n * (t + 1) / team;
    ContactListScratch::ThreadShare& share = scratch->shares[t];
    share.first.clear();
    share.second.clear();
    share.history.clear();
    if (component_arrays) {
      const Vec3* position = particles.position.data();
      for (std::size_t i = begin; i < end; ++i) {
        scratch->x[i] = position[i].x;
        scratch->y[i] = position[i].y;
        scratch->z[i] = position[i].z;
        scratch->r[i] = particles.radius[i];
      }
#pragma omp barrier
    }
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t before = share.second.size();
      CollectPairs(particles, grid, skin, cell_ordered, *scratch, path,
                   static_cast<std::int32_t>(i), &share);
      own_count[i] = static_cast<std::int32_t>(share.second.size() - before);
    }
    share.incoming.assign(n, 0);
    for (const std::int32_t j : share.second) ++share.incoming[j];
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
    for (std::size_t m = 0; m < share.first.size(); ++m) {
      list->first[offset + m] = share.first[m];
      list->second[offset + m] = share.second[m];
      list->set_history(offset + m, share.history[m]);
    }
    // Run lengths of this thread's particles; each share's incoming counts become the offset
    // of its first incoming pair within the particle's incoming pairs (shares before it first).
    for (std::size_t i = begin; i < end; ++i) {
      std::int32_t incoming = 0;
      for (int s = 0; s < team; ++s) {
        std::int32_t& count = scratch->shares[s].incoming[i];
        const std::int32_t here = count;
        count = incoming;
        incoming += here;
      }
      run_begin[i + 1] = own_count[i] + incoming;
    }
#pragma omp barrier
#pragma omp single
    {
      run_begin[0] = 0;
      for (std::size_t i = 0; i < n; ++i) run_begin[i + 1] += run_begin[i];
    }  // implied barrier: every run has its start
    std::int32_t* __restrict own_slot = list->own_slot.data() + offset;
    std::int32_t* __restrict incoming_slot = list->incoming_slot.data() + offset;
    std::int32_t* __restrict next_incoming = share.incoming.data();
    std::size_t m = 0;
    for (std::size_t i = begin; i < end; ++i) {
      for (std::int32_t r = 0; r < own_count[i]; ++r, ++m) {
        own_slot[m] = run_begin[i] + r;
        const std::int32_t j = share.second[m];
        incoming_slot[m] = run_begin[j] + own_count[j] + next_incoming[j]++;
      }
    }
  }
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
  for (auto* v : {&shear_x, &shear_y, &shear_z}) v->resize(padded);
  contribution.resize(2 * padded);
  own_slot.resize(padded);
  incoming_slot.resize(padded);
  bonded.resize(padded);
  active.resize(padded);
  // Padding pairs repeat pair 0 (or particle 0 with itself in an empty list): their results are
  // written to their own records (slots 2 pairs .. 2 padded - 1, after every particle's run) and
  // never read.
  for (std::size_t k = pairs; k < padded; ++k) {
    first[k] = pairs > 0 ? first[0] : 0;
    second[k] = pairs > 0 ? second[0] : 0;
    bonded[k] = 0;
    own_slot[k] = static_cast<std::int32_t>(pairs + k);
    incoming_slot[k] = static_cast<std::int32_t>(padded + k);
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
