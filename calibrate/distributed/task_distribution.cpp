#include "calibrate/distributed/task_distribution.h"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "calibrate/distributed/byte_archive.h"
#include "calibrate/distributed/output_role.h"
#include "calibrate/distributed/ranks.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate::distributed {

namespace {

// Message tags: a rank with a free worker asks rank 0 for an index (kAsk, empty); rank 0 answers
// with one, or -1 for none left (kTask); a rank sends what a task made (kResult).
constexpr int kAsk = 1;
constexpr int kTask = 2;
constexpr int kResult = 3;

enum class Outcome : std::uint8_t { kDone = 0, kConfigError = 1, kError = 2 };

struct Finished {
  std::int64_t index = -1;
  Outcome outcome = Outcome::kDone;
  std::string bytes;  // the task's bytes, or the failure's message
};

template <class Io>
void Fields(Io& io, Finished& f) {
  io(f.index, f.outcome, f.bytes);
}

// This rank's worker threads: they run the indices pushed to them and queue what they made.
class LocalWorkers {
 public:
  LocalWorkers(int workers, const Task& task) : task_(task) {
    for (int w = 0; w < workers; ++w) threads_.emplace_back([this] { Work(); });
  }
  ~LocalWorkers() {
    {
      std::lock_guard<std::mutex> guard(lock_);
      closed_ = true;
    }
    wake_workers_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  void Push(std::size_t index) {
    {
      std::lock_guard<std::mutex> guard(lock_);
      queued_.push_back(index);
    }
    wake_workers_.notify_one();
  }
  // What finished since the last call; waits up to `wait` for something when nothing has.
  std::deque<Finished> TakeFinished(std::chrono::milliseconds wait) {
    std::unique_lock<std::mutex> guard(lock_);
    if (finished_.empty()) wake_main_.wait_for(guard, wait, [this] { return !finished_.empty(); });
    std::deque<Finished> out;
    out.swap(finished_);
    return out;
  }

 private:
  void Work() {
    for (;;) {
      std::size_t index = 0;
      {
        std::unique_lock<std::mutex> guard(lock_);
        wake_workers_.wait(guard, [this] { return closed_ || !queued_.empty(); });
        if (queued_.empty()) return;
        index = queued_.front();
        queued_.pop_front();
      }
      Finished f;
      f.index = static_cast<std::int64_t>(index);
      try {
        TaskOutputs writes_its_outputs;
        f.bytes = task_(index);
      } catch (const ConfigError& e) {
        f.outcome = Outcome::kConfigError;
        f.bytes = e.what();
      } catch (const std::exception& e) {
        f.outcome = Outcome::kError;
        f.bytes = e.what();
      } catch (...) {
        f.outcome = Outcome::kError;
        f.bytes = "a task failed with an unknown exception";
      }
      {
        std::lock_guard<std::mutex> guard(lock_);
        finished_.push_back(std::move(f));
      }
      wake_main_.notify_one();
    }
  }

  const Task& task_;
  std::mutex lock_;
  std::condition_variable wake_workers_, wake_main_;
  std::deque<std::size_t> queued_;
  std::deque<Finished> finished_;
  bool closed_ = false;
  std::vector<std::thread> threads_;
};

// How often rank 0 looks for messages while its own workers run: a task takes seconds, so a
// millisecond's delay in handing out the next one costs nothing.
constexpr std::chrono::milliseconds kPoll{1};

std::vector<Finished> RunAsRoot(std::size_t count, int workers, const Task& task,
                                const TaskResult& on_result, const std::function<bool()>& proceed,
                                const std::vector<std::size_t>& order) {
  std::vector<Finished> done;  // in the order on_result saw them
  std::size_t next = 0;
  bool stopped = false;
  auto take = [&]() -> std::int64_t {
    if (stopped || next == count) return -1;
    if (proceed && !proceed()) {
      stopped = true;
      return -1;
    }
    const std::size_t index = order.empty() ? next : order[next];
    ++next;
    return static_cast<std::int64_t>(index);
  };
  auto finish = [&](Finished f) {
    if (f.outcome == Outcome::kDone) {
      on_result(static_cast<std::size_t>(f.index), f.bytes);
    } else {
      stopped = true;  // as ForEachConcurrently: no new index after a failure
    }
    done.push_back(std::move(f));
  };
  LocalWorkers local(workers, task);
  int local_running = 0, remote_running = 0, ranks_told_none = 0;
  for (; local_running < workers; ++local_running) {
    const std::int64_t index = take();
    if (index < 0) break;
    local.Push(static_cast<std::size_t>(index));
  }
  for (;;) {
    for (Finished& f : local.TakeFinished(kPoll)) {
      --local_running;
      finish(std::move(f));
      const std::int64_t index = take();
      if (index >= 0) {
        local.Push(static_cast<std::size_t>(index));
        ++local_running;
      }
    }
    Message m;
    while (ReceiveAny(&m)) {
      if (m.tag == kAsk) {
        const std::int64_t index = take();
        Send(m.from_rank, kTask, ToBytes(index));
        if (index < 0) {
          ++ranks_told_none;
        } else {
          ++remote_running;
        }
      } else if (m.tag == kResult) {
        --remote_running;
        finish(FromBytes<Finished>(m.bytes));
      }
    }
    if (local_running == 0 && remote_running == 0 && ranks_told_none == Size() - 1) break;
  }
  return done;
}

std::vector<Finished> RunAsWorker(int workers, const Task& task) {
  LocalWorkers local(workers, task);
  int running = 0;
  bool exhausted = false;
  for (;;) {
    while (!exhausted && running < workers) {
      Send(0, kAsk, std::string());
      const std::int64_t index = FromBytes<std::int64_t>(Receive(0, kTask));
      if (index < 0) {
        exhausted = true;
      } else {
        local.Push(static_cast<std::size_t>(index));
        ++running;
      }
    }
    if (exhausted && running == 0) break;
    for (const Finished& f : local.TakeFinished(std::chrono::milliseconds(100))) {
      --running;
      Send(0, kResult, ToBytes(f));
    }
  }
  return {};
}

}  // namespace

std::vector<std::optional<std::string>> DistributeTasks(std::size_t count, int workers,
                                                        const Task& task,
                                                        const TaskResult& on_result,
                                                        const std::function<bool()>& proceed,
                                                        const std::vector<std::size_t>& order) {
  if (!order.empty() && order.size() != count) {
    throw std::invalid_argument("DistributeTasks: the order must list each of the " +
                                std::to_string(count) + " indices once");
  }
  workers = std::max(1, workers);
  // Every rank arrives before any task starts: a task may write files (a prepared packing) that
  // a slower rank would otherwise see while it still decides which tasks there are.
  Barrier();
  std::vector<Finished> done;
  if (IsRoot()) {
    done = RunAsRoot(count, workers, task, on_result, proceed, order);
    BroadcastFromRoot(ToBytes(done));
  } else {
    RunAsWorker(workers, task);
    done = FromBytes<std::vector<Finished>>(BroadcastFromRoot(std::string()));
    for (const Finished& f : done) {
      if (f.outcome == Outcome::kDone) on_result(static_cast<std::size_t>(f.index), f.bytes);
    }
  }
  std::vector<std::optional<std::string>> bytes(count);
  for (Finished& f : done) {
    if (f.outcome == Outcome::kConfigError) throw ConfigError(f.bytes);
    if (f.outcome == Outcome::kError) throw std::runtime_error(f.bytes);
    bytes[static_cast<std::size_t>(f.index)] = std::move(f.bytes);
  }
  return bytes;
}

}  // namespace triaxcal::calibrate::distributed
