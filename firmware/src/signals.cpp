#include "signals.hpp"

#include <atomic>
#include <csignal>

namespace snake3::app {
namespace {

std::atomic<int> g_stop_requests{0};
// A signal handler may only touch a lock-free atomic. On ARMv4T/ARMv5 (no ldrex/strex) GCC
// reports ATOMIC_INT_LOCK_FREE == 1 ("sometimes"): its atomics go through the kernel's
// cmpxchg helper at 0xffff0fc0, which is lock-free and async-signal-safe, so 1 suffices.
static_assert(ATOMIC_INT_LOCK_FREE >= 1, "signal handler needs a lock-free flag");

extern "C" void on_stop_signal(int /*sig*/) {
  g_stop_requests.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

bool install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  return sigaction(SIGINT, &sa, nullptr) == 0 && sigaction(SIGTERM, &sa, nullptr) == 0;
}

void restore_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = SIG_DFL;
  sigemptyset(&sa.sa_mask);
  (void)sigaction(SIGINT, &sa, nullptr);
  (void)sigaction(SIGTERM, &sa, nullptr);
}

int stop_requests() {
  return g_stop_requests.load(std::memory_order_relaxed);
}

void request_stop() {
  g_stop_requests.fetch_add(1, std::memory_order_relaxed);
}

void clear_stop_requests() {
  g_stop_requests.store(0, std::memory_order_relaxed);
}

StopSignalScope::StopSignalScope() {
  clear_stop_requests();
  installed_ = install_stop_signals();
}

StopSignalScope::~StopSignalScope() {
  if (installed_) restore_stop_signals();
}

}  // namespace snake3::app
