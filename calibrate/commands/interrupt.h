// Ctrl-C, SIGTERM and SIGHUP for the long commands (run, calibrate, sweep, batch): the first of
// them asks the work to stop at its next check (runs in flight end with status "stopped" and are
// redone on resume); a second, of any of the three, restores the default action and kills the
// process at once. Journals and atomic writes keep what was finished either way.
//
// SIGTERM (kill, systemd, a batch scheduler's time limit) and SIGHUP (the terminal closed under a
// run started without nohup) are treated like Ctrl-C because each of them otherwise kills a
// command mid-write of nothing: the outputs of the run in progress would be lost, while a stop at
// the next check costs at most one observer interval. The exit code tells which signal it was,
// by the shell's convention 128 + signal: 130 SIGINT, 143 SIGTERM, 129 SIGHUP.
#pragma once

#include <sys/types.h>

#include <atomic>

namespace triaxcal::calibrate {

// Installs the handler for SIGINT, SIGTERM and SIGHUP for its lifetime and clears the request.
// One at a time.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  // True once one of the three signals arrived while a guard was installed.
  static bool StopRequested();
  // The flag itself, for code that polls an atomic (CalibrationOptions::stop_requested).
  static const std::atomic<bool>* StopFlag();
  // The first signal that asked to stop; 0 if none did.
  static int StopSignal();
  // "Ctrl-C", "SIGTERM" or "SIGHUP", for messages; "Ctrl-C" if none arrived.
  static const char* StopSignalName();
  // 128 + StopSignal() (130 if none arrived): what the command returns when it stopped.
  static int ExitCode();
  // While `pid` > 0, a SIGTERM or SIGHUP is passed on to that process (the batch's job): a kill
  // aimed at the batch alone would otherwise wait for the job to finish. SIGINT is not passed on:
  // Ctrl-C already reaches the whole foreground process group, the job included.
  static void ForwardTo(pid_t pid);

 private:
  bool installed_ = false;
  void (*previous_int_)(int) = nullptr;
  void (*previous_term_)(int) = nullptr;
  void (*previous_hup_)(int) = nullptr;
};

}  // namespace triaxcal::calibrate
