// build/bin/snake3: the FUM Snake-3 controller. Global flags: --version, --help, -v (debug log),
// -q (warnings and errors only); then a subcommand (see `snake3 --help`).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "commands/command.hpp"

#ifndef SNAKE3_VERSION
#define SNAKE3_VERSION "unknown"
#endif

int main(int argc, char** argv) {
  // Logs go to stderr so that stdout stays for results (scan lines, summaries) scripts read.
  auto logger = spdlog::stderr_color_mt("snake3");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^[%L]%$ %v");
  spdlog::set_level(spdlog::level::info);
  const std::vector<std::string> args(argv + 1, argv + argc);
  return snake3::app::run_cli(args, snake3::app::commands(), SNAKE3_VERSION);
}
