// snake3 set-baud: move every configured servo and the port to a new AX baud value, safely.
//   1. every servo answers at the current rate (else nothing is changed: exit 5);
//   2. the new rate is one the AX-12 makes within 3 % (2 Mbps / (register + 1)) and the port
//      can set;
//   3. each servo's Baud Rate register (4) is written (torque off first: EEPROM); its reply, if
//      its status return level gives one, still comes at the old rate;
//   4. the port switches; every servo is pinged at the new rate (repeated PINGs: a lost reply is
//      not a missing servo). One still at the old rate is written again; any left behind is
//      reported with the rate it answers at (exit 3), and `set-baud --recover` brings every
//      servo found at --to, the port's rate or any documented AX rate to --to, so the chain is
//      never left split without a way back.
// Rates above 1 Mbps are refused before anything is sent (exit 2).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "maintenance/maintenance.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"
#include "snake3/hal/tty_port.hpp"

namespace snake3::app {
namespace {

// The fastest rate the AX-12 documents (register 1): 2 Mbps (register 0) is out of its spec.
constexpr std::uint32_t kAx12MaxBps = dxl::kAxStandardBauds[0];

struct SetBaudFlags {
  ConnectionFlags conn;
  std::uint32_t to = 0;
  bool recover = false;
};

void print(const Outcome& o) {
  for (const auto& line : o.lines) {
    if (o.exit_code == kExitOk) {
      std::printf("%s\n", line.c_str());
    } else {
      spdlog::error("{}", line);
    }
  }
}

int run_set_baud(const SetBaudFlags& flags) {
  const auto& f = flags.conn;
  const std::uint32_t target = flags.to;
  const auto reg = dxl::bps_to_baud_register(target);
  if (std::fabs(reg.error) >= 0.03) {
    std::fprintf(stderr,
                 "snake3 set-baud: --to %u: the nearest AX-12 rate is %u bps (register %u, %+.1f "
                 "%%), beyond the 3 %% a UART tolerates\n",
                 target, reg.actual_bps, reg.value, reg.error * 100);
    return kExitUsage;
  }
  if (!f.sim && !hal::TtyPort::supported_baud(target)) {
    std::fprintf(stderr, "snake3 set-baud: --to %u: no serial port can be set to it\n", target);
    return kExitUsage;
  }
  auto cfg = load_config_from_flags(f);
  if (!cfg) return kExitUsage;
  int code = kExitUsage;
  auto conn = Connection::open_from_flags("set-baud", f, *cfg, code);
  if (!conn) return code;
  auto bus = conn->make_bus(*cfg);
  std::vector<std::uint8_t> ids;
  for (const auto& s : cfg->servos) ids.push_back(static_cast<std::uint8_t>(s.id));
  if (flags.recover) {
    // The target and the port's rate first (either may be no documented rate: the board
    // profile's 285 714), then every documented one.
    std::vector<std::uint32_t> rates;
    auto add = [&](std::uint32_t bps) {
      if (std::find(rates.begin(), rates.end(), bps) != rates.end()) return;
      if (f.sim || hal::TtyPort::supported_baud(bps)) rates.push_back(bps);
    };
    add(target);
    add(conn->baud());
    for (const auto bps : dxl::kAxStandardBauds) add(bps);
    const Outcome o = recover_chain_baud(*bus, conn->port(), ids, rates, target, reg.value);
    print(o);
    if (o.exit_code == kExitOk) {
      std::printf("%zu servos and the port now at %u bps; set bus.baud: %u in the configuration\n",
                  ids.size(), target, target);
    }
    return o.exit_code;
  }
  const Outcome o = set_chain_baud(*bus, conn->port(), ids, conn->baud(), target, reg.value);
  print(o);
  if (o.exit_code != kExitOk) return o.exit_code;
  std::printf(
      "%zu servos and the port now at %u bps (AX register %u, servo rate %u bps, %+.1f %%); "
      "set bus.baud: %u in the configuration\n",
      ids.size(), target, reg.value, reg.actual_bps, reg.error * 100, target);
  return kExitOk;
}

}  // namespace

Action add_set_baud(CLI::App& parent) {
  auto& cmd = add_subcommand(
      parent, "set-baud", "move every servo and the port to a new baud rate",
      "--to BPS [--recover] --config FILE (--sim | --port PATH [--baud CURRENT_BPS])",
      "Afterwards set bus.baud in the configuration to the new rate. If a change was interrupted\n"
      "(servos split across two rates), --recover looks for every configured servo at --to, at\n"
      "the port's rate and at every documented AX rate, and brings each one it finds to --to.");
  auto f = std::make_shared<SetBaudFlags>();
  add_connection_flags(cmd, f->conn);
  cmd.add_option("--to", f->to, "the new rate (1000000, 500000, 115200, 57600, ...)")
      ->type_name("BPS")
      ->required()
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            std::uint32_t v = 0;
            if (!CLI::detail::lexical_cast(s, v) || v == 0)
              return "'" + s + "' is not a rate in bps";
            if (v > kAx12MaxBps) {
              return fmt::format("{} bps: the AX-12 runs at most {} bps", s, kAx12MaxBps);
            }
            return {};
          },
          "", "ax12_rate"));
  cmd.add_flag("--recover", f->recover,
               "find the configured servos at --to, the port's rate and every AX rate, and bring "
               "them all to --to");
  return [f] { return run_set_baud(*f); };
}

}  // namespace snake3::app
