#pragma once
// SIGINT/SIGTERM as a counter the loop polls once a tick (the first brings the gait to rest,
// then hold or relax, flush, exit 0). The handler only stores to a lock-free atomic: async-signal
// safe, no allocation, no logging.
namespace snake3::app {

// Installs handlers for SIGINT and SIGTERM (SA_RESTART off, so a blocking read returns EINTR
// and the deadline logic takes over). Returns false when sigaction fails.
bool install_stop_signals();
// Restores the default dispositions.
void restore_stop_signals();
// Number of stop signals received since install (0 = none). A second signal asks for an
// immediate stop without the ramp.
[[nodiscard]] int stop_requests();
// For tests and for commands that stop on their own: as if a signal arrived.
void request_stop();
void clear_stop_requests();

// The handlers for as long as it lives: installed (the counter cleared) on construction, the
// default dispositions restored on destruction.
class StopSignalScope {
 public:
  StopSignalScope();
  ~StopSignalScope();
  StopSignalScope(const StopSignalScope&) = delete;
  StopSignalScope& operator=(const StopSignalScope&) = delete;
  [[nodiscard]] bool installed() const { return installed_; }

 private:
  bool installed_ = false;
};

}  // namespace snake3::app
