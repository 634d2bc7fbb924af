#include "calibrate/commands/terminal_line.h"

#include <unistd.h>

namespace triaxcal::calibrate {

ProgressMode ProgressModeFor(bool quiet, std::FILE* out) {
  if (quiet) return ProgressMode::kSilent;
  return ::isatty(::fileno(out)) ? ProgressMode::kTerminal : ProgressMode::kLog;
}

void TerminalLine::Show(const std::string& line) {
  const int pad = width_ > line.size() ? static_cast<int>(width_ - line.size()) : 0;
  std::fprintf(out_, "\r%s%*s", line.c_str(), pad, "");
  width_ = line.size();
  std::fflush(out_);
}

void TerminalLine::Clear() {
  if (width_ == 0) return;
  std::fprintf(out_, "\r%*s\r", static_cast<int>(width_), "");
  std::fflush(out_);
  width_ = 0;
}

}  // namespace triaxcal::calibrate
