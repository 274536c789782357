// build/bin/snake3: the FUM Snake-3 controller. Global flags: --version, --help, -v (debug log),
// -q (warnings and errors only); then a subcommand (see `snake3 --help`).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <string_view>
#include <vector>

#include "src/command.hpp"
#include "src/exit_codes.hpp"

#ifndef SNAKE3_VERSION
#define SNAKE3_VERSION "unknown"
#endif

namespace {

void print_help() {
  std::printf("snake3 %s - controller of the FUM Snake-3 worm robot (AX-12 servo chain)\n\n",
              SNAKE3_VERSION);
  std::printf(
      "usage: snake3 [-v|-q] <command> [flags]   (snake3 <command> --help for its flags)\n\n");
  for (const auto& c : snake3::app::commands()) {
    std::printf("  %-12.*s %.*s\n", static_cast<int>(c.name.size()), c.name.data(),
                static_cast<int>(c.summary.size()), c.summary.data());
  }
  std::printf(
      "\nexit codes: 0 done, 2 usage/config error, 3 servo or bus fault, 4 gait refused by "
      "the limits, 5 start-up failure\n");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace snake3::app;
  // Logs go to stderr so that stdout stays for results (scan lines, summaries) scripts read.
  auto logger = spdlog::stderr_color_mt("snake3");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^[%L]%$ %v");
  spdlog::set_level(spdlog::level::info);

  std::vector<std::string_view> args(argv + 1, argv + argc);
  std::size_t i = 0;
  for (; i < args.size(); ++i) {
    const auto a = args[i];
    if (a == "--version") {
      std::printf("snake3 %s\n", SNAKE3_VERSION);
      return kExitOk;
    }
    if (a == "--help" || a == "-h") {
      print_help();
      return kExitOk;
    }
    if (a == "-v" || a == "--verbose") {
      spdlog::set_level(spdlog::level::debug);
    } else if (a == "-q" || a == "--quiet") {
      spdlog::set_level(spdlog::level::warn);
    } else {
      break;
    }
  }
  if (i >= args.size()) {
    print_help();
    return kExitUsage;
  }
  const auto name = args[i];
  for (const auto& c : commands()) {
    if (c.name == name) {
      std::vector<std::string_view> rest(args.begin() + static_cast<std::ptrdiff_t>(i) + 1,
                                         args.end());
      // Global -v/-q are also accepted after the subcommand name, before its own flags.
      std::erase_if(rest, [](std::string_view a) {
        if (a == "-v" || a == "--verbose") return spdlog::set_level(spdlog::level::debug), true;
        if (a == "-q" || a == "--quiet") return spdlog::set_level(spdlog::level::warn), true;
        return false;
      });
      return c.run(rest);
    }
  }
  std::fprintf(stderr, "snake3: unknown command '%.*s' (see snake3 --help)\n",
               static_cast<int>(name.size()), name.data());
  return kExitUsage;
}
