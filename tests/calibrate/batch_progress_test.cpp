// Tests of calibrate/fit/batch_progress and calibrate/commands/batch_progress_line: the ETA of a
// calibration's simulation batch against hand-computed values, and what `triaxcal calibrate`
// prints of it on a terminal and in a log, on a clock the test moves.
#include "calibrate/fit/batch_progress.h"

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "calibrate/commands/batch_progress_line.h"

namespace triaxcal::calibrate {
namespace {

std::string ContentOf(std::FILE* file) {
  std::fflush(file);
  std::rewind(file);
  std::string text;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, file) != nullptr) text += buffer;
  return text;
}

TEST_CASE("batch ETA: runs count alike when no duration is expected", "[batch_progress]") {
  BatchProgressTracker t(1);
  for (int i = 0; i < 4; ++i) t.Add(0.0);
  const BatchProgress first = t.RunEnded(0.0, 10.0);
  CHECK(first.runs_done == 1);
  CHECK(first.runs == 4);
  CHECK(first.candidates == 1);
  CHECK(first.elapsed_s == 10.0);
  CHECK(first.eta_s == Approx(30.0).epsilon(1e-12));                  // 3 runs left at 10 s each
  CHECK(t.RunEnded(0.0, 12.0).eta_s == Approx(12.0).epsilon(1e-12));  // 2 left at 6 s each
  t.RunEnded(0.0, 20.0);
  CHECK(t.RunEnded(0.0, 21.0).eta_s == 0.0);
}

TEST_CASE("batch ETA: expected durations scaled by how the finished runs compared",
          "[batch_progress]") {
  BatchProgressTracker t(2);
  for (const double e : {30.0, 10.0, 10.0, 10.0}) t.Add(e);  // 60 expected run-seconds
  // A 10 s run ended after 5 s: twice as fast as expected, 50 expected seconds left -> 25 s.
  CHECK(t.RunEnded(10.0, 5.0).eta_s == Approx(25.0).epsilon(1e-12));
  // Then the 30 s one at 40 s: 40 expected done, 20 left, 1 s per expected second -> 20 s.
  CHECK(t.RunEnded(30.0, 40.0).eta_s == Approx(20.0).epsilon(1e-12));
}

TEST_CASE("batch ETA: a run with no expected duration weighs the mean of the known ones",
          "[batch_progress]") {
  BatchProgressTracker t(1);
  t.Add(20.0);
  t.Add(0.0);  // counts as 20
  t.Add(40.0);
  // Known mean 30: 20 + 30 + 40 = 90 expected; the unknown one ended first at 15 s.
  CHECK(t.RunEnded(0.0, 15.0).eta_s == Approx(15.0 * 60.0 / 30.0).epsilon(1e-12));
}

TEST_CASE("batch ETA: a run that joins again after the batch seemed done reopens it",
          "[batch_progress]") {
  BatchProgressTracker t(1);
  t.Add(10.0);
  CHECK(t.RunEnded(10.0, 10.0).eta_s == 0.0);
  t.Add(10.0);  // its reconsolidation missed: it searches its own packing
  const BatchProgress again = t.RunEnded(10.0, 25.0);
  CHECK(again.runs_done == 2);
  CHECK(again.runs == 2);
  CHECK(again.eta_s == 0.0);
}

TEST_CASE("batch progress text names the candidates, the runs and the ETA", "[batch_progress]") {
  BatchProgress p;
  p.candidates = 6;
  p.runs_done = 37;
  p.runs = 150;
  p.elapsed_s = 250.0;
  p.eta_s = 750.0;
  CHECK(BatchProgressLine::Text(p) == "batch of 6 candidates: 37/150 runs done, 4m10s, ETA 12m30s");
  p.candidates = 1;
  p.eta_s = -1.0;
  CHECK(BatchProgressLine::Text(p) == "candidate: 37/150 runs done, 4m10s, ETA --");
}

TEST_CASE("batch progress in a log: a plain line at most every kLogIntervalSeconds",
          "[batch_progress]") {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  BatchProgressLine::Clock::time_point now{};
  BatchProgressLine line(
      BatchProgressLine::Mode::kLog, file, [] { return std::string("[t] "); },
      [&now] { return now; });
  BatchProgressTracker t(1);
  for (int i = 0; i < 4; ++i) t.Add(0.0);
  line.Report(t.RunEnded(0.0, 4.0));  // the first report is printed
  now += std::chrono::seconds(4);
  line.Report(t.RunEnded(0.0, 8.0));  // 4 s later: not yet
  now += std::chrono::seconds(7);
  line.Report(t.RunEnded(0.0, 12.0));  // 11 s after the first: printed
  line.Clear();                        // no terminal line to clear
  const std::string text = ContentOf(file);
  std::fclose(file);
  CHECK(text ==
        "[t] candidate: 1/4 runs done, 4s, ETA 12s\n"
        "[t] candidate: 3/4 runs done, 12s, ETA 4s\n");
}

TEST_CASE("batch progress on a terminal: one line rewritten in place, cleared on request",
          "[batch_progress]") {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  BatchProgressLine line(BatchProgressLine::Mode::kTerminal, file, nullptr);
  BatchProgressTracker t(1);
  for (int i = 0; i < 2; ++i) t.Add(0.0);
  line.Report(t.RunEnded(0.0, 5.0));
  line.Report(t.RunEnded(0.0, 9.0));
  line.Clear();
  const std::string text = ContentOf(file);
  std::fclose(file);
  const std::string a = "candidate: 1/2 runs done, 5s, ETA 5s";
  const std::string b = "candidate: 2/2 runs done, 9s, ETA 0s";
  CHECK(text == "\r" + a + "\r" + b + "\r" + std::string(b.size(), ' ') + "\r");
  CHECK(text.find('\n') == std::string::npos);
}

TEST_CASE("batch progress silent: nothing printed", "[batch_progress]") {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  BatchProgressLine line(BatchProgressLine::Mode::kSilent, file, nullptr);
  BatchProgressTracker t(1);
  t.Add(0.0);
  line.Report(t.RunEnded(0.0, 1.0));
  line.Clear();
  CHECK(ContentOf(file).empty());
  std::fclose(file);
}

}  // namespace
}  // namespace triaxcal::calibrate
