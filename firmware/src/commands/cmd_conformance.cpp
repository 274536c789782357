// snake3 conformance: does this chain behave as Protocol 1.0 and the AX-12 manual say? Runs the
// conformance suite (conformance/, the same code as the conformance and hil tests) against the
// servos that answer and prints one line per check on stdout: PASS/FAIL/SKIP, the check's name,
// and on FAIL what was sent and what came back (hex) with the figures (timing in us).
// --json FILE writes the same report as JSON. Exit 0 every check passed (or was skipped), 3 one
// failed, 5 no servo answered (or the port cannot be opened), 2 usage errors.
//
// Safe by default (docs/conformance.md): PING, READ, RAM writes restored, packets a servo must
// refuse; no torque written, nothing moves. --destructive adds EEPROM writes (an ID, a baud, the
// angle limits) and a RESET, each restored and read back, or the line says what is left changed.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <vector>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "snake3/conformance/checks.hpp"
#include "snake3/conformance/report.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::app {
namespace {

struct ConformanceFlags {
  ConnectionFlags conn;
  std::string ids;
  int id = -1;
  bool echo = false;
  bool destructive = false;
  std::string json;
};

int run_conformance(ConformanceFlags f) {
  if (!f.ids.empty() && f.id >= 0) {
    std::fprintf(stderr, "snake3 conformance: give --ids or --id, not both\n");
    return kExitUsage;
  }
  std::vector<int> ids;
  if (f.id >= 0) {
    ids = {f.id};
  } else {
    ids = parse_id_list(f.ids.empty() ? "1-253" : f.ids, 0, dxl::kMaxId).value_or(ids);
  }
  auto cfg = load_config_from_flags(f.conn, /*config_optional=*/true);
  if (!cfg) return kExitUsage;
  // --sim without a chain description or a configuration: the Snake-3's eight servos.
  if (f.conn.sim && f.conn.sim_chain.empty() && cfg->servos.empty()) {
    for (int i = 1; i <= 8; ++i) cfg->servos.push_back({i, 0, 1});
  }
  if (f.echo) cfg->bus.echo = true;
  // The report's file is opened first: a path that cannot be written is a usage error before
  // anything is sent.
  std::ofstream json;
  if (!f.json.empty()) {
    json.open(f.json, std::ios::trunc);
    if (!json) {
      std::fprintf(stderr, "snake3 conformance: --json %s: cannot write there\n", f.json.c_str());
      return kExitUsage;
    }
  }
  int code = kExitUsage;
  auto conn = Connection::open_from_flags("conformance", f.conn, *cfg, code);
  if (!conn) return code;

  conformance::Options o;
  for (int id : ids) o.ids.push_back(static_cast<std::uint8_t>(id));
  // In-process: the chain says whether the master hears itself (--echo, or the --sim-chain
  // file's echo); on a port: --echo or the configuration's bus.echo.
  o.echo = conn->virtual_bus() != nullptr ? conn->virtual_bus()->chain().echo() : cfg->bus.echo;
  o.destructive = f.destructive;
  o.link_latency = conn->port().info().extra_latency;
  o.on_result = [](const conformance::CheckResult& r) {
    std::printf("%s\n", conformance::format_line(r).c_str());
    std::fflush(stdout);
  };
  const auto report = conformance::run_checks(conn->port(), conn->clock(), o);

  if (!f.json.empty()) {
    json << conformance::to_json(report, conn->path());
    json.flush();
    if (!json) {
      spdlog::error("--json {}: cannot write the report", f.json);
      return kExitUsage;
    }
  }
  if (!report.port_error.empty()) {
    spdlog::error("{} failed during the run: {}", conn->path(), report.port_error);
    return kExitFault;
  }
  if (report.found.empty()) {
    spdlog::error("no servo answered on {} ({} IDs at {} bps)", conn->path(), o.ids.size(),
                  report.baud);
    return kExitStartup;
  }
  const auto failed = report.count(conformance::Outcome::kFail);
  spdlog::info("{} servo(s) on {}: {} checks passed, {} failed, {} skipped", report.found.size(),
               conn->path(), report.count(conformance::Outcome::kPass), failed,
               report.count(conformance::Outcome::kSkip));
  return failed > 0 ? kExitFault : kExitOk;
}

}  // namespace

Action add_conformance(CLI::App& parent) {
  auto& cmd = add_subcommand(
      parent, "conformance", "check a chain against Protocol 1.0 and the AX-12 manual",
      "(--port PATH [--baud BPS] | --sim [--sim-chain F]) [--ids 1-8 | --id N] [--echo] "
      "[--json FILE] [--destructive]",
      "One line per check: PASS/FAIL/SKIP, its name, and on FAIL the bytes sent and received\n"
      "(hex) and the figures (us). Safe by default: reads, pings, RAM writes restored, no\n"
      "torque; --destructive also changes an ID, a baud and the angle limits in EEPROM and\n"
      "RESETs each servo, and restores them.\n"
      "Exit 0 all passed, 3 a check failed, 5 no servo answered, 2 usage error.");
  auto f = std::make_shared<ConformanceFlags>();
  add_connection_flags(cmd, f->conn);
  auto* ids = cmd.add_option("--ids", f->ids, "IDs to look for, e.g. 1-8 (default 1-253)")
                  ->type_name("LIST")
                  ->check(id_list(0, dxl::kMaxId));
  cmd.add_option("--id", f->id, "the one ID to check")
      ->type_name("N")
      ->check(CLI::Range(0, static_cast<int>(dxl::kMaxId)).description(""))
      ->excludes(ids);
  cmd.add_flag("--echo", f->echo, "the adapter hears its own bytes (TX tied to RX)");
  cmd.add_option("--json", f->json, "also write the report as JSON to FILE")->type_name("FILE");
  cmd.add_flag("--destructive", f->destructive,
               "also EEPROM writes (ID, baud, angle limits) and RESET, each restored and read "
               "back");
  return [f] { return run_conformance(*f); };
}

}  // namespace snake3::app
