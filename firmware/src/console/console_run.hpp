#pragma once
// `snake3 run --http [ADDR:]PORT [--wait-for-start]`: the operator console of a run (its hand-offs
// and its server), started before the run's start-up so its URL and token are in the log from the
// beginning. Builds without SNAKE3_WITH_HTTP too: --http then answers that this build has no
// console (exit 2).
#include <memory>
#include <string>

#include "run/console_link.hpp"
#include "run/runtime.hpp"
#include "snake3/config/config.hpp"

namespace snake3::app {

struct ConsoleFlags {
  std::string http;  // --http [ADDR:]PORT ("" = http.listen of the configuration)
  bool wait_for_start = false;
};

// Name of the token file written next to the telemetry (or in the current folder).
inline constexpr const char* kTokenFileName = "snake3-console.token";

class ConsoleSession {
 public:
  virtual ~ConsoleSession() = default;
  [[nodiscard]] virtual ConsoleLink* link() = 0;
  // After Robot::run(): serves the final state to open streams briefly, then stops the server.
  virtual void after_run() = 0;
};

// The console the flags and the configuration ask for, started; nullptr with exit_code 0 when
// none is asked for, nullptr with exit_code 2 (usage: --http on a build without it, a bad
// address, a token file already there that is not a stale one of ours) or 5 (cannot listen,
// cannot write the token file) when it cannot start.
[[nodiscard]] std::unique_ptr<ConsoleSession> open_console(config::Config& cfg,
                                                           const ConsoleFlags& flags,
                                                           const RunOptions& run, int& exit_code);

}  // namespace snake3::app
