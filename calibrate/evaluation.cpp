#include "calibrate/evaluation.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "calibrate/distributed/byte_archive.h"
#include "calibrate/distributed/ranks.h"
#include "calibrate/distributed/result_codec.h"
#include "calibrate/distributed/task_distribution.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {

int AvailableCores() {
  const int cores = std::max(1, omp_get_num_procs());
  // Ranks of an MPI job on one machine share its cores: unless the launcher bound each to its
  // own cores (then omp_get_num_procs counts only those), each takes its share.
  const int ranks = distributed::RanksOnThisMachine();
  const int machine = static_cast<int>(std::thread::hardware_concurrency());
  if (ranks > 1 && cores >= machine) return std::max(1, cores / ranks);
  return cores;
}

BatchSplit ResolveBatchSplit(const BatchOptions& options, std::size_t runs) {
  const int cores = AvailableCores();
  BatchSplit split;
  const int workers = options.workers > 0 ? options.workers : cores;
  split.workers = std::max(1, std::min(workers, static_cast<int>(std::max<std::size_t>(runs, 1))));
  split.threads_per_run =
      options.threads_per_run > 0 ? options.threads_per_run : std::max(1, cores / split.workers);
  return split;
}

std::vector<std::size_t> LongestFirst(const std::vector<double>& expected_seconds) {
  std::vector<std::size_t> order(expected_seconds.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return expected_seconds[a] > expected_seconds[b];
  });
  return order;
}

void ForEachConcurrently(std::size_t count, int workers,
                         const std::function<void(std::size_t)>& task,
                         const std::function<bool()>& proceed,
                         const std::vector<std::size_t>& order) {
  if (count == 0) return;
  if (!order.empty() && order.size() != count) {
    throw std::invalid_argument("ForEachConcurrently: the order must list each of the " +
                                std::to_string(count) + " indices once");
  }
  workers = std::max(1, std::min<int>(workers, static_cast<int>(count)));
  std::atomic<std::size_t> next{0};
  std::mutex lock;
  std::exception_ptr failure;  // the first exception of any worker, rethrown after the join
  auto work = [&]() {
    for (;;) {
      const std::size_t started = next.fetch_add(1);
      if (started >= count) return;
      const std::size_t index = order.empty() ? started : order[started];
      {
        std::lock_guard<std::mutex> guard(lock);
        if (failure || (proceed && !proceed())) return;
      }
      try {
        task(index);
      } catch (...) {
        std::lock_guard<std::mutex> guard(lock);
        if (!failure) failure = std::current_exception();
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

namespace {

// One run of a batch with the batch's threads, its observer and its time limit.
kernel::TriaxialResult RunOne(kernel::TriaxialOptions run, int threads,
                              const std::function<bool()>& proceed, double timeout_s) {
  run.engine.threads = threads;
  const auto start = std::chrono::steady_clock::now();
  bool timed_out = false;
  kernel::TriaxialObserver observer;
  if (proceed || timeout_s > 0.0) {
    observer = [&](const kernel::TriaxialProgress&) {
      if (timeout_s > 0.0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
              timeout_s) {
        timed_out = true;
        return false;
      }
      return !proceed || proceed();
    };
  }
  kernel::TriaxialResult result = kernel::RunTriaxialTest(run, observer);
  if (timed_out && result.status == kernel::TriaxialStatus::kStopped) {
    result.status = kernel::TriaxialStatus::kTimedOut;
    result.message =
        "timed out: still running after the run time limit of " + FormatMeasured(timeout_s) + " s";
  }
  return result;
}

// The batch spread over the ranks of an MPI job: each task runs one test and returns its result
// and what its callbacks left, packed (distributed/result_codec.h).
std::vector<kernel::TriaxialResult> RunDistributedBatch(
    const std::vector<kernel::TriaxialOptions>& runs, const BatchOptions& options,
    const std::function<void(std::size_t, const kernel::TriaxialResult&)>& on_done,
    const std::function<bool()>& proceed, std::mutex& report,
    const std::vector<std::size_t>& start_order, const RunSideOutputs* side) {
  std::vector<kernel::TriaxialResult> results(runs.size());
  const BatchSplit split = ResolveBatchSplit(options, runs.size());
  const auto task = [&](std::size_t index) {
    const kernel::TriaxialResult result =
        RunOne(runs[index], split.threads_per_run, proceed, options.run_timeout_s);
    distributed::ByteWriter packed;
    packed(distributed::Rank(), distributed::EncodeResult(result),
           side && side->save ? side->save(index) : std::string());
    return packed.Take();
  };
  const auto on_result = [&](std::size_t index, const std::string& bytes) {
    int rank = 0;
    std::string result, side_bytes;
    distributed::ByteReader unpacked(bytes);
    unpacked(rank, result, side_bytes);
    unpacked.ExpectEnd();
    results[index] = distributed::DecodeResult(result);
    if (rank != distributed::Rank() && side && side->load) side->load(index, side_bytes);
    if (on_done) {
      std::lock_guard<std::mutex> guard(report);
      on_done(index, results[index]);
    }
  };
  distributed::DistributeTasks(runs.size(), split.workers, task, on_result, proceed, start_order);
  return results;
}

}  // namespace

std::vector<kernel::TriaxialResult> RunTriaxialBatch(
    const std::vector<kernel::TriaxialOptions>& runs, const BatchOptions& options,
    const std::function<void(std::size_t, const kernel::TriaxialResult&)>& on_done,
    const std::function<bool()>& keep_going, const std::vector<std::size_t>& start_order,
    const RunSideOutputs* side) {
  std::mutex report;  // serialises on_done and keep_going
  std::function<bool()> proceed;
  if (keep_going) {
    proceed = [&] {
      std::lock_guard<std::mutex> guard(report);
      return keep_going();
    };
  }
  if (distributed::Distributed()) {
    return RunDistributedBatch(runs, options, on_done, proceed, report, start_order, side);
  }
  std::vector<kernel::TriaxialResult> results(runs.size());
  const BatchSplit split = ResolveBatchSplit(options, runs.size());
  ForEachConcurrently(
      runs.size(), split.workers,
      [&](std::size_t index) {
        results[index] = RunOne(runs[index], split.threads_per_run, proceed, options.run_timeout_s);
        if (on_done) {
          std::lock_guard<std::mutex> guard(report);
          on_done(index, results[index]);
        }
      },
      proceed, start_order);
  return results;
}

}  // namespace triaxcal::calibrate
