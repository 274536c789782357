#pragma once
// Subcommands of build/bin/snake3. Each lives in its own firmware/src/cmd_<name>.cpp and
// registers itself with SNAKE3_COMMAND; main.cpp parses the global flags and dispatches.
#include <span>
#include <string_view>
#include <vector>

namespace snake3::app {

// Arguments after the subcommand name, e.g. {"--port", "/dev/ttyUSB0"} for `snake3 scan --port ..`.
using Args = std::span<const std::string_view>;

struct Command {
  std::string_view name;
  std::string_view summary;  // one line for `snake3 --help`
  int (*run)(Args args);     // returns an ExitCode
};

// Registered commands in name order.
[[nodiscard]] const std::vector<Command>& commands();
bool register_command(const Command& c);

}  // namespace snake3::app

// At namespace scope in a cmd_*.cpp: SNAKE3_COMMAND(scan, "ping servos and list them", run_scan);
#define SNAKE3_COMMAND(ident, summary, fn)                                          \
  namespace {                                                                       \
  [[maybe_unused]] const bool snake3_command_registered_##ident =                   \
      ::snake3::app::register_command(::snake3::app::Command{#ident, summary, fn}); \
  }

// For a command whose name is not an identifier:
// SNAKE3_COMMAND_NAMED(set_id, "set-id", "give one servo a new ID", run_set_id);
#define SNAKE3_COMMAND_NAMED(ident, name, summary, fn)                            \
  namespace {                                                                     \
  [[maybe_unused]] const bool snake3_command_registered_##ident =                 \
      ::snake3::app::register_command(::snake3::app::Command{name, summary, fn}); \
  }
