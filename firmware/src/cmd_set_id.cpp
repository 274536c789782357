// snake3 set-id: give one servo a new ID, safely: the old ID must answer, the new one must be
// free, torque goes off first (EEPROM), and the servo must answer at the new ID afterwards.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>
#include <optional>

#include "cli.hpp"
#include "command.hpp"
#include "connection.hpp"
#include "exit_codes.hpp"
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
  const auto from = std::optional<std::uint8_t>(static_cast<std::uint8_t>(flags.from));
  const auto to = std::optional<std::uint8_t>(static_cast<std::uint8_t>(flags.to));
  if (*from == *to) {
    std::fprintf(stderr, "snake3 set-id: --from and --to are the same ID\n");
    return kExitUsage;
  }
  auto cfg = load_config_from_flags(f, /*config_optional=*/true);
  if (!cfg) return kExitUsage;
  if (f.sim && cfg->servos.empty()) {
    // A simulated chain needs servos: the one being renamed.
    cfg->servos.push_back(config::ServoConfig{*from, 0, 1});
  }
  int code = kExitUsage;
  auto conn = Connection::open_from_flags("set-id", f, *cfg, code);
  if (!conn) return code;
  auto bus = conn->make_bus(*cfg);
  if (!bus->ping(*from)) {
    spdlog::error("servo {} does not answer on {} at {} bps", *from, conn->path(), conn->baud());
    return kExitStartup;
  }
  if (bus->ping(*to)) {
    spdlog::error("ID {} is already in use: refusing to put two servos on one ID", *to);
    return kExitStartup;
  }
  const std::array<std::uint8_t, 1> zero{0};
  if (auto w = bus->write(*from, dxl::kTorqueEnable.address, zero); !w) {
    spdlog::error("servo {}: torque off: {}", *from, dxl::to_string(w.error()));
    return kExitFault;
  }
  const std::array<std::uint8_t, 1> id{*to};
  if (auto w = bus->write(*from, dxl::kId.address, id); !w) {
    spdlog::error("servo {}: writing ID {}: {}", *from, *to, dxl::to_string(w.error()));
    return kExitFault;
  }
  if (!bus->ping(*to)) {
    spdlog::error("servo {} did not answer at its new ID {}", *from, *to);
    return kExitFault;
  }
  std::printf("servo %d is now ID %d\n", *from, *to);
  return kExitOk;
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
