// snake3 set-baud: move every configured servo and the port to a new AX baud value, safely.
//   1. every servo answers at the current rate (else nothing is changed: exit 5);
//   2. the new rate is one the AX-12 makes within 3 % (2 Mbps / (register + 1)) and the port
//      can set;
//   3. each servo's Baud Rate register (4) is written (torque off first: EEPROM); its reply, if
//      its status return level gives one, still comes at the old rate;
//   4. the port switches; every servo is pinged at the new rate. Any that is missing is looked
//      for at the old rate and reported (exit 3), so the chain is never left split silently.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "cli.hpp"
#include "command.hpp"
#include "connection.hpp"
#include "exit_codes.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"
#include "snake3/hal/linux_serial_port.hpp"

namespace snake3::app {
namespace {

struct SetBaudFlags {
  ConnectionFlags conn;
  std::uint32_t to = 0;
};

int run_set_baud(const SetBaudFlags& flags) {
  const auto& f = flags.conn;
  const auto* to = &flags.to;
  const auto target = static_cast<std::uint32_t>(*to);
  const auto reg = dxl::bps_to_baud_register(target);
  if (std::fabs(reg.error) >= 0.03) {
    std::fprintf(stderr,
                 "snake3 set-baud: --to %u: the nearest AX-12 rate is %u bps (register %u, %+.1f "
                 "%%), beyond the 3 %% a UART tolerates\n",
                 target, reg.actual_bps, reg.value, reg.error * 100);
    return kExitUsage;
  }
  if (!f.sim && !hal::LinuxSerialPort::supported_baud(target)) {
    std::fprintf(stderr, "snake3 set-baud: --to %u: no serial port can be set to it\n", target);
    return kExitUsage;
  }
  auto cfg = load_config_from_flags(f);
  if (!cfg) return kExitUsage;
  int code = kExitUsage;
  auto conn = Connection::open_from_flags("set-baud", f, *cfg, code);
  if (!conn) return code;
  auto bus = conn->make_bus(*cfg);
  const std::uint32_t old_baud = conn->baud();
  std::vector<std::uint8_t> ids;
  for (const auto& s : cfg->servos) ids.push_back(static_cast<std::uint8_t>(s.id));
  std::vector<int> missing;
  for (auto id : ids) {
    if (!bus->ping(id)) missing.push_back(id);
  }
  if (!missing.empty()) {
    spdlog::error("servo{} {} not answering at {} bps: nothing changed",
                  missing.size() > 1 ? "s" : "", fmt::join(missing, ", "), old_baud);
    return kExitStartup;
  }
  const std::array<std::uint8_t, 1> zero{0};
  const std::array<std::uint8_t, 1> value{reg.value};
  for (auto id : ids) {
    if (auto w = bus->write(id, dxl::kTorqueEnable.address, zero); !w) {
      spdlog::error("servo {}: torque off: {}", id, dxl::to_string(w.error()));
      return kExitFault;
    }
    if (auto w = bus->write(id, dxl::kBaudRate.address, value); !w) {
      spdlog::error("servo {}: writing Baud Rate {}: {}", id, reg.value, dxl::to_string(w.error()));
      return kExitFault;
    }
  }
  if (auto st = conn->port().set_baud(target); !st) {
    spdlog::error("port: cannot set {} bps: {}", target, hal::to_string(st.error()));
    return kExitFault;
  }
  std::vector<int> lost;
  for (auto id : ids) {
    if (!bus->ping(id)) lost.push_back(id);
  }
  if (!lost.empty()) {
    spdlog::error("servo{} {} not answering at {} bps after the change", lost.size() > 1 ? "s" : "",
                  fmt::join(lost, ", "), target);
    if (conn->port().set_baud(old_baud)) {
      std::vector<int> still_old;
      for (int id : lost) {
        if (bus->ping(static_cast<std::uint8_t>(id))) still_old.push_back(id);
      }
      if (!still_old.empty()) {
        spdlog::error("still at {} bps: servo {}", old_baud, fmt::join(still_old, ", "));
      }
    }
    return kExitFault;
  }
  std::printf(
      "%zu servos and the port now at %u bps (AX register %u, servo rate %u bps, %+.1f %%); "
      "set bus.baud: %u in the configuration\n",
      ids.size(), target, reg.value, reg.actual_bps, reg.error * 100, target);
  return kExitOk;
}

}  // namespace

Action add_set_baud(CLI::App& parent) {
  auto& cmd = add_subcommand(parent, "set-baud", "move every servo and the port to a new baud rate",
                             "--to BPS --config FILE (--sim | --port PATH [--baud CURRENT_BPS])",
                             "Afterwards set bus.baud in the configuration to the new rate.");
  auto f = std::make_shared<SetBaudFlags>();
  add_connection_flags(cmd, f->conn);
  cmd.add_option("--to", f->to, "the new rate (1000000, 500000, 115200, 57600, ...)")
      ->type_name("BPS")
      ->required()
      ->check(CLI::Range(1U, 2'000'000U).description(""));
  return [f] { return run_set_baud(*f); };
}

}  // namespace snake3::app
