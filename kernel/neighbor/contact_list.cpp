#include "kernel/neighbor/contact_list.h"

#include <omp.h>

#include <algorithm>
#include <utility>

#include "kernel/core/error.h"

namespace triaxcal::kernel {
namespace {

// Old histories worth keeping, bucketed by the current index of their lower particle.
struct HistoryBuckets {
  std::vector<std::int32_t> begin;  // size n + 1
  std::vector<std::int32_t> partner;
  std::vector<ContactHistory> history;
};

bool Worth(const ContactHistory& h) {
  return h.bonded || h.active || h.shear_force.x != 0.0 || h.shear_force.y != 0.0 ||
         h.shear_force.z != 0.0;
}

HistoryBuckets BucketOldHistory(const ContactList& old, std::size_t n,
                                const std::vector<std::int32_t>& new_index_of_old) {
  HistoryBuckets b;
  b.begin.assign(n + 1, 0);
  auto remap = [&](std::int32_t k) { return new_index_of_old.empty() ? k : new_index_of_old[k]; };
  std::vector<std::int32_t> lo_of(old.size(), -1);
  for (std::size_t p = 0; p < old.size(); ++p) {
    if (!Worth(old.history(p))) continue;
    const std::int32_t a = remap(old.first[p]), c = remap(old.second[p]);
    lo_of[p] = std::min(a, c);
    ++b.begin[lo_of[p] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) b.begin[i + 1] += b.begin[i];
  b.partner.resize(b.begin[n]);
  b.history.resize(b.begin[n]);
  std::vector<std::int32_t> fill(b.begin.begin(), b.begin.end() - 1);
  for (std::size_t p = 0; p < old.size(); ++p) {
    if (lo_of[p] < 0) continue;
    const std::int32_t a = remap(old.first[p]), c = remap(old.second[p]);
    const std::int32_t slot = fill[lo_of[p]]++;
    b.partner[slot] = std::max(a, c);
    b.history[slot] = old.history(p);
    // The history holds the shear force on the first particle; when reordering swapped the
    // roles, the new first particle feels the opposite force.
    if (a > c) b.history[slot].shear_force = -b.history[slot].shear_force;
  }
  return b;
}

struct Candidate {
  std::int32_t j;
  ContactHistory history;
};

// Candidates of particle i: partners j > i within the skin, each with its handed-over history,
// plus bonded partners beyond the skin. Sorted by j.
void CollectCandidates(const Particles& p, const CellGrid& grid, double skin, bool cell_ordered,
                       const HistoryBuckets& old, std::int32_t i, std::vector<Candidate>* out) {
  out->clear();
  const Vec3 xi = p.position[i];
  const double ri = p.radius[i];
  const int own_cell = grid.cell_of_particle()[i];
  int cx, cy, cz;
  grid.CellCoords(own_cell, &cx, &cy, &cz);
  const auto& start = grid.cell_start();
  const auto& items = grid.items();
  for (int dz = -1; dz <= 1; ++dz) {
    const int z = cz + dz;
    if (z < 0 || z >= grid.nz()) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= grid.ny()) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = cx + dx;
        if (x < 0 || x >= grid.nx()) continue;
        const int c = (z * grid.ny() + y) * grid.nx() + x;
        // With particles in cell order, lower cells hold only lower indices (never a partner).
        if (cell_ordered && c < own_cell) continue;
        for (std::int32_t k = start[c]; k < start[c + 1]; ++k) {
          const std::int32_t j = items[k];
          if (j <= i) continue;
          const double reach = ri + p.radius[j] + skin;
          if (SquaredNorm(p.position[j] - xi) < reach * reach) out->push_back({j, {}});
        }
      }
    }
  }
  // Cells are visited in increasing order, so with particles in cell order the list is sorted.
  const auto by_partner = [](const Candidate& a, const Candidate& b) { return a.j < b.j; };
  if (!std::is_sorted(out->begin(), out->end(), by_partner)) {
    std::sort(out->begin(), out->end(), by_partner);
  }
  // Hand over histories; keep bonded pairs that drifted beyond the skin.
  bool appended = false;
  for (std::int32_t s = old.begin[i]; s < old.begin[i + 1]; ++s) {
    const std::int32_t j = old.partner[s];
    auto it = std::lower_bound(out->begin(), out->end(), j,
                               [](const Candidate& a, std::int32_t v) { return a.j < v; });
    if (it != out->end() && it->j == j) {
      it->history = old.history[s];
    } else if (old.history[s].bonded) {
      out->push_back({j, old.history[s]});
      appended = true;
    }
  }
  if (appended) std::sort(out->begin(), out->end(), by_partner);
}

}  // namespace

void RebuildContactList(const Particles& particles, const CellGrid& grid, double skin,
                        const std::vector<std::int32_t>& new_index_of_old, int threads,
                        ContactList* list) {
  const std::size_t n = particles.size();
  const HistoryBuckets old = BucketOldHistory(*list, n, new_index_of_old);

  // Each thread collects the pairs of a contiguous block of particles; the blocks are joined in
  // particle order, so the list is the same for any thread count.
  threads = std::max(1, threads);
  std::vector<std::vector<std::int32_t>> block_first(threads), block_second(threads);
  std::vector<std::vector<ContactHistory>> block_history(threads);
  // Particle index order equals cell order when the grid lists particles 0, 1, 2, ... in turn.
  bool cell_ordered = true;
  for (std::size_t k = 0; k < n && cell_ordered; ++k) {
    cell_ordered = grid.items()[k] == static_cast<std::int32_t>(k);
  }
  const std::size_t expected = list->size() / threads + 64;
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const int team = omp_get_num_threads();
    const std::size_t begin = n * t / team, end = n * (t + 1) / team;
    std::vector<Candidate> candidates;
    block_first[t].reserve(expected);
    block_second[t].reserve(expected);
    block_history[t].reserve(expected);
    for (std::size_t i = begin; i < end; ++i) {
      CollectCandidates(particles, grid, skin, cell_ordered, old, static_cast<std::int32_t>(i),
                        &candidates);
      for (const Candidate& c : candidates) {
        block_first[t].push_back(static_cast<std::int32_t>(i));
        block_second[t].push_back(c.j);
        block_history[t].push_back(c.history);
      }
    }
  }
  std::size_t pairs = 0;
  for (int t = 0; t < threads; ++t) pairs += block_first[t].size();
  list->Resize(pairs);
  std::size_t k = 0;
  for (int t = 0; t < threads; ++t) {
    for (std::size_t m = 0; m < block_first[t].size(); ++m, ++k) {
      list->first[k] = block_first[t][m];
      list->second[k] = block_second[t][m];
      list->set_history(k, block_history[t][m]);
    }
  }

  // Each particle's run: its own pairs (first == i), then its incoming ones (second == i), each
  // in list order, which is the order its sum adds them.
  std::vector<std::int32_t> own_count(n, 0), incoming_count(n, 0);
  for (std::size_t p = 0; p < pairs; ++p) {
    ++own_count[list->first[p]];
    ++incoming_count[list->second[p]];
  }
  list->run_begin.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    list->run_begin[i + 1] = list->run_begin[i] + own_count[i] + incoming_count[i];
  }
  std::vector<std::int32_t> own_fill(list->run_begin.begin(), list->run_begin.end() - 1);
  std::vector<std::int32_t> incoming_fill(n);
  for (std::size_t i = 0; i < n; ++i) incoming_fill[i] = list->run_begin[i] + own_count[i];
  for (std::size_t p = 0; p < pairs; ++p) {
    list->own_slot[p] = own_fill[list->first[p]]++;
    list->incoming_slot[p] = incoming_fill[list->second[p]]++;
  }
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
