// How the particles are shared among threads: contiguous ranges of whole blocks of kMoveBlock
// (the particle update's unit, kernel/state/leapfrog_update.h), the same ranges in every pass.
#pragma once

namespace triaxcal::kernel {

constexpr long kMoveBlock = 4;

// Where thread `thread` of `team` starts in n particles (thread == team: the end): whole blocks
// of kMoveBlock, the array's last block partial. The particle update, the force pass, the
// contact list's rebuild and its copy of the reference positions all split the particles so
// (Engine::PairSplit, RebuildContactList), so that what one thread writes is read by it alone,
// but for the pairs that join two ranges: a line one core writes and the other reads crosses
// between their caches each time (~100-350 ns a round trip on the 2-core machine, as loaded).
inline long ParticleSplit(long n, int thread, int team) {
  const long blocks = (n + kMoveBlock - 1) / kMoveBlock;
  const long at = blocks * thread / team * kMoveBlock;
  return at < n ? at : n;
}

}  // namespace triaxcal::kernel
