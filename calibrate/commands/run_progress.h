// How `triaxcal run` reports its progress on stderr (calibrate/commands/run_command.cpp).
//
// On a terminal, one line rewritten in place (\r) a few times a second; elsewhere (a log file, a
// batch, a pipe), where rewritten lines would pile up or be invisible until the end, a plain
// line at the first report of each run and of each stage, and every kLogIntervalSeconds. Both say
// the run, the stage, the elapsed time and an ETA where there is a basis for one:
//   - shearing: the shear rate measured so far for the rest of this run, and each later run as
//     long as the runs finished so far (or as this one, when none has finished);
//   - preparation and consolidation: a later run gets the finished runs' mean duration minus its
//     elapsed time; the first run has no basis before shearing starts and says so instead of
//     printing a number ("ETA after preparation"), with the density search's attempt number.
#pragma once

#include <chrono>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/commands/terminal_line.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {

class RunProgress {
 public:
  using Mode = ProgressMode;
  using Clock = std::chrono::steady_clock;

  static constexpr double kTerminalRefreshSeconds = 0.2;
  static constexpr double kLogIntervalSeconds = kProgressLogIntervalSeconds;

  // `now` is the clock (a test passes its own); `out` where the lines go.
  RunProgress(Mode mode, std::size_t runs, std::FILE* out = stderr,
              std::function<Clock::time_point()> now = Clock::now);

  void StartRun(std::size_t index, double confining_kPa);
  void Update(const kernel::TriaxialProgress& p);
  // The run ended: its duration is the basis of the later runs' ETA; the terminal line is cleared.
  void EndRun();
  // Clears the terminal line so that what follows starts at column 0 (no-op otherwise).
  void Clear();

  // "42s", "3m05s", "1h02m"; "--" for a negative or absurd value.
  static std::string Duration(double seconds);

 private:
  double SecondsSince(Clock::time_point t) const;
  std::string Prefix() const;
  // The mean duration of the runs finished so far, s; negative when none has.
  double MeanFinishedRunSeconds() const;
  std::size_t RunsAfterThis() const { return runs_ - index_ - 1; }
  void Emit(const std::string& line);

  Mode mode_;
  std::size_t runs_;
  std::FILE* out_;
  std::function<Clock::time_point()> now_;
  TerminalLine terminal_;
  std::size_t index_ = 0;
  double confining_kPa_ = 0.0;
  Clock::time_point start_;
  Clock::time_point run_start_;
  std::optional<Clock::time_point> shear_start_;
  double shear_start_fraction_ = 0.0;
  std::optional<Clock::time_point> last_shown_;
  std::string last_stage_;
  std::vector<double> finished_run_seconds_;
};

}  // namespace triaxcal::calibrate
