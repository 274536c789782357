// snake3 scan: ping a range of IDs on a port and list the servos that answer, one line each on
// stdout: `id N model M firmware F` (with --all-bauds also ` baud B`). Exit 0 whenever the scan
// ran, whatever it found; 2 on bad flags; 5 when the port cannot be opened; 3 when the port
// fails mid-scan (unplugged).
//
// An absent ID costs one PING's wire time + the factory return delay (500 us: an unknown servo
// may still have it) + the reply's wire time + the bus margins, about 1.1 ms at 1 Mbps, so
// all 253 IDs take about a quarter of a second. The scan does not retry each PING (absence is the
// normal case here) but makes a second pass over the IDs that did not answer, so one lost reply
// never hides a servo; a reply arriving late, in a later ID's window, still counts.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/tty_port.hpp"

namespace snake3::app {
namespace {

struct ScanFlags {
  std::string port;
  std::uint32_t baud = 1'000'000;
  std::string ids = "1-253";
  bool all_bauds = false;
  bool echo = false;
  int margin_us = -1;  // < 0: the bus default
};

int run_scan(const ScanFlags& f) {
  if (!hal::TtyPort::supported_baud(f.baud)) {
    std::fprintf(stderr, "snake3 scan: --baud %u: not a rate termios can set\n", f.baud);
    return kExitUsage;
  }
  std::vector<std::uint8_t> ids;
  const auto list = parse_id_list(f.ids, 0, dxl::kMaxId).value_or(std::vector<int>{});
  for (int id : list) ids.push_back(static_cast<std::uint8_t>(id));
  const std::string& path = f.port;
  const std::uint32_t baud = f.baud;
  dxl::BusOptions options;
  options.echo = f.echo;
  if (f.margin_us >= 0) options.reply_margin = std::chrono::microseconds{f.margin_us};

  hal::TtyPort port;
  hal::LinuxClock clock;
  hal::NoDirectionPin pin;
  if (auto s = port.open(path, baud); !s) {
    std::fprintf(stderr, "snake3 scan: %s\n",
                 describe_open_failure(port, path, baud, s.error()).c_str());
    return kExitStartup;
  }
  log_port(path, baud, port.info());
  options.os_latency += port.info().extra_latency;  // a USB adapter's latency timer
  dxl::Bus bus(port, clock, pin, options);
  const bool all_bauds = f.all_bauds;
  const hal::Nanos t0 = clock.now();
  auto hits = all_bauds ? bus.scan_all_bauds(ids) : bus.scan(ids);
  // A second pass over the IDs that did not answer: one lost reply never hides a servo.
  std::vector<std::uint8_t> silent;
  for (auto id : ids) {
    if (std::none_of(hits.begin(), hits.end(), [&](const auto& h) { return h.id == id; })) {
      silent.push_back(id);
    }
  }
  if (!silent.empty() && bus.stats().port_errors == 0) {
    const auto again = all_bauds ? bus.scan_all_bauds(silent) : bus.scan(silent);
    hits.insert(hits.end(), again.begin(), again.end());
    std::sort(hits.begin(), hits.end(), [](const auto& a, const auto& b) {
      return a.baud != b.baud ? a.baud > b.baud : a.id < b.id;
    });
  }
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
    spdlog::info("no servo answered on {} ({} IDs at {}, {:.3f} s)", path, ids.size(), where,
                 elapsed_s);
  } else {
    spdlog::info("{} servo(s) on {} ({} IDs at {}, {:.3f} s)", hits.size(), path, ids.size(), where,
                 elapsed_s);
  }
  spdlog::debug("bus: {} packets sent, {} received, {} timeouts, {} checksum errors, {} bytes in",
                st.packets_sent, st.packets_received, st.timeouts, st.checksum_errors,
                st.bytes_received);
  if (st.port_errors > 0) {
    spdlog::error("{} failed during the scan: {}", path, hal::to_string(bus.last_port_error()));
    return kExitFault;
  }
  return kExitOk;
}

}  // namespace

Action add_scan(CLI::App& parent) {
  auto& cmd = add_subcommand(parent, "scan", "ping servo IDs on a port and list what answers",
                             "--port PATH [--baud BPS] [--ids 1-253] [--all-bauds]");
  auto f = std::make_shared<ScanFlags>();
  cmd.add_option("--port", f->port, "serial device (e.g. /dev/ttySAC1, a dxl-sim pty)")
      ->type_name("PATH")
      ->required();
  cmd.add_option("--baud", f->baud, "bits per second (default 1000000)")
      ->type_name("BPS")
      ->check(CLI::Range(1U, 4'000'000U).description(""));
  cmd.add_option("--ids", f->ids, "IDs to ping, e.g. 1-8 or 1,3,10-20 (default 1-253)")
      ->type_name("LIST")
      ->check(id_list(0, dxl::kMaxId));
  cmd.add_flag("--all-bauds", f->all_bauds, "scan at every AX-12 rate the port can set");
  cmd.add_flag("--echo", f->echo, "the adapter hears its own bytes (TX tied to RX)");
  cmd.add_option("--margin-us", f->margin_us, "reply margin on top of wire time (default 200)")
      ->type_name("US")
      ->check(CLI::Range(0, 1'000'000).description(""));
  return [f] { return run_scan(*f); };
}

}  // namespace snake3::app
