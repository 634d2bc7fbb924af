// Tests of calibrate/commands/run_progress: what `triaxcal run` prints while it runs, on a clock
// the test moves. Outside a terminal a plain line as each run starts, at each new stage and
// every kLogIntervalSeconds, never a \r; the preparation names the density search's attempt;
// an ETA appears only where there is a basis for it (the shear rate, or finished runs).
#include "calibrate/commands/run_progress.h"

#include <catch2/catch.hpp>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace triaxcal::calibrate {
namespace {

using Clock = RunProgress::Clock;

// The lines written to a temporary file.
std::vector<std::string> LinesOf(std::FILE* file) {
  std::fflush(file);
  std::rewind(file);
  std::vector<std::string> lines;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, file) != nullptr) {
    std::string line(buffer);
    if (!line.empty() && line.back() == '\n') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

kernel::TriaxialProgress Preparing(int attempt, double friction) {
  kernel::TriaxialProgress p;
  p.stage = "preparation";
  p.preparation_attempt = attempt;
  p.preparation_friction = friction;
  return p;
}

kernel::TriaxialProgress Shearing(double strain, double fraction) {
  kernel::TriaxialProgress p;
  p.stage = "shearing";
  p.axial_strain = strain;
  p.target_strain = 0.1;
  p.deviator = 150e3;
  p.fraction_done = fraction;
  return p;
}

TEST_CASE("run progress in a log: plain lines every few seconds with an honest ETA",
          "[calibrate][run_progress]") {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  Clock::time_point now{};
  const auto advance = [&now](double seconds) {
    now += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  };
  RunProgress progress(RunProgress::Mode::kLog, 2, file, [&now] { return now; });

  progress.StartRun(0, 100.0);  // nothing yet: the kernel may still refuse the job
  advance(1.0);
  progress.Update(Preparing(1, 0.3));  // the run's first report: at once
  advance(1.0);
  progress.Update(Preparing(1, 0.3));  // within the interval: nothing
  advance(RunProgress::kLogIntervalSeconds);
  progress.Update(Preparing(2, 0.25));  // due
  advance(2.0);
  progress.Update(Shearing(0.0, 0.0));  // a new stage: at once; no rate yet
  advance(20.0);
  progress.Update(Shearing(0.05, 0.5));  // half the shear in 20 s: 20 s left, run 2 ~ 53 s
  progress.EndRun();                     // the first run took 53 s
  progress.StartRun(1, 200.0);
  advance(10.0);
  progress.Update(Preparing(1, 0.3));  // later run: the first run's duration is the basis

  const std::vector<std::string> lines = LinesOf(file);
  std::fclose(file);
  const std::vector<std::string> expected = {
      "triaxcal run: [1s] [1/2 100 kPa] preparing the sample (attempt 1, friction 0.3), 1s, ETA "
      "when shearing starts",
      "triaxcal run: [12s] [1/2 100 kPa] preparing the sample (attempt 2, friction 0.25), 12s, "
      "ETA when shearing starts",
      "triaxcal run: [14s] [1/2 100 kPa] shearing 0.00 / 10 %, q 150.0 kPa, 14s, ETA when the "
      "shear rate is known",
      "triaxcal run: [34s] [1/2 100 kPa] shearing 5.00 / 10 %, q 150.0 kPa, 34s, ETA 1m14s",
      "triaxcal run: [44s] [2/2 200 kPa] preparing the sample (attempt 1, friction 0.3), 10s, "
      "ETA 24s",
  };
  CHECK(lines == expected);
}

TEST_CASE("run progress on a terminal rewrites one line and silent writes nothing",
          "[calibrate][run_progress]") {
  for (const RunProgress::Mode mode : {RunProgress::Mode::kTerminal, RunProgress::Mode::kSilent}) {
    std::FILE* file = std::tmpfile();
    REQUIRE(file != nullptr);
    Clock::time_point now{};
    RunProgress progress(mode, 1, file, [&now] { return now; });
    progress.StartRun(0, 100.0);
    now += std::chrono::seconds(1);
    progress.Update(Preparing(1, 0.3));
    progress.EndRun();
    std::fflush(file);
    std::rewind(file);
    std::string text;
    for (int c; (c = std::fgetc(file)) != EOF;) text += static_cast<char>(c);
    std::fclose(file);
    if (mode == RunProgress::Mode::kSilent) {
      CHECK(text.empty());
    } else {
      CHECK(text.find('\n') == std::string::npos);
      CHECK(text.rfind("\r[1/1 100 kPa] preparing the sample, ETA when shearing starts", 0) == 0);
      CHECK(text.find("\r[1/1 100 kPa] preparing the sample (attempt 1, friction 0.3), 1s, ETA "
                      "when shearing starts") != std::string::npos);
    }
  }
  CHECK(RunProgress::Duration(42.4) == "42s");
  CHECK(RunProgress::Duration(185.0) == "3m05s");
  CHECK(RunProgress::Duration(3720.0) == "1h02m");
  CHECK(RunProgress::Duration(-1.0) == "--");
}

}  // namespace
}  // namespace triaxcal::calibrate
