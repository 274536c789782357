// snake3 set-id: give one servo a new ID, safely: the old ID must answer, the new one must be
// free (no reply to repeated PINGs: a lost reply never makes a duplicate), torque goes off
// first (EEPROM), and afterwards the servo must answer at the new ID and nothing at the old one
// (maintenance.hpp). Each failure says where the servo answers.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "maintenance/maintenance.hpp"
#include "snake3/dxl/control_table.hpp"

namespace snake3::app {
namespace {

struct SetIdFlags {
  ConnectionFlags conn;
  int from = -1;
  int to = -1;
};

int run_set_id(const SetIdFlags& flags) {
  const auto& f = flags.conn;
  const auto from = static_cast<std::uint8_t>(flags.from);  // 0..253: checked by the parser
  const auto to = static_cast<std::uint8_t>(flags.to);
  if (from == to) {
    std::fprintf(stderr, "snake3 set-id: --from and --to are the same ID\n");
    return kExitUsage;
  }
  auto cfg = load_config_from_flags(f, /*config_optional=*/true);
  if (!cfg) return kExitUsage;
  if (f.sim && cfg->servos.empty()) {
    // A simulated chain needs servos: the one being renamed.
    cfg->servos.push_back(config::ServoConfig{from, 0, 1});
  }
  int code = kExitUsage;
  auto conn = Connection::open_from_flags("set-id", f, *cfg, code);
  if (!conn) return code;
  auto bus = conn->make_bus(*cfg);
  const Outcome o = set_servo_id(*bus, from, to);
  for (const auto& line : o.lines) {
    if (o.exit_code == kExitOk) {
      std::printf("%s\n", line.c_str());
    } else {
      spdlog::error("{} on {} at {} bps", line, conn->path(), conn->baud());
    }
  }
  return o.exit_code;
}

}  // namespace

Action add_set_id(CLI::App& parent) {
  auto& cmd =
      add_subcommand(parent, "set-id", "give one servo a new ID",
                     "--from ID --to ID (--sim | --port PATH [--baud BPS]) [--config FILE]");
  auto f = std::make_shared<SetIdFlags>();
  add_connection_flags(cmd, f->conn);
  cmd.add_option("--from", f->from, "the servo's current ID (0..253)")
      ->type_name("ID")
      ->required()
      ->check(CLI::Range(0, int{dxl::kMaxId}).description(""));
  cmd.add_option("--to", f->to, "its new ID (0..253, not in use)")
      ->type_name("ID")
      ->required()
      ->check(CLI::Range(0, int{dxl::kMaxId}).description(""));
  return [f] { return run_set_id(*f); };
}

}  // namespace snake3::app
