#pragma once
// The operator console's HTTP server (`snake3 run --http [ADDR:]PORT`, docs/console.md): the
// dashboard page and its assets (compiled in), GET /api/state, GET /api/telemetry (Server-Sent
// Events), POST /api/gait, /api/stop, /api/relax, /api/start. It runs on threads of its own at
// normal priority (SCHED_OTHER, small stacks, created before the loop enters real time) and talks
// to the loop only through the ConsoleLink. Built with SNAKE3_WITH_HTTP (cpp-httplib).
#include <chrono>
#include <memory>
#include <string>

#include "console_api.hpp"
#include "console_link.hpp"
#include "snake3/core/result.hpp"

namespace snake3::app {

// Concurrent GET /api/telemetry streams; more are answered 503.
inline constexpr int kMaxConsoleStreams = 8;

class ConsoleServer {
 public:
  ConsoleServer(ConsoleSetup setup, ConsoleLink& link);
  ~ConsoleServer();  // stop()
  ConsoleServer(const ConsoleServer&) = delete;
  ConsoleServer& operator=(const ConsoleServer&) = delete;

  // Binds ADDR:PORT (0: any free port) and serves on its own thread; the bound port, or why not.
  Result<int, std::string> start(const std::string& address, int port);
  // After the run (the final snapshot published): keeps serving while telemetry streams are open
  // so they deliver the final state, then a short grace for a last GET /api/state; at most `max`.
  void linger(std::chrono::milliseconds max);
  void stop();
  [[nodiscard]] int streams() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace snake3::app
