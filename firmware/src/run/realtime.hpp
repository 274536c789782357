#pragma once
// Real-time scheduling of the loop thread where the system allows it: SCHED_FIFO and all memory
// locked (no page faults inside a tick). Unprivileged hosts and containers refuse both; the loop
// then runs at normal priority and says so once at start-up.
#include <string>

namespace snake3::app {

struct RealtimeOutcome {
  bool fifo = false;    // SCHED_FIFO granted to the calling thread
  bool locked = false;  // mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  std::string message;  // one line for the log, naming what was refused and why
};

// Tries SCHED_FIFO at `priority` (1..99) for the calling thread and mlockall. Never throws.
[[nodiscard]] RealtimeOutcome enter_realtime(int priority);
// Undoes enter_realtime (back to SCHED_OTHER, munlockall) so later, non-loop work is ordinary.
void leave_realtime(const RealtimeOutcome& o);

// Real time for as long as it lives: enter_realtime on construction, leave_realtime on
// destruction.
class RealtimeScope {
 public:
  explicit RealtimeScope(int priority) : outcome_(enter_realtime(priority)) {}
  ~RealtimeScope() { leave_realtime(outcome_); }
  RealtimeScope(const RealtimeScope&) = delete;
  RealtimeScope& operator=(const RealtimeScope&) = delete;
  [[nodiscard]] const RealtimeOutcome& outcome() const { return outcome_; }

 private:
  RealtimeOutcome outcome_;
};

}  // namespace snake3::app
