// snake3 set-id: give one servo a new ID, safely: the old ID must answer, the new one must be
// free, torque goes off first (EEPROM), and the servo must answer at the new ID afterwards.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "cli.hpp"
#include "command.hpp"
#include "connection.hpp"
#include "exit_codes.hpp"
#include "snake3/dxl/control_table.hpp"

namespace snake3::app {
namespace {

int run_set_id(Args args) {
  auto specs = connection_flags();
  specs.push_back({"from", true, false, "ID  the servo's current ID (0..253)"});
  specs.push_back({"to", true, false, "ID  its new ID (0..253, not in use)"});
  auto parsed = parse_flags(args, specs);
  if (parsed.help) {
    std::printf("%s", usage_text("set-id",
                                 "--from ID --to ID (--sim | --port PATH [--baud BPS]) "
                                 "[--config FILE]",
                                 specs)
                          .c_str());
    return kExitOk;
  }
  if (!parsed.error.empty()) {
    std::fprintf(stderr, "snake3 set-id: %s\n", parsed.error.c_str());
    return kExitUsage;
  }
  const auto& f = parsed.flags;
  auto id_flag = [&](const char* name) -> std::optional<std::uint8_t> {
    const auto v = f.get(name);
    const auto n = v ? parse_int(*v) : std::nullopt;
    if (!n || *n < 0 || *n > dxl::kMaxId) return std::nullopt;
    return static_cast<std::uint8_t>(*n);
  };
  const auto from = id_flag("from");
  const auto to = id_flag("to");
  if (!from || !to) {
    std::fprintf(stderr, "snake3 set-id: --from and --to need IDs in 0..253\n");
    return kExitUsage;
  }
  if (*from == *to) {
    std::fprintf(stderr, "snake3 set-id: --from and --to are the same ID\n");
    return kExitUsage;
  }
  auto cfg = load_config_from_flags(f, /*config_optional=*/true);
  if (!cfg) return kExitUsage;
  if (f.has("sim") && cfg->servos.empty()) {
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
}  // namespace snake3::app

SNAKE3_COMMAND_NAMED(set_id, "set-id", "give one servo a new ID", snake3::app::run_set_id)
