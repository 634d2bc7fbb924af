// Ctrl-C for the long unattended commands (sweep, batch): the first SIGINT asks the work to stop
// at its next check (runs in flight end with status "stopped" and are redone on resume); a second
// restores the default action and kills the process at once. Journals and atomic writes keep
// what was finished either way.
#pragma once

namespace triaxcal::calibrate {

// Installs the handler for its lifetime and clears the request flag. One at a time.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  // True once Ctrl-C was pressed while a guard was installed.
  static bool StopRequested();

 private:
  void (*previous_)(int);
};

}  // namespace triaxcal::calibrate
