// How far one simulation batch of a calibration has got (a candidate's conditions, or the
// finite-difference candidates of a Jacobian at once), as the DEM simulator reports it each time
// one of the batch's runs ends, and the time it has left.
#pragma once

#include <cstddef>

namespace triaxcal::calibrate {

struct BatchProgress {
  std::size_t runs_done = 0;
  std::size_t runs = 0;
  std::size_t candidates = 0;
  double elapsed_s = 0.0;
  // Seconds until the batch's last run ends; negative while there is no basis (no run ended).
  double eta_s = -1.0;
};

// Counts a batch's runs and estimates its time left. Each run comes with its expected duration:
// the same condition's run in the previous batch, 0 where there was none. The estimate scales
// the expected time left by how long the finished runs took against what they were expected to
// take, so that a busier machine or a candidate with stiffer contacts corrects it as it goes;
// a run with no expected duration counts as the mean of those known, and with none known the
// runs count alike. The batch's last runs share fewer cores than the first, so the estimate
// runs a little short near the end. Not thread-safe; RunTriaxialBatch's on_done is never called
// concurrently.
class BatchProgressTracker {
 public:
  explicit BatchProgressTracker(std::size_t candidates) : candidates_(candidates) {}

  // A run joins the batch (a run whose reconsolidation missed joins again to search its own).
  void Add(double expected_seconds);
  // A run that was added ended, `elapsed_s` after the batch started.
  BatchProgress RunEnded(double expected_seconds, double elapsed_s);

 private:
  // The expected seconds a run without an expected duration stands for: the mean of the known
  // ones, or 1 when none is known (then every run weighs the same).
  double UnknownRunWeight() const;

  std::size_t candidates_;
  std::size_t runs_ = 0, runs_done_ = 0;
  // Of the runs with an expected duration: how many, and the sum of their expected seconds,
  // over all and over the finished ones.
  std::size_t known_ = 0, known_done_ = 0;
  double known_seconds_ = 0.0, known_done_seconds_ = 0.0;
};

}  // namespace triaxcal::calibrate
