// The evaluation layer's scheduling (calibrate/evaluation.h): which runs start when. What a run
// computes never depends on it; these tests check the order itself.
#include "calibrate/evaluation.h"

#include <catch2/catch.hpp>
#include <mutex>
#include <stdexcept>
#include <vector>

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
