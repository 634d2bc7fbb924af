#include "calibrate/commands/batch_progress_line.h"

#include <utility>

#include "calibrate/commands/run_progress.h"

namespace triaxcal::calibrate {

BatchProgressLine::BatchProgressLine(Mode mode, std::FILE* out, std::function<std::string()> prefix,
                                     std::function<Clock::time_point()> now)
    : mode_(mode), out_(out), prefix_(std::move(prefix)), now_(std::move(now)) {}

std::string BatchProgressLine::Text(const BatchProgress& p) {
  const std::string what = p.candidates == 1
                               ? std::string("candidate")
                               : "batch of " + std::to_string(p.candidates) + " candidates";
  return what + ": " + std::to_string(p.runs_done) + "/" + std::to_string(p.runs) + " runs done, " +
         RunProgress::Duration(p.elapsed_s) + ", ETA " + RunProgress::Duration(p.eta_s);
}

void BatchProgressLine::Report(const BatchProgress& p) {
  if (mode_ == Mode::kSilent) return;
  const std::string line = Text(p);
  if (mode_ == Mode::kLog) {
    const Clock::time_point now = now_();
    if (last_logged_ &&
        std::chrono::duration<double>(now - *last_logged_).count() < kLogIntervalSeconds) {
      return;
    }
    last_logged_ = now;
    std::fprintf(out_, "%s%s\n", prefix_ ? prefix_().c_str() : "", line.c_str());
  } else {
    // Pad with spaces over the previous, longer line.
    const int pad = width_ > line.size() ? static_cast<int>(width_ - line.size()) : 0;
    std::fprintf(out_, "\r%s%*s", line.c_str(), pad, "");
    width_ = line.size();
  }
  std::fflush(out_);
}

void BatchProgressLine::Clear() {
  if (mode_ != Mode::kTerminal || width_ == 0) return;
  std::fprintf(out_, "\r%*s\r", static_cast<int>(width_), "");
  std::fflush(out_);
  width_ = 0;
}

}  // namespace triaxcal::calibrate
