#pragma once
// Stop signals as a counter the loop polls once a tick (the first brings the gait to rest,
// then hold or relax, flush, summary, exit 0). The handler only stores to a lock-free atomic:
// async-signal safe, no allocation, no logging.
//
// Every signal whose default action would end the process and that can be caught gets a
// disposition while a run is in progress (StopSignalScope), so none can leave torque on without
// the policy and the summary:
//   stop (as SIGTERM):  SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGALRM, SIGXCPU, SIGPWR
//   ignored:            SIGPIPE, SIGXFSZ (the failed write reports it: a telemetry write
//                       failure, exit 3), SIGUSR1, SIGUSR2, SIGVTALRM, SIGPROF, SIGIO,
//                       SIGSTKFLT, SIGRTMIN..SIGRTMAX
// The run folder's README says why each. Left at their defaults: SIGKILL and SIGSTOP (cannot
// be caught), SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGTRAP, SIGSYS (the process itself is
// broken: nothing it does next can be trusted), and the job-control signals (they stop, not end).
namespace snake3::app {

// The signals handled like SIGTERM, and those ignored (the RT range is added at run time).
[[nodiscard]] const int* stop_signal_list(int& count);
[[nodiscard]] const int* ignored_signal_list(int& count);

// Installs the handler for every stop signal and SIG_IGN for every ignored one (SA_RESTART
// off, so a blocking read returns EINTR and the deadline logic takes over). Returns false when
// a sigaction fails.
bool install_stop_signals();
// Restores the dispositions found by install_stop_signals().
void restore_stop_signals();
// Number of stop signals received since install (0 = none). A second signal asks for an
// immediate stop without the ramp.
[[nodiscard]] int stop_requests();
// The last stop signal received (0: none); for the log and the summary.
[[nodiscard]] int last_stop_signal();
// "SIGHUP", "SIGTERM", ... for the signals above; "signal N" for any other.
[[nodiscard]] const char* signal_name(int sig);
// For tests and for commands that stop on their own: as if a signal arrived.
void request_stop();
void clear_stop_requests();

// The handlers for as long as it lives: installed (the counter cleared) on construction, the
// earlier dispositions restored on destruction.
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
