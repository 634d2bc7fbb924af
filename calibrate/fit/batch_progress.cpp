#include "calibrate/fit/batch_progress.h"

namespace triaxcal::calibrate {

void BatchProgressTracker::Add(double expected_seconds) {
  ++runs_;
  if (expected_seconds > 0.0) {
    ++known_;
    known_seconds_ += expected_seconds;
  }
}

double BatchProgressTracker::UnknownRunWeight() const {
  return known_ > 0 ? known_seconds_ / static_cast<double>(known_) : 1.0;
}

BatchProgress BatchProgressTracker::RunEnded(double expected_seconds, double elapsed_s) {
  ++runs_done_;
  if (expected_seconds > 0.0) {
    ++known_done_;
    known_done_seconds_ += expected_seconds;
  }
  BatchProgress p;
  p.runs_done = runs_done_;
  p.runs = runs_;
  p.candidates = candidates_;
  p.elapsed_s = elapsed_s;
  // The expected work (run-seconds) of every run and of the finished ones; a run without an
  // expected duration weighs the mean of the known ones (or 1 when none is known).
  const double unknown_weight = UnknownRunWeight();
  const double total = known_seconds_ + unknown_weight * static_cast<double>(runs_ - known_);
  const double done =
      known_done_seconds_ + unknown_weight * static_cast<double>(runs_done_ - known_done_);
  if (done > 0.0) p.eta_s = elapsed_s * (total - done) / done;
  return p;
}

}  // namespace triaxcal::calibrate
