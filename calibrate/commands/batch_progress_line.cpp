#include "calibrate/commands/batch_progress_line.h"

#include <utility>

#include "calibrate/commands/run_progress.h"

namespace triaxcal::calibrate {

BatchProgressLine::BatchProgressLine(Mode mode, std::FILE* out, std::function<std::string()> prefix,
                                     std::function<Clock::time_point()> now)
    : mode_(mode), out_(out), prefix_(std::move(prefix)), now_(std::move(now)), terminal_(out) {}

std::string BatchProgressLine::Text(const BatchProgress& p) {
  const std::string what = p.candidates == 1
                               ? std::string("candidate")
                               : "batch of " + std::to_string(p.candidates) + " candidates";
  return what + ": " + std::to_string(p.runs_done) + "/" + std::to_string(p.runs) + " runs done, " +
         RunProgress::Duration(p.elapsed_s) + ", ETA " + RunProgress::Duration(p.eta_s);
}

void BatchProgressLine::Report(const BatchProgress& p) {
  if (mode_ == Mode::kSilent) return;
  if (mode_ == Mode::kTerminal) {
    terminal_.Show(Text(p));
    return;
  }
  const Clock::time_point now = now_();
  if (last_logged_ &&
      std::chrono::duration<double>(now - *last_logged_).count() < kLogIntervalSeconds) {
    return;
  }
  last_logged_ = now;
  std::fprintf(out_, "%s%s\n", prefix_ ? prefix_().c_str() : "", Text(p).c_str());
  std::fflush(out_);
}

void BatchProgressLine::Clear() { terminal_.Clear(); }

}  // namespace triaxcal::calibrate
