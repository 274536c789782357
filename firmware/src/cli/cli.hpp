#pragma once
// The command line of build/bin/snake3, on CLI11: one subcommand per cmd_<name>.cpp, each added
// by its own `add_<name>(CLI::App&)` (listed in command.cpp), `--help` at the top and per
// subcommand, and one exit code (2) for every usage error, with CLI11's message naming the flag.
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace snake3::app {

// What a parsed subcommand does; returns an ExitCode (exit_codes.hpp).
using Action = std::function<int()>;
// Adds one subcommand to `parent`, binding its flags to state the returned Action reads.
using AddCommand = Action (*)(CLI::App& parent);

// A subcommand whose help starts "usage: snake3 NAME SYNOPSIS", then the flags, then `footer`.
CLI::App& add_subcommand(CLI::App& parent, const std::string& name, const std::string& summary,
                         const std::string& synopsis, const std::string& footer = "");

// Parses `args` (argv without the program name) against the subcommands `commands` add and runs
// the one given. Global flags: --version, --help/-h, -v/--verbose (debug log), -q/--quiet
// (warnings and errors only), also accepted after the subcommand's name. A usage error prints
// "snake3 [CMD]: MESSAGE (see snake3 [CMD] --help)" on stderr and returns 2; help returns 0.
// An option given an empty value (`--telemetry ''`: a script's unset variable) is such an
// error, naming the option, for every option that takes a value.
int run_cli(const std::vector<std::string>& args, std::span<const AddCommand> commands,
            std::string_view version);

// "1-8", "1,3,5-7" -> sorted, unique IDs; empty optional on a malformed list or an ID outside
// [lo, hi].
[[nodiscard]] std::optional<std::vector<int>> parse_id_list(std::string_view s, int lo, int hi);

// Validators with messages for the user: a list of IDs in [lo, hi] (as parse_id_list), and a
// finite number > 0.
[[nodiscard]] CLI::Validator id_list(int lo, int hi);
[[nodiscard]] CLI::Validator positive_number();

}  // namespace snake3::app
