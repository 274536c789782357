// snake3 relax: torque off everywhere (a broadcast WRITE of Torque Enable = 0, which every servo
// executes whatever its ID and none answers), then, with a configuration, each servo read back.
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

int run_relax(const ConnectionFlags& f) {
  auto cfg = load_config_from_flags(f, /*config_optional=*/true);
  if (!cfg) return kExitUsage;
  int code = kExitUsage;
  auto conn = Connection::open_from_flags("relax", f, *cfg, code);
  if (!conn) return code;
  auto bus = conn->make_bus(*cfg);
  const std::array<std::uint8_t, 1> zero{0};
  // Twice: a broadcast is never confirmed, and a byte lost to noise would leave one servo on.
  for (int i = 0; i < 2; ++i) {
    if (auto w = bus->write(dxl::kBroadcastId, dxl::kTorqueEnable.address, zero); !w) {
      spdlog::error("torque off (broadcast): {}", dxl::to_string(w.error()));
      return kExitFault;
    }
  }
  spdlog::info("torque off (broadcast) on {}", conn->path());
  int rc = kExitOk;
  for (const auto& s : cfg->servos) {
    std::array<std::uint8_t, 1> te{};
    auto r = bus->read(static_cast<std::uint8_t>(s.id), dxl::kTorqueEnable.address, te);
    if (!r) {
      std::printf("servo %3d  no reply (%.*s)\n", s.id,
                  static_cast<int>(dxl::to_string(r.error()).size()),
                  dxl::to_string(r.error()).data());
      rc = kExitStartup;
    } else {
      // A servo that missed both broadcasts gets its own write (repeated until read back off).
      const bool off = te[0] == 0 || write_byte_verified(*bus, static_cast<std::uint8_t>(s.id),
                                                         dxl::kTorqueEnable.address, 0);
      std::printf("servo %3d  torque %s\n", s.id, off ? "off" : "ON");
      if (!off) rc = kExitFault;
    }
  }
  return rc;
}

}  // namespace

Action add_relax(CLI::App& parent) {
  auto& cmd =
      add_subcommand(parent, "relax", "torque off on every servo",
                     "(--sim | --port PATH [--baud BPS]) [--config FILE]",
                     "Torque off on every servo on the bus (broadcast). With --config, each "
                     "configured servo is\nread back and listed.");
  auto f = std::make_shared<ConnectionFlags>();
  add_connection_flags(cmd, *f);
  return [f] { return run_relax(*f); };
}

}  // namespace snake3::app
