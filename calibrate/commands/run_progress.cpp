#include "calibrate/commands/run_progress.h"

#include <algorithm>
#include <numeric>
#include <utility>

namespace triaxcal::calibrate {

RunProgress::RunProgress(Mode mode, std::size_t runs, std::FILE* out,
                         std::function<Clock::time_point()> now)
    : mode_(mode), runs_(runs), out_(out), now_(std::move(now)), terminal_(out) {
  start_ = now_();
}

std::string RunProgress::Duration(double seconds) {
  char text[32];
  if (seconds < 0.0 || !(seconds < 1e7)) return "--";
  const long s = static_cast<long>(seconds + 0.5);
  if (s >= 3600) {
    std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  } else if (s >= 60) {
    std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  } else {
    std::snprintf(text, sizeof text, "%lds", s);
  }
  return text;
}

double RunProgress::SecondsSince(Clock::time_point t) const {
  return std::chrono::duration<double>(now_() - t).count();
}

std::string RunProgress::Prefix() const {
  char text[64];
  std::snprintf(text, sizeof text, "[%zu/%zu %g kPa] ", index_ + 1, runs_, confining_kPa_);
  return text;
}

double RunProgress::MeanFinishedRunSeconds() const {
  if (finished_run_seconds_.empty()) return -1.0;
  return std::accumulate(finished_run_seconds_.begin(), finished_run_seconds_.end(), 0.0) /
         static_cast<double>(finished_run_seconds_.size());
}

void RunProgress::StartRun(std::size_t index, double confining_kPa) {
  index_ = index;
  confining_kPa_ = confining_kPa;
  run_start_ = now_();
  shear_start_.reset();
  last_stage_.clear();  // a log's first report of the run is printed at once
  last_shown_.reset();
  // A log line waits for the kernel's first report: a job the kernel refuses before its first
  // step (a time step above the critical one) then prints its error alone.
  if (mode_ != Mode::kTerminal) return;
  const double mean = MeanFinishedRunSeconds();
  Emit(Prefix() + "preparing the sample, " +
       (mean >= 0.0 ? "ETA " + Duration(mean * static_cast<double>(RunsAfterThis() + 1))
                    : std::string("ETA when shearing starts")));
}

void RunProgress::Update(const kernel::TriaxialProgress& p) {
  if (mode_ == Mode::kSilent) return;
  // The shear stage's rate is measured from its first report (time and fraction done).
  if (p.stage == "shearing" && !shear_start_) {
    shear_start_ = now_();
    shear_start_fraction_ = p.fraction_done;
  }
  const double interval = mode_ == Mode::kTerminal ? kTerminalRefreshSeconds : kLogIntervalSeconds;
  // A log also gets a line when the stage changes, so that it shows where the time went.
  const bool new_stage = p.stage != last_stage_;
  const bool due = !last_shown_ || SecondsSince(*last_shown_) >= interval;
  if (!due && !(new_stage && mode_ == Mode::kLog)) return;
  last_stage_ = p.stage;

  const double elapsed = SecondsSince(run_start_);
  const double mean = MeanFinishedRunSeconds();
  const double later_runs = static_cast<double>(RunsAfterThis());
  char text[200];
  if (p.stage == "shearing") {
    // The shear rate so far for the rest of this run; each later run as long as the finished
    // ones, or as this one when none has finished.
    const double f = p.fraction_done;
    const double df = f - shear_start_fraction_;
    std::string eta = "ETA when the shear rate is known";
    if (df > 0.005) {
      const double shear_left = SecondsSince(*shear_start_) * (1.0 - f) / df;
      const double per_later_run = mean >= 0.0 ? mean : elapsed + shear_left;
      eta = "ETA " + Duration(shear_left + later_runs * per_later_run);
    }
    std::snprintf(text, sizeof text, "shearing %.2f / %.4g %%, q %.1f kPa, %s, %s",
                  100.0 * p.axial_strain, 100.0 * p.target_strain, p.deviator / 1000.0,
                  Duration(elapsed).c_str(), eta.c_str());
  } else {
    char what[96];
    if (p.stage == "preparation" && p.preparation_attempt > 0) {
      std::snprintf(what, sizeof what, "preparing the sample (attempt %d, friction %.3g)",
                    p.preparation_attempt, p.preparation_friction);
    } else if (p.stage == "preparation") {
      std::snprintf(what, sizeof what, "preparing the sample (compacting the start)");
    } else if (p.stage == "consolidation") {
      std::snprintf(what, sizeof what, "consolidating");
    } else {
      std::snprintf(what, sizeof what, "%s", p.stage.c_str());
    }
    // Before shearing the first run has no basis for an ETA (the density search may take one
    // attempt or eight); later runs take the finished runs' mean.
    const std::string eta =
        mean >= 0.0 ? "ETA " + Duration(std::max(0.0, mean - elapsed) + later_runs * mean)
                    : "ETA when shearing starts";
    std::snprintf(text, sizeof text, "%s, %s, %s", what, Duration(elapsed).c_str(), eta.c_str());
  }
  Emit(Prefix() + text);
}

void RunProgress::EndRun() {
  finished_run_seconds_.push_back(SecondsSince(run_start_));
  Clear();
}

void RunProgress::Clear() { terminal_.Clear(); }

void RunProgress::Emit(const std::string& line) {
  if (mode_ == Mode::kSilent) return;
  last_shown_ = now_();
  if (mode_ == Mode::kTerminal) {
    terminal_.Show(line);
    return;
  }
  std::fprintf(out_, "triaxcal run: [%s] %s\n", Duration(SecondsSince(start_)).c_str(),
               line.c_str());
  std::fflush(out_);
}

}  // namespace triaxcal::calibrate
