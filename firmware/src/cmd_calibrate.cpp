// snake3 calibrate: relax every servo, let the user lay the robot straight, and take each
// joint's present position as its offset (offset = position - 512, in position units; the
// direction is kept). Prints the `servos:` block as YAML; --write puts the offsets into the
// configuration file itself (flow-style entries `- {id: N, offset: X, direction: D}` only, the
// shipped format; anything else is left alone and reported).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <regex>
#include <sstream>

#include "cli.hpp"
#include "command.hpp"
#include "connection.hpp"
#include "exit_codes.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::app {
namespace {

// Replaces the offset of each flow-style servo entry in `text`; false if an ID is not found.
bool rewrite_offsets(std::string& text, const std::vector<config::ServoConfig>& servos,
                     std::string& missing) {
  for (const auto& s : servos) {
    const std::regex entry("(\\{\\s*id:\\s*" + std::to_string(s.id) +
                           "\\s*,\\s*offset:\\s*)(-?\\d+)");
    if (!std::regex_search(text, entry)) {
      missing = std::to_string(s.id);
      return false;
    }
    text = std::regex_replace(text, entry, "${1}" + std::to_string(s.offset),
                              std::regex_constants::format_first_only);
  }
  return true;
}

struct CalibrateFlags {
  ConnectionFlags conn;
  bool yes = false;
  bool write = false;
};

int run_calibrate(const CalibrateFlags& flags) {
  const auto& f = flags.conn;
  auto cfg = load_config_from_flags(f);
  if (!cfg) return kExitUsage;
  int code = kExitUsage;
  auto conn = Connection::open_from_flags("calibrate", f, *cfg, code);
  if (!conn) return code;
  auto bus = conn->make_bus(*cfg);
  const std::array<std::uint8_t, 1> zero{0};
  for (int i = 0; i < 2; ++i) (void)bus->write(dxl::kBroadcastId, dxl::kTorqueEnable.address, zero);
  spdlog::info("all servos relaxed");
  if (!flags.yes) {
    std::fprintf(stderr, "Lay the robot straight on a flat floor, then press Enter... ");
    std::string line;
    std::getline(std::cin, line);
  }
  auto servos = cfg->servos;
  const double half_units =
      cfg->limits.joint_range_deg / 2.0 * 3.14159265358979323846 / 180.0 * dxl::kUnitsPerRad;
  int rc = kExitOk;
  for (auto& s : servos) {
    std::array<std::uint8_t, 2> b{};
    auto r = bus->read(static_cast<std::uint8_t>(s.id), dxl::kPresentPosition.address, b);
    if (!r) {
      spdlog::error("servo {}: reading present position: {}", s.id, dxl::to_string(r.error()));
      return kExitStartup;
    }
    const int pos = dxl::get_u16(b[0], b[1]);
    s.offset = pos - dxl::kCenterPosition;
    // The joint's whole range must stay inside the servo's 0..1023.
    if (pos - half_units < 0 || pos + half_units > 1023) {
      spdlog::warn(
          "servo {}: straight at {} leaves less than +-{:.0f} units of travel: re-mount "
          "the horn",
          s.id, pos, half_units);
      rc = kExitUsage;
    }
  }
  std::string yaml = "servos:\n";
  for (const auto& s : servos) {
    yaml += fmt::format("  - {{id: {}, offset: {}, direction: {}}}\n", s.id, s.offset, s.direction);
  }
  std::fputs(yaml.c_str(), stdout);
  if (flags.write) {
    const auto& path = f.config;
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    std::string missing;
    if (!rewrite_offsets(text, servos, missing)) {
      spdlog::error("{}: no `- {{id: {}, offset: ...}}` entry to rewrite: paste the block above",
                    path, missing);
      return kExitUsage;
    }
    std::ofstream out(path, std::ios::trunc);
    out << text;
    if (!out) {
      spdlog::error("{}: cannot write", path);
      return kExitUsage;
    }
    spdlog::info("offsets written to {}", path);
  }
  return rc;
}

}  // namespace

Action add_calibrate(CLI::App& parent) {
  auto& cmd = add_subcommand(
      parent, "calibrate", "take the straight pose as each joint's offset",
      "--config FILE (--sim | --port PATH) [--yes] [--write]",
      "Relaxes all servos; lay the robot straight on a flat floor and press Enter. The present\n"
      "positions become each joint's offset (printed as YAML, or written with --write).");
  auto f = std::make_shared<CalibrateFlags>();
  add_connection_flags(cmd, f->conn);
  cmd.add_flag("--yes", f->yes, "do not wait for Enter (the robot is already straight)");
  cmd.add_flag("--write", f->write, "write the offsets into the --config file");
  return [f] { return run_calibrate(*f); };
}

}  // namespace snake3::app
