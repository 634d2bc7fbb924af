// The evaluation layer: runs a batch of independent triaxial tests (the conditions x packings of
// one calibration candidate, the points of a sweep) on the local cores, or over the ranks of an
// MPI job (calibrate/distributed/), and returns their results in input order. Every caller goes
// through here, so the callers do not know which.
//
// Results do not depend on how the batch is split: the kernel is thread-count independent and
// each run is independent of the others.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {

struct BatchOptions {
  // Concurrent runs; 0 = as many as there are cores (or runs, if fewer).
  int workers = 0;
  // OpenMP threads per run; 0 = cores / workers (at least 1). Several single-threaded runs use
  // two cores better than one two-threaded run when a batch has at least two runs (measured:
  // docs/how_the_defaults_were_chosen.md, "Cores"), which is why that is the default split.
  int threads_per_run = 0;
  // A run still going after this many seconds is stopped and ends with status kTimedOut (a failed
  // run, penalised like any other); 0 = no limit. It keeps a run that never ends (a servo that
  // cannot settle, a rank whose machine stalls) from holding a whole job without a word.
  double run_timeout_s = 0.0;
};

// What a batch's callbacks (TriaxialOptions::on_prepared, on_snapshot, ...) leave behind for the
// caller, carried to the other ranks of an MPI job (calibrate/distributed/ranks.h): the callbacks
// run only on the rank that runs the test, so `save(index)` packs what they left for run `index`
// there, and `load(index, bytes)` puts it in place on every other rank, before on_done(index).
struct RunSideOutputs {
  std::function<std::string(std::size_t)> save;
  std::function<void(std::size_t, const std::string&)> load;
};

// Runs every test. `on_done(index, result)` (may be empty) is called once per finished run, from
// the worker threads but never concurrently, so it can append to a journal. `keep_going` (may be
// empty) is polled by every run; when it returns false runs stop (status kStopped) and no new
// run starts. `start_order` (a permutation of the run indices; empty = input order) is the order
// in which runs start; results are in input order whatever it is.
//
// In an MPI job every rank calls it with the same runs; the runs are spread over the ranks
// (calibrate/distributed/task_distribution.h), each rank running `options`' workers, and every
// rank returns all the results. on_done is then called on rank 0 as each run ends and on the
// other ranks, in the same order, once all have. `side` (may be null) carries what the runs'
// callbacks left, as RunSideOutputs says.
std::vector<kernel::TriaxialResult> RunTriaxialBatch(
    const std::vector<kernel::TriaxialOptions>& runs, const BatchOptions& options,
    const std::function<void(std::size_t, const kernel::TriaxialResult&)>& on_done = nullptr,
    const std::function<bool()>& keep_going = nullptr,
    const std::vector<std::size_t>& start_order = {}, const RunSideOutputs* side = nullptr);

// The start order that ends a batch soonest in the usual case: longest expected run first
// (expected_seconds[i] for run i; 0 = not known, such runs last), ties in input order. With six
// runs of 17-36 s on two workers, input order left one core idle for ~8 % of the batch.
std::vector<std::size_t> LongestFirst(const std::vector<double>& expected_seconds);

// The number of cores this process may use: in an MPI job, its share of its machine's.
int AvailableCores();

// How many runs at once and how many OpenMP threads each, for a batch of `runs` runs (the
// options' zeros resolved as documented above).
struct BatchSplit {
  int workers = 1;
  int threads_per_run = 1;
};
BatchSplit ResolveBatchSplit(const BatchOptions& options, std::size_t runs);

// Calls task(index) for every index in [0, count), `workers` at a time, each index once, starting
// them in `order` (a permutation of [0, count); empty = increasing); the first exception thrown
// by a task is rethrown after every worker stopped (no new index starts after it). `proceed`
// (may be empty) is asked before each index starts, under a lock; false starts no more.
// RunTriaxialBatch and the calibration's packing preparation run on it.
void ForEachConcurrently(std::size_t count, int workers,
                         const std::function<void(std::size_t)>& task,
                         const std::function<bool()>& proceed = nullptr,
                         const std::vector<std::size_t>& order = {});

}  // namespace triaxcal::calibrate
