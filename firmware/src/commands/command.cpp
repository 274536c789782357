#include "commands/command.hpp"

#include <array>
#include <cstdio>

#include "cli/exit_codes.hpp"

namespace snake3::app {

#if !SNAKE3_WITH_TUNE
// The board's build has no tuner (tools/tune/ needs MuJoCo and NLopt, host only): the command
// stays in `snake3 --help` so that a script learns why, rather than "unknown command".
Action add_tune(CLI::App& parent) {
  auto& cmd = add_subcommand(parent, "tune", "(host only) search the fastest feasible gait",
                             "[...]", "The tuner is a host tool: run it on a PC build of snake3.");
  // Whatever flags a tuner's command line has are this command's, not the top's: kept, so the
  // answer is why there is no tuner rather than "arguments not expected".
  cmd.allow_extras();
  cmd.fallthrough(false);
  return [] {
    std::fprintf(stderr,
                 "snake3 tune: this build has no tuner: it is a host tool that needs the physics "
                 "backend (MuJoCo) and NLopt; run snake3 tune on a PC build and copy the "
                 "TUNED.yaml it writes to the board\n");
    return kExitUsage;
  };
}
#endif

std::span<const AddCommand> commands() {
  static constexpr std::array<AddCommand, 9> kCommands{
      add_calibrate, add_conformance, add_plan,   add_relax, add_run,
      add_scan,      add_set_baud,    add_set_id, add_tune,
  };
  return kCommands;
}

}  // namespace snake3::app
