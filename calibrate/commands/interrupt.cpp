#include "calibrate/commands/interrupt.h"

#include <signal.h>

#include <atomic>
#include <csignal>

#include "calibrate/distributed/ranks.h"

namespace triaxcal::calibrate {
namespace {

// std::atomic<bool>, <int> and <pid_t> are lock-free here, hence safe to use in a signal handler.
std::atomic<bool> g_stop_requested{false};
std::atomic<int> g_stop_signal{0};
std::atomic<pid_t> g_forward_pid{0};
static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag must be lock-free");
static_assert(std::atomic<int>::is_always_lock_free, "the stop signal must be lock-free");
static_assert(std::atomic<pid_t>::is_always_lock_free, "the forward pid must be lock-free");

constexpr int kExitBase = 128;  // the shell's convention: a command ended by signal s exits 128+s

extern "C" void HandleLongCommandSignal(int signal_number) {
  // The signal is recorded before the flag is raised, so that whoever sees the flag also sees
  // which signal it was (the exit code); only the first one is kept.
  int none = 0;
  g_stop_signal.compare_exchange_strong(none, signal_number);
  if (g_stop_requested.exchange(true)) {
    std::signal(signal_number, SIG_DFL);
    std::raise(signal_number);
    return;
  }
  const pid_t forward = g_forward_pid.load();
  if (forward > 0 && signal_number != SIGINT) ::kill(forward, signal_number);
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_stop_requested = false;
  g_stop_signal = 0;
  g_forward_pid = 0;
  // In an MPI job only rank 0 stops gently (and then ends the job: calibrate/main.cpp). Every
  // rank takes the same decisions, so a rank that stopped on its own signal would leave the
  // others waiting; it dies instead, mpirun ends the job, and the journal resumes it.
  installed_ = !distributed::Distributed() || distributed::IsRoot();
  if (!installed_) return;
  previous_int_ = std::signal(SIGINT, HandleLongCommandSignal);
  previous_term_ = std::signal(SIGTERM, HandleLongCommandSignal);
  previous_hup_ = std::signal(SIGHUP, HandleLongCommandSignal);
}

InterruptGuard::~InterruptGuard() {
  g_forward_pid = 0;
  if (!installed_) return;
  std::signal(SIGINT, previous_int_);
  std::signal(SIGTERM, previous_term_);
  std::signal(SIGHUP, previous_hup_);
}

bool InterruptGuard::StopRequested() { return g_stop_requested.load(); }

const std::atomic<bool>* InterruptGuard::StopFlag() { return &g_stop_requested; }

int InterruptGuard::StopSignal() { return g_stop_signal.load(); }

const char* InterruptGuard::StopSignalName() {
  switch (g_stop_signal.load()) {
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "Ctrl-C";
  }
}

int InterruptGuard::ExitCode() {
  const int signal_number = g_stop_signal.load();
  return kExitBase + (signal_number > 0 ? signal_number : SIGINT);
}

void InterruptGuard::ForwardTo(pid_t pid) { g_forward_pid = pid; }

}  // namespace triaxcal::calibrate
