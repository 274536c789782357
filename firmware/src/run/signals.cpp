#include "run/signals.hpp"

#include <array>
#include <atomic>
#include <csignal>

namespace snake3::app {
namespace {

std::atomic<int> g_stop_requests{0};
std::atomic<int> g_last_signal{0};
// A signal handler may only touch a lock-free atomic. On ARMv4T/ARMv5 (no ldrex/strex) GCC
// reports ATOMIC_INT_LOCK_FREE == 1 ("sometimes"): its atomics go through the kernel's
// cmpxchg helper at 0xffff0fc0, which is lock-free and async-signal-safe, so 1 suffices.
static_assert(ATOMIC_INT_LOCK_FREE >= 1, "signal handler needs a lock-free flag");

constexpr std::array kStopSignals = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGALRM, SIGXCPU, SIGPWR};
constexpr std::array kIgnoredSignals = {SIGPIPE,   SIGXFSZ, SIGUSR1, SIGUSR2,
                                        SIGVTALRM, SIGPROF, SIGIO,   SIGSTKFLT};
// Room for the classic signals and the real-time range (NSIG is 65 on Linux).
constexpr int kMaxSignal = 65;
std::array<struct sigaction, kMaxSignal> g_saved{};
std::array<bool, kMaxSignal> g_changed{};

extern "C" void on_stop_signal(int sig) {
  g_last_signal.store(sig, std::memory_order_relaxed);
  g_stop_requests.fetch_add(1, std::memory_order_relaxed);
}

bool set(int sig, void (*handler)(int)) {
  if (sig <= 0 || sig >= kMaxSignal) return true;
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  const auto k = static_cast<std::size_t>(sig);
  if (sigaction(sig, &sa, &g_saved[k]) != 0) return false;
  g_changed[k] = true;
  return true;
}

}  // namespace

const int* stop_signal_list(int& count) {
  count = static_cast<int>(kStopSignals.size());
  return kStopSignals.data();
}

const int* ignored_signal_list(int& count) {
  count = static_cast<int>(kIgnoredSignals.size());
  return kIgnoredSignals.data();
}

bool install_stop_signals() {
  bool ok = true;
  for (int sig : kStopSignals) ok = set(sig, on_stop_signal) && ok;
  for (int sig : kIgnoredSignals) ok = set(sig, SIG_IGN) && ok;
  // Real-time signals: nothing of ours sends or expects one; their default ends the process.
  // SIGRTMIN is above the ones the C library keeps for its threads.
  for (int sig = SIGRTMIN; sig <= SIGRTMAX; ++sig) ok = set(sig, SIG_IGN) && ok;
  return ok;
}

void restore_stop_signals() {
  for (int sig = 1; sig < kMaxSignal; ++sig) {
    const auto k = static_cast<std::size_t>(sig);
    if (!g_changed[k]) continue;
    (void)sigaction(sig, &g_saved[k], nullptr);
    g_changed[k] = false;
  }
}

int stop_requests() {
  return g_stop_requests.load(std::memory_order_relaxed);
}

int last_stop_signal() {
  return g_last_signal.load(std::memory_order_relaxed);
}

const char* signal_name(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    case SIGQUIT:
      return "SIGQUIT";
    case SIGALRM:
      return "SIGALRM";
    case SIGXCPU:
      return "SIGXCPU";
    case SIGPWR:
      return "SIGPWR";
    case 0:
      return "none";
    default:
      return "another signal";
  }
}

void request_stop() {
  g_stop_requests.fetch_add(1, std::memory_order_relaxed);
}

void clear_stop_requests() {
  g_stop_requests.store(0, std::memory_order_relaxed);
  g_last_signal.store(0, std::memory_order_relaxed);
}

StopSignalScope::StopSignalScope() {
  clear_stop_requests();
  installed_ = install_stop_signals();
}

StopSignalScope::~StopSignalScope() {
  restore_stop_signals();
}

}  // namespace snake3::app
