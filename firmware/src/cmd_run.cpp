// snake3 run: the gait on the robot (issue 5). Start-up, the fixed-rate loop, faults, summary.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "cli.hpp"
#include "command.hpp"
#include "connection.hpp"
#include "exit_codes.hpp"
#include "physics_run.hpp"
#include "run_summary.hpp"
#include "runtime.hpp"

namespace snake3::app {
namespace {

// --sim with a gait that runs until stopped: nobody can press Ctrl-C in a script, so the run
// is bounded (the README's main command must finish in well under a minute of wall time).
constexpr double kDefaultSimDurationS = 20.0;

const char* kSynopsis =
    "--config FILE [--set key=value ...] (--sim | --port PATH [--baud BPS]) [--duration S] "
    "[--rate HZ] [--telemetry FILE.csv] [--on-fault hold|relax] [--no-plan-check]";

std::vector<FlagSpec> run_flags() {
  auto v = connection_flags();
  v.push_back({"duration", true, false, "S  run length in s of gait (default: gait.duration)"});
  v.push_back({"rate", true, false, "HZ  loop rate (default: loop.rate_hz, 100)"});
  v.push_back({"telemetry", true, false, "FILE.csv  one row per tick"});
  v.push_back({"on-fault", true, false, "hold|relax  fault policy (default: loop.on_fault)"});
  v.push_back({"no-rt", false, false, "do not ask for SCHED_FIFO / mlockall"});
  v.push_back({"no-plan-check", false, false,
               "run a gait the planner refuses for torque, speed or stability (the servos' "
               "limits and the fault rules still apply; a joint-range refusal stands)"});
  return v;
}

int run_run(Args args) {
  const auto specs = run_flags();
  auto parsed = parse_flags(args, specs);
  if (parsed.help) {
    std::printf("%s", usage_text("run", kSynopsis, specs).c_str());
    std::printf(
        "\nBrings the chain up safely (ping all, EEPROM only where it differs, plan, torque on, "
        "slow approach),\nruns the gait at a fixed rate, stops on any servo or bus fault (exit "
        "3). SIGINT/SIGTERM bring the\ngait to rest within 1 s, then hold or relax (exit 0).\n");
    return kExitOk;
  }
  if (!parsed.error.empty()) {
    std::fprintf(stderr, "snake3 run: %s\n", parsed.error.c_str());
    return kExitUsage;
  }
  const auto& f = parsed.flags;
  // --rate and --on-fault are configuration keys: pass them as overrides so the configuration's
  // own validation (and its messages naming the key) apply.
  auto flags = f;
  if (auto r = f.get("rate")) flags.add("set", "loop.rate_hz=" + *r);
  if (auto p = f.get("on-fault")) {
    if (*p != "hold" && *p != "relax") {
      std::fprintf(stderr, "snake3 run: --on-fault: '%s' is not hold or relax\n", p->c_str());
      return kExitUsage;
    }
    flags.add("set", "loop.on_fault=" + *p);
  }
  auto cfg = load_config_from_flags(flags);
  if (!cfg) return kExitUsage;

  RunOptions opt;
  if (auto d = f.get("duration")) {
    const auto v = parse_double(*d);
    if (!v || *v <= 0) {
      std::fprintf(stderr, "snake3 run: --duration: '%s' is not a positive number of s\n",
                   d->c_str());
      return kExitUsage;
    }
    opt.duration_s = *v;
  }
  std::string error;
  int code = kExitUsage;
  auto conn = Connection::from_flags(flags, *cfg, error, code);
  if (!conn) {
    std::fprintf(stderr, "snake3 run: %s\n", error.c_str());
    return code;
  }
  // A device is opened here, before the runtime sizes its reply deadlines on it.
  if (!conn->simulated() && !conn->open_or_report("run", code)) return code;
  const bool forever =
      cfg->gait.profile == config::Profile::kContinuous && cfg->gait.duration_s == 0.0;
  if (conn->simulated() && opt.duration_s < 0 && forever) {
    opt.duration_s = kDefaultSimDurationS;
    spdlog::info("--sim with gait.duration 0 (until stopped): running {:.0f} s (--duration S)",
                 opt.duration_s);
  }
  opt.port_path = conn->path();
  opt.baud = conn->baud();
  opt.telemetry_path = f.get("telemetry").value_or("");
  opt.lossless_telemetry = conn->simulated() && !f.has("realtime");
  opt.telemetry_extra = physics_telemetry(*conn);  // com_x_m,com_z_m on sim.backend: physics
  opt.plan_check = !f.has("no-plan-check");
  // Simulated time runs as fast as the CPU: real-time priority would only starve the host.
  opt.realtime_priority = !f.has("no-rt") && !(conn->simulated() && !f.has("realtime"));

  Robot robot(conn->port(), conn->clock(), conn->pin(), *cfg, opt);
  const int rc = robot.run();
  if (robot.summary().ticks > 0 || rc == kExitFault) {
    const std::string title =
        fmt::format("snake3 run: {} on {}", cfg->robot.name,
                    conn->simulated() ? std::string("the in-process virtual bus") : conn->path());
    std::fputs(format_summary(robot.summary(), robot.joints(), title).c_str(), stdout);
    std::fputs(physics_summary(*conn).c_str(), stdout);
    std::fflush(stdout);
  } else if (rc == kExitOk && !robot.summary().outcome.empty()) {
    std::printf("snake3 run: %s\n", robot.summary().outcome.c_str());  // a stop during start-up
  }
  return rc;
}

}  // namespace
}  // namespace snake3::app

SNAKE3_COMMAND(run, "run the gait on the robot (or --sim)", snake3::app::run_run)
