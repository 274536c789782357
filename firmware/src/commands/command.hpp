#pragma once
// Subcommands of build/bin/snake3. Each lives in its own commands/cmd_<name>.cpp (the tuner's in
// tools/tune/cmd_tune.cpp) as an
// `add_<name>` function (cli.hpp: AddCommand); commands() lists them in the order `snake3 --help`
// shows them, main.cpp hands that list to run_cli().
#include <span>

#include "cli/cli.hpp"

namespace snake3::app {

Action add_calibrate(CLI::App& parent);
Action add_conformance(CLI::App& parent);
Action add_plan(CLI::App& parent);
Action add_relax(CLI::App& parent);
Action add_run(CLI::App& parent);
Action add_scan(CLI::App& parent);
Action add_set_baud(CLI::App& parent);
Action add_set_id(CLI::App& parent);
Action add_tune(CLI::App& parent);

// Every subcommand, in name order.
[[nodiscard]] std::span<const AddCommand> commands();

}  // namespace snake3::app
