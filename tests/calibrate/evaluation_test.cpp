// The evaluation layer (calibrate/evaluation.h): which runs start when (what a run computes never
// depends on it; these tests check the order itself), and the limit on a run's time.
#include "calibrate/evaluation.h"

#include <catch2/catch.hpp>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "tests/kernel/test_helpers.h"

using namespace triaxcal;
using namespace triaxcal::calibrate;

TEST_CASE("LongestFirst: longest expected run first, unknown ones last, ties in input order",
          "[calibrate][evaluation]") {
  CHECK(LongestFirst({3.0, 10.0, 0.0, 10.0, 5.0}) == std::vector<std::size_t>{1, 3, 4, 0, 2});
  CHECK(LongestFirst({0.0, 0.0, 0.0}) == std::vector<std::size_t>{0, 1, 2});
  CHECK(LongestFirst({}).empty());
}

TEST_CASE("ForEachConcurrently starts indices in the given order, each once",
          "[calibrate][evaluation]") {
  const std::vector<std::size_t> order = {3, 0, 4, 1, 2};
  std::vector<std::size_t> started;
  std::mutex lock;
  auto record = [&](std::size_t i) {
    std::lock_guard<std::mutex> guard(lock);
    started.push_back(i);
  };
  SECTION("one worker runs them in exactly that order") {
    ForEachConcurrently(order.size(), 1, record, nullptr, order);
    CHECK(started == order);
  }
  SECTION("two workers run each once") {
    ForEachConcurrently(order.size(), 2, record, nullptr, order);
    std::vector<int> times(order.size(), 0);
    for (const std::size_t i : started) ++times[i];
    CHECK(times == std::vector<int>(order.size(), 1));
  }
  SECTION("no order: increasing") {
    ForEachConcurrently(order.size(), 1, record);
    CHECK(started == std::vector<std::size_t>{0, 1, 2, 3, 4});
  }
  SECTION("an order of the wrong length is refused") {
    CHECK_THROWS_AS(ForEachConcurrently(order.size(), 1, record, nullptr, {0, 1}),
                    std::invalid_argument);
  }
}

TEST_CASE("A run past the batch's run time limit ends timed out, a failed run",
          "[calibrate][evaluation]") {
  kernel::TriaxialOptions o = kernel::testing::SmallCompletingTest(0.05);
  BatchOptions options;
  options.workers = 1;
  options.threads_per_run = 1;
  // The observer is asked every few hundred steps; the first ask is past a microsecond.
  options.run_timeout_s = 1e-6;
  const std::vector<kernel::TriaxialResult> results = RunTriaxialBatch({o}, options);
  REQUIRE(results.size() == 1);
  CHECK(results[0].status == kernel::TriaxialStatus::kTimedOut);
  CHECK(kernel::TriaxialStatusName(results[0].status) == "timed_out");
  CHECK_THAT(results[0].message, Catch::Matchers::Contains("run time limit"));

  SECTION("without a limit the same run completes") {
    options.run_timeout_s = 0.0;
    o.axial_strain_end = 0.002;
    CHECK(RunTriaxialBatch({o}, options)[0].status == kernel::TriaxialStatus::kCompleted);
  }
}
