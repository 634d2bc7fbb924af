// How the particles are shared among threads: contiguous ranges of whole blocks of kMoveBlock
// (the particle update's unit, kernel/state/leapfrog_update.h), the same ranges in every pass.
// The particle update, the force pass, the contact list's rebuild, the reordering and the copy
// of the reference positions all split the particles so (Engine::PairSplit, RebuildContactList),
// so that what one thread writes is read by it alone, but for the pairs that join two ranges: a
// line one core writes and the other reads crosses between their caches each time (~100-350 ns
// a round trip on the 2-core machine, as loaded). Which thread computes what never changes a
// result: every particle's sums and update are the same whatever the ranges.
#pragma once

#include <vector>

namespace triaxcal::kernel {

constexpr long kMoveBlock = 4;

// Where thread `thread` of `team` starts in n particles (thread == team: the end) when the
// threads share them equally: whole blocks, the array's last block partial.
inline long ParticleSplit(long n, int thread, int team) {
  const long blocks = (n + kMoveBlock - 1) / kMoveBlock;
  const long at = blocks * thread / team * kMoveBlock;
  return at < n ? at : n;
}

// Ranges of n particles for a team of threads, in proportion to given shares (the engine's
// balancing: a thread on a slower core gets fewer particles), each a whole number of blocks but
// the last. Empty: equal ranges (ParticleSplit).
struct ParticleRanges {
  std::vector<long> start;  // team + 1 entries: 0, ..., n

  // Thread `thread`'s first particle (thread == team: the end). Equal ranges unless these
  // ranges were made for this n and team.
  long Begin(long n, int thread, int team) const {
    const bool fits = start.size() == static_cast<std::size_t>(team) + 1 && start.back() == n;
    return fits ? start[thread] : ParticleSplit(n, thread, team);
  }

  // Ranges for n particles, thread t's in proportion to shares[t] (positive; any sum): each
  // border at the whole block below its proportional place, as ParticleSplit (equal shares
  // give its ranges; the 1e-9 keeps a product such as 2242 x (2/3) from falling a block short).
  static ParticleRanges Proportional(long n, const std::vector<double>& shares) {
    ParticleRanges r;
    const long blocks = (n + kMoveBlock - 1) / kMoveBlock;
    double total = 0.0;
    for (double s : shares) total += s;
    r.start.push_back(0);
    double cumulative = 0.0;
    for (std::size_t t = 0; t + 1 < shares.size(); ++t) {
      cumulative += shares[t];
      long at = static_cast<long>(blocks * (cumulative / total) + 1e-9) * kMoveBlock;
      at = at < r.start.back() ? r.start.back() : (at > n ? n : at);
      r.start.push_back(at);
    }
    r.start.push_back(n);
    return r;
  }
};

}  // namespace triaxcal::kernel
