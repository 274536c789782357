#pragma once
// The operator console's HTTP server (`snake3 run --http [ADDR:]PORT`, docs/console.md): the
// dashboard page and its assets (compiled in), GET /api/state, GET /api/telemetry (Server-Sent
// Events), POST /api/gait, /api/stop, /api/relax, /api/start.
//
// One I/O thread owns the listening socket and every connection that is not being answered: it
// reads a request's header and body without blocking (a request must arrive whole within
// kConsoleRequestTimeout of its first byte, at most kConsoleMaxPendingPerPeer half-sent requests
// from one address), and it writes every telemetry stream itself (one JSON a sample for all of
// them, no thread a stream). A complete request goes to the pool of its kind: controls (stop,
// relax, start), gait changes (the planner) and the rest (page, state), so neither slow clients,
// open streams, a long planning nor a page load can keep Stop from being answered. cpp-httplib
// parses and routes each request (`process_request` over a stream of our own).
//
// The threads run at normal priority (SCHED_OTHER, small stacks, created before the loop enters
// real time) and talk to the loop only through the ConsoleLink. stop() never waits on a request
// in progress: it closes the sockets, lets go of the link, and leaves a worker still planning to
// finish on its own. Built with SNAKE3_WITH_HTTP (cpp-httplib).
#include <chrono>
#include <memory>
#include <string>

#include "console/console_api.hpp"
#include "run/console_link.hpp"
#include "snake3/core/result.hpp"

namespace snake3::app {

// Concurrent GET /api/telemetry streams (written by one thread); more are answered 503.
inline constexpr int kMaxConsoleStreams = 64;
// Connections at once (each is a socket and a small buffer); more are closed when accepted.
inline constexpr int kMaxConsoleConnections = 256;
// Connections from one address whose request has not arrived whole; more are closed.
inline constexpr int kConsoleMaxPendingPerPeer = 128;
// A request's header and body must arrive within this of its first byte (408 and closed).
inline constexpr std::chrono::milliseconds kConsoleRequestTimeout{5000};
// An idle keep-alive connection is closed after this.
inline constexpr std::chrono::milliseconds kConsoleIdleTimeout{5000};

class ConsoleServer {
 public:
  ConsoleServer(ConsoleSetup setup, ConsoleLink& link);
  ~ConsoleServer();  // stop()
  ConsoleServer(const ConsoleServer&) = delete;
  ConsoleServer& operator=(const ConsoleServer&) = delete;

  // Binds ADDR:PORT (0: any free port) and serves on its own threads; the bound port, or why not.
  Result<int, std::string> start(const std::string& address, int port);
  // After the run (the final snapshot published): keeps serving while telemetry streams are open
  // so they deliver the final state, then a short grace for a last GET /api/state; at most `max`.
  void linger(std::chrono::milliseconds max);
  // Closes every connection and lets go of the link at once, whatever a worker is doing.
  void stop();
  [[nodiscard]] int streams() const;
  // This run's id (in GET /api/state and the stream's state events).
  [[nodiscard]] const std::string& run_id() const;

  struct Core;

 private:
  std::shared_ptr<Core> core_;
};

}  // namespace snake3::app
