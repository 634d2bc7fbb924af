#include "calibrate/evaluation.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace triaxcal::calibrate {

int AvailableCores() { return std::max(1, omp_get_num_procs()); }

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

std::vector<kernel::TriaxialResult> RunTriaxialBatch(
    const std::vector<kernel::TriaxialOptions>& runs, const BatchOptions& options,
    const std::function<void(std::size_t, const kernel::TriaxialResult&)>& on_done,
    const std::function<bool()>& keep_going, const std::vector<std::size_t>& start_order) {
  std::vector<kernel::TriaxialResult> results(runs.size());
  const BatchSplit split = ResolveBatchSplit(options, runs.size());
  std::mutex report;  // serialises on_done and keep_going
  std::function<bool()> proceed;
  if (keep_going) {
    proceed = [&] {
      std::lock_guard<std::mutex> guard(report);
      return keep_going();
    };
  }
  ForEachConcurrently(
      runs.size(), split.workers,
      [&](std::size_t index) {
        kernel::TriaxialOptions run = runs[index];
        run.engine.threads = split.threads_per_run;
        kernel::TriaxialObserver observer;
        if (proceed) observer = [&](const kernel::TriaxialProgress&) { return proceed(); };
        results[index] = kernel::RunTriaxialTest(run, observer);
        if (on_done) {
          std::lock_guard<std::mutex> guard(report);
          on_done(index, results[index]);
        }
      },
      proceed, start_order);
  return results;
}

}  // namespace triaxcal::calibrate
