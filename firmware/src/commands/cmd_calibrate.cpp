// snake3 calibrate: relax every servo, let the user lay the robot straight, and take each
// joint's present position as its offset (offset = position - 512, in position units; the
// direction is kept). Prints the `servos:` block as YAML; --write puts the offsets into the
// configuration file itself: a line edit that keeps every comment (with_servo_offsets), written
// to a temporary file, re-loaded and checked, then renamed into place. A symbolic link is
// written through to its target (the temporary file beside the target), and the log says which
// file changed. Without --yes the pose is confirmed with Enter on a terminal: end of input is a
// refusal, and --write with a standard input that is not a terminal is refused before the bus
// is touched (exit 2, nothing written).
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "maintenance/maintenance.hpp"
#include "snake3/core/input_file.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::app {
namespace {

// Writes `text` to a temporary file beside `path` (same mode), loads it with the configuration
// loader and checks the offsets, then renames it over `path`: the file is either the old one or
// a valid new one, never half written. Returns an empty string or the error.
std::string replace_config(const std::string& path, const std::string& text,
                           const std::vector<config::ServoConfig>& servos) {
  std::string tmp = path + ".XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) return fmt::format("{}: cannot create a temporary file beside it", path);
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) (void)::fchmod(fd, st.st_mode & 07777);
  bool ok = true;
  for (std::size_t done = 0; ok && done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  ok = ok && ::fsync(fd) == 0;
  ok = ::close(fd) == 0 && ok;
  if (!ok) {
    ::unlink(tmp.c_str());
    return fmt::format("{}: cannot write", tmp);
  }
  auto loaded = config::load_config(tmp, {});
  std::string error;
  if (!loaded) {
    error = "the edited configuration does not load: " + loaded.error().describe();
  } else {
    for (const auto& s : servos) {
      const auto it = std::find_if(loaded->servos.begin(), loaded->servos.end(),
                                   [&](const config::ServoConfig& c) { return c.id == s.id; });
      if (it == loaded->servos.end() || it->offset != s.offset) {
        error = fmt::format("the edited configuration does not give servo {} offset {}", s.id,
                            s.offset);
        break;
      }
    }
  }
  if (error.empty() && ::rename(tmp.c_str(), path.c_str()) != 0) {
    error = fmt::format("{}: cannot rename {} into place", path, tmp);
  }
  if (!error.empty()) ::unlink(tmp.c_str());
  return error;
}

struct CalibrateFlags {
  ConnectionFlags conn;
  bool yes = false;
  bool write = false;
};

int run_calibrate(const CalibrateFlags& flags) {
  const auto& f = flags.conn;
  // The straight pose is the user's word: a script's standard input (a pipe, /dev/null, a file)
  // cannot give it. Refused before the servos are touched.
  if (flags.write && !flags.yes && ::isatty(STDIN_FILENO) == 0) {
    std::fprintf(stderr,
                 "snake3 calibrate: --write without --yes needs a terminal to confirm the straight "
                 "pose (standard input is not one): nothing written; give --yes once the robot "
                 "lies straight\n");
    return kExitUsage;
  }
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
    if (!std::getline(std::cin, line)) {
      // End of input is not Enter: the pose was never confirmed.
      std::fprintf(stderr,
                   "\nsnake3 calibrate: standard input ended before Enter: the pose was not "
                   "confirmed, nothing %s (the servos are relaxed)\n",
                   flags.write ? "written" : "printed");
      return kExitUsage;
    }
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
    // A symbolic link is written through: the file that changes is its target (the temporary
    // file beside the target, renamed over it), and the link stays a link.
    char* real = ::realpath(f.config.c_str(), nullptr);
    if (real == nullptr) {
      spdlog::error("{}: cannot resolve: {} (unchanged)", f.config, std::strerror(errno));
      return kExitUsage;
    }
    const std::string path = real;
    std::free(real);
    auto original = read_input_file(path);
    if (!original) {
      spdlog::error("{}: {} (unchanged)", path, original.error());
      return kExitUsage;
    }
    std::vector<ServoOffset> offsets;
    for (const auto& s : servos) offsets.push_back({s.id, s.offset});
    auto text = with_servo_offsets(*original, offsets);
    if (!text) {
      spdlog::error("{}: {}: paste the block above instead", path, text.error());
      return kExitUsage;
    }
    if (const auto err = replace_config(path, *text, servos); !err.empty()) {
      spdlog::error("{} ({} unchanged)", err, path);
      return kExitUsage;
    }
    if (path != f.config) {
      spdlog::info("offsets written to {} (the target of {}; re-loaded and checked)", path,
                   f.config);
    } else {
      spdlog::info("offsets written to {} (re-loaded and checked)", path);
    }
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
  cmd.add_flag("--yes", f->yes,
               "do not wait for Enter (the robot is already straight; needed with --write when "
               "standard input is not a terminal)");
  cmd.add_flag("--write", f->write, "write the offsets into the --config file");
  return [f] { return run_calibrate(*f); };
}

}  // namespace snake3::app
