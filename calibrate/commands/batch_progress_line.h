// How `triaxcal calibrate` shows the progress of a simulation batch (calibrate/fit/
// batch_progress.h) between its evaluation lines, which may be tens of minutes apart when a
// Jacobian's candidates run at once.
//
// On a terminal, one line rewritten in place (\r) as each run ends, cleared before any other
// line is printed (Clear); elsewhere (a log file, a batch, a pipe) a plain line at most every
// kLogIntervalSeconds, so that a log shows the job is alive without a line per run. Both say the
// runs done, the batch's elapsed time and its ETA:
//   "batch of 6 candidates: 37/150 runs done, 4m10s, ETA 12m30s"
#pragma once

#include <chrono>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>

#include "calibrate/commands/terminal_line.h"
#include "calibrate/fit/batch_progress.h"

namespace triaxcal::calibrate {

class BatchProgressLine {
 public:
  using Mode = ProgressMode;
  using Clock = std::chrono::steady_clock;

  // A 25-run candidate of two-minute runs on two cores writes about one log line per run.
  static constexpr double kLogIntervalSeconds = kProgressLogIntervalSeconds;

  // `prefix()` starts each log line (the job's elapsed time, as its other lines); `now` is the
  // clock (a test passes its own).
  BatchProgressLine(Mode mode, std::FILE* out, std::function<std::string()> prefix,
                    std::function<Clock::time_point()> now = Clock::now);

  void Report(const BatchProgress& p);
  // Clears the terminal line so that what follows starts at column 0 (no-op otherwise).
  void Clear();

  // "batch of 6 candidates: 37/150 runs done, 4m10s, ETA 12m30s" (one candidate: "candidate:").
  static std::string Text(const BatchProgress& p);

 private:
  Mode mode_;
  std::FILE* out_;
  std::function<std::string()> prefix_;
  std::function<Clock::time_point()> now_;
  std::optional<Clock::time_point> last_logged_;
  TerminalLine terminal_;
};

}  // namespace triaxcal::calibrate
