// What the long commands (run, calibrate) share in showing progress on stderr: where it goes,
// and the one line rewritten in place that a terminal gets (calibrate/commands/run_progress.h,
// batch_progress_line.h).
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace triaxcal::calibrate {

// Nothing (--quiet); one line rewritten in place (a terminal); plain lines (a log, a batch, a
// pipe, where rewritten lines would pile up or stay invisible until the end).
enum class ProgressMode { kSilent, kTerminal, kLog };

// In kLog mode a progress line at most this often: often enough that a log shows the job is
// alive, rarely enough that an hour-long job writes a few hundred lines, not tens of thousands.
inline constexpr double kProgressLogIntervalSeconds = 10.0;

// kSilent when quiet, else kTerminal when `out` is a terminal, else kLog.
ProgressMode ProgressModeFor(bool quiet, std::FILE* out = stderr);

// A line shown with \r and padded with spaces over a longer one shown before it.
class TerminalLine {
 public:
  explicit TerminalLine(std::FILE* out) : out_(out) {}
  void Show(const std::string& line);
  // Blanks the line so that what follows starts at column 0 (no-op when none is shown).
  void Clear();

 private:
  std::FILE* out_;
  std::size_t width_ = 0;  // of the line shown, 0 if none
};

}  // namespace triaxcal::calibrate
