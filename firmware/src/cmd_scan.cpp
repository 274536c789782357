// snake3 scan: ping a range of IDs on a port and list the servos that answer, one line each on
// stdout: `id N model M firmware F` (with --all-bauds also ` baud B`). Exit 0 whenever the scan
// ran, whatever it found; 2 on bad flags; 5 when the port cannot be opened; 3 when the port
// fails mid-scan (unplugged).
//
// An absent ID costs one PING's wire time + the factory return delay (500 us: an unknown servo
// may still have it) + the reply's wire time + the bus margins, about 1.1 ms at 1 Mbps, so
// all 253 IDs take about a quarter of a second. No PING is retried (absence is the normal case
// here), but a reply arriving late, in a later ID's window, still counts.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <vector>

#include "cli.hpp"
#include "command.hpp"
#include "connection.hpp"
#include "exit_codes.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/tty_port.hpp"

namespace snake3::app {
namespace {

const std::vector<FlagSpec>& scan_flags() {
  static const std::vector<FlagSpec> specs{
      {"port", true, false, "PATH  serial device (e.g. /dev/ttySAC1, a dxl-sim pty)"},
      {"baud", true, false, "BPS  bits per second (default 1000000)"},
      {"ids", true, false, "LIST  IDs to ping, e.g. 1-8 or 1,3,10-20 (default 1-253)"},
      {"all-bauds", false, false, "  scan at every AX-12 rate the port can set"},
      {"echo", false, false, "  the adapter hears its own bytes (TX tied to RX)"},
      {"margin-us", true, false, "US  reply margin on top of wire time (default 200)"},
  };
  return specs;
}

int run_scan(Args args) {
  const auto& specs = scan_flags();
  auto parsed = parse_flags(args, specs);
  if (parsed.help) {
    std::printf(
        "%s",
        usage_text("scan", "--port PATH [--baud BPS] [--ids 1-253] [--all-bauds]", specs).c_str());
    return kExitOk;
  }
  auto usage_error = [](const std::string& msg) {
    std::fprintf(stderr, "snake3 scan: %s (see snake3 scan --help)\n", msg.c_str());
    return kExitUsage;
  };
  if (!parsed.error.empty()) return usage_error(parsed.error);
  const auto& f = parsed.flags;
  const auto path = f.get("port");
  if (!path || path->empty()) return usage_error("--port PATH is required");

  std::uint32_t baud = 1'000'000;
  if (const auto b = f.get("baud")) {
    const auto v = parse_int(*b);
    if (!v || *v <= 0 || *v > 4'000'000) return usage_error("--baud needs a rate in bps");
    if (!hal::TtyPort::supported_baud(static_cast<std::uint32_t>(*v))) {
      return usage_error(fmt::format("--baud {}: not a rate termios can set", *v));
    }
    baud = static_cast<std::uint32_t>(*v);
  }
  std::vector<std::uint8_t> ids;
  {
    const auto list = parse_id_list(f.get("ids").value_or("1-253"), 0, dxl::kMaxId);
    if (!list) return usage_error("--ids needs IDs or ranges in 0..253, e.g. 1-8,10");
    for (int id : *list) ids.push_back(static_cast<std::uint8_t>(id));
  }
  dxl::BusOptions options;
  options.echo = f.has("echo");
  if (const auto m = f.get("margin-us")) {
    const auto v = parse_int(*m);
    if (!v || *v < 0 || *v > 1'000'000) return usage_error("--margin-us needs microseconds");
    options.reply_margin = std::chrono::microseconds{*v};
  }

  hal::TtyPort port;
  hal::LinuxClock clock;
  hal::NoDirectionPin pin;
  if (auto s = port.open(*path, baud); !s) {
    std::fprintf(stderr, "snake3 scan: %s\n",
                 describe_open_failure(port, *path, baud, s.error()).c_str());
    return kExitStartup;
  }
  log_port(*path, port.info());
  options.os_latency += port.info().extra_latency;  // a USB adapter's latency timer
  dxl::Bus bus(port, clock, pin, options);
  const bool all_bauds = f.has("all-bauds");
  const hal::Nanos t0 = clock.now();
  const auto hits = all_bauds ? bus.scan_all_bauds(ids) : bus.scan(ids);
  const double elapsed_s = std::chrono::duration<double>(clock.now() - t0).count();

  for (const auto& h : hits) {
    if (all_bauds) {
      std::printf("id %u model %u firmware %u baud %u\n", unsigned{h.id}, unsigned{h.model},
                  unsigned{h.firmware}, h.baud);
    } else {
      std::printf("id %u model %u firmware %u\n", unsigned{h.id}, unsigned{h.model},
                  unsigned{h.firmware});
    }
    if (h.error.any()) spdlog::warn("id {} reports: {}", h.id, h.error.to_string());
  }
  std::fflush(stdout);
  const auto& st = bus.stats();
  const std::string where = all_bauds ? "every settable AX rate" : fmt::format("{} bps", baud);
  if (hits.empty()) {
    spdlog::info("no servo answered on {} ({} IDs at {}, {:.3f} s)", *path, ids.size(), where,
                 elapsed_s);
  } else {
    spdlog::info("{} servo(s) on {} ({} IDs at {}, {:.3f} s)", hits.size(), *path, ids.size(),
                 where, elapsed_s);
  }
  spdlog::debug("bus: {} packets sent, {} received, {} timeouts, {} checksum errors, {} bytes in",
                st.packets_sent, st.packets_received, st.timeouts, st.checksum_errors,
                st.bytes_received);
  if (st.port_errors > 0) {
    spdlog::error("{} failed during the scan: {}", *path, hal::to_string(bus.last_port_error()));
    return kExitFault;
  }
  return kExitOk;
}

}  // namespace
}  // namespace snake3::app

SNAKE3_COMMAND(scan, "ping servo IDs on a port and list what answers", snake3::app::run_scan)
