#include "calibrate/evaluation.h"

#include <omp.h>

#include <algorithm>
#include <exception>
#include <atomic>
#include <mutex>
#include <thread>

namespace triaxcal::calibrate {

int AvailableCores() { return std::max(1, omp_get_num_procs()); }

std::vector<kernel::TriaxialResult> RunTriaxialBatch(
    const std::vector<kernel::TriaxialOptions>& runs, const BatchOptions& options,
    const std::function<void(std::size_t, const kernel::TriaxialResult&)>& on_done,
    const std::function<bool()>& keep_going) {
  std::vector<kernel::TriaxialResult> results(runs.size());
  if (runs.empty()) return results;
  const int cores = AvailableCores();
  int workers = options.workers > 0 ? options.workers : cores;
  workers = std::max(1, std::min<int>(workers, static_cast<int>(runs.size())));
  const int threads =
      options.threads_per_run > 0 ? options.threads_per_run : std::max(1, cores / workers);

  std::atomic<std::size_t> next{0};
  std::mutex report;
  std::exception_ptr failure;  // the first exception of any worker, rethrown after the join
  auto work = [&]() {
    for (;;) {
      const std::size_t index = next.fetch_add(1);
      if (index >= runs.size()) return;
      {
        std::lock_guard<std::mutex> lock(report);
        if (failure || (keep_going && !keep_going())) return;
      }
      kernel::TriaxialOptions run = runs[index];
      run.engine.threads = threads;
      kernel::TriaxialObserver observer;
      if (keep_going) {
        observer = [&](const kernel::TriaxialProgress&) {
          std::lock_guard<std::mutex> lock(report);
          return keep_going();
        };
      }
      try {
        results[index] = kernel::RunTriaxialTest(run, observer);
        if (on_done) {
          std::lock_guard<std::mutex> lock(report);
          on_done(index, results[index]);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(report);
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
  return results;
}

}  // namespace triaxcal::calibrate
