#include "calibrate/commands/interrupt.h"

#include <atomic>
#include <csignal>

namespace triaxcal::calibrate {
namespace {

// std::atomic<bool> is lock-free here, hence safe to set in a signal handler.
std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the SIGINT flag must be lock-free");

extern "C" void HandleLongCommandInterrupt(int) {
  if (g_stop_requested.exchange(true)) {
    std::signal(SIGINT, SIG_DFL);
    std::raise(SIGINT);
  }
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_stop_requested = false;
  previous_ = std::signal(SIGINT, HandleLongCommandInterrupt);
}

InterruptGuard::~InterruptGuard() { std::signal(SIGINT, previous_); }

bool InterruptGuard::StopRequested() { return g_stop_requested.load(); }

}  // namespace triaxcal::calibrate
