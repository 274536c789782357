// snake3 run: the gait on the robot. Start-up, the fixed-rate loop, faults, summary.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "console/console_run.hpp"
#include "run/physics_run.hpp"
#include "run/run_summary.hpp"
#include "run/runtime.hpp"

namespace snake3::app {
namespace {

// --sim with a gait that runs until stopped: nobody can press Ctrl-C in a script, so the run
// is bounded (the README's main command must finish in well under a minute of wall time).
constexpr double kDefaultSimDurationS = 20.0;

constexpr const char* kSynopsis =
    "--config FILE [--set key=value ...] (--sim | --port PATH [--baud BPS]) [--duration S] "
    "[--rate HZ] [--telemetry FILE.csv] [--on-fault hold|relax] [--no-plan-check] "
    "[--http [ADDR:]PORT [--wait-for-start]]";

struct RunFlags {
  ConnectionFlags conn;
  double duration_s = -1.0;  // < 0: gait.duration
  std::string rate;          // a --set loop.rate_hz=..., so the configuration's checks name it
  std::string telemetry;
  std::string on_fault;  // a --set loop.on_fault=...
  bool no_rt = false;
  bool no_plan_check = false;
  ConsoleFlags console;  // --http, --wait-for-start (console_run.hpp)
};

int run_run(const RunFlags& f) {
  // --rate and --on-fault are configuration keys: pass them as overrides so the configuration's
  // own validation (and its messages naming the key) apply.
  ConnectionFlags flags = f.conn;
  if (!f.rate.empty()) flags.sets.push_back("loop.rate_hz=" + f.rate);
  if (!f.on_fault.empty()) flags.sets.push_back("loop.on_fault=" + f.on_fault);
  auto cfg = load_config_from_flags(flags);
  if (!cfg) return kExitUsage;

  RunOptions opt;
  opt.duration_s = f.duration_s;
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
  opt.telemetry_path = f.telemetry;
  opt.telemetry_inputs = {{"the configuration (--config)", f.conn.config},
                          {"the simulated chain (--sim-chain)", f.conn.sim_chain}};
  opt.lossless_telemetry = conn->simulated() && !f.conn.realtime;
  opt.telemetry_extra = physics_telemetry(*conn);  // com_x_m,com_z_m on sim.backend: physics
  opt.plan_check = !f.no_plan_check;
  // The steady-speed window (physics_run.hpp) over the run's length: what `snake3 tune` measures.
  PhysicsProbe probe(*conn, *cfg, opt.duration_s > 0 ? opt.duration_s : cfg->gait.duration_s);
  // The terrain's features on the physics body: sampled every tick beside the steady window.
  TerrainProbe terrain(*conn, *cfg);
  // The head lifts of `maneuvers:` on the physics body: how high the head was held.
  LiftProbe lifts(*conn, *cfg);
  if (terrain.active() || lifts.active()) {
    auto steady = probe.hook();
    opt.on_tick = [&terrain, &lifts, steady](double t_s) {
      if (steady) steady(t_s);
      terrain.on_tick(t_s);
      lifts.on_tick(t_s);
    };
  } else {
    opt.on_tick = probe.hook();
  }
  // Simulated time runs as fast as the CPU: real-time priority would only starve the host.
  opt.realtime_priority = !f.no_rt && !(conn->simulated() && !f.conn.realtime);

  // The operator console, before the start-up so its URL and token lead the log.
  int console_rc = kExitOk;
  auto console = open_console(*cfg, f.console, opt, console_rc);
  if (console_rc != kExitOk) return console_rc;
  if (console) {
    opt.console = console->link();
    opt.wait_for_start = f.console.wait_for_start;
  }

  Robot robot(conn->port(), conn->clock(), conn->pin(), *cfg, opt);
  int rc = robot.run();
  if (console) console->after_run();
  // With --telemetry - standard output holds the CSV alone: the summary goes to stderr (also
  // when stdout is a pipe whose reader went away).
  std::FILE* const out = f.telemetry == "-" ? stderr : stdout;
  if (robot.summary().ticks > 0 || rc == kExitFault) {
    const std::string title =
        fmt::format("snake3 run: {} on {}", cfg->robot.name,
                    conn->simulated() ? std::string("the in-process virtual bus") : conn->path());
    RunSummary summary = robot.summary();
    if (const auto* paced = conn->wall_pacing()) {
      summary.clock = RunSummary::Clock::kPaced;
      summary.wall_worst_behind_us =
          std::chrono::duration<double, std::micro>(paced->worst_behind).count();
      summary.wall_late_waits = paced->late_waits;
    } else if (conn->simulated()) {
      summary.clock = RunSummary::Clock::kSimulated;
    }
    std::fputs(format_summary(summary, robot.joints(), title).c_str(), out);
    std::fputs(physics_summary(*conn, &probe).c_str(), out);
    std::fputs(terrain.summary(*cfg, rc).c_str(), out);
    std::fputs(lifts.summary().c_str(), out);
    std::fflush(out);
    if (terrain.failed() && rc == kExitOk) {
      std::fprintf(stderr, "snake3 run: the body touched the bottom of a gap (see the summary)\n");
      rc = kExitFault;
    }
  } else if (rc == kExitOk && !robot.summary().outcome.empty()) {
    // A stop during start-up.
    std::fprintf(out, "snake3 run: %s\n", robot.summary().outcome.c_str());
  }
  return rc;
}

}  // namespace

Action add_run(CLI::App& parent) {
  auto& cmd = add_subcommand(
      parent, "run", "run the gait on the robot (or --sim)", kSynopsis,
      "Brings the chain up safely (ping all, EEPROM only where it differs, plan, torque on, slow "
      "approach),\nruns the gait at a fixed rate, stops on any servo or bus fault (exit 3). "
      "SIGINT/SIGTERM/SIGHUP (and\nthe other stop signals) bring the gait to rest within 1 s, then "
      "hold or relax (exit 0). With\n--telemetry - the CSV is standard output and the summary goes "
      "to stderr.");
  auto f = std::make_shared<RunFlags>();
  add_connection_flags(cmd, f->conn);
  cmd.add_option("--duration", f->duration_s, "run length in s of gait (default: gait.duration)")
      ->type_name("S")
      ->check(positive_number());
  cmd.add_option("--rate", f->rate, "loop rate (default: loop.rate_hz, 100)")->type_name("HZ");
  cmd.add_option("--telemetry", f->telemetry, "one row per tick")->type_name("FILE.csv");
  cmd.add_option("--on-fault", f->on_fault, "fault policy (default: loop.on_fault)")
      ->type_name("hold|relax")
      ->check(CLI::IsMember({"hold", "relax"}).description(""));
  cmd.add_flag("--no-rt", f->no_rt, "do not ask for SCHED_FIFO / mlockall");
  cmd.add_flag("--no-plan-check", f->no_plan_check,
               "run a gait the planner refuses for torque, speed or stability (the servos' limits "
               "and the fault rules still apply; a joint-range refusal stands)");
  cmd.add_option("--http", f->console.http,
                 "serve the operator console on ADDR:PORT (ADDR default 127.0.0.1; 0.0.0.0 for "
                 "every interface; PORT 0: any free port; default: http.listen)")
      ->type_name("[ADDR:]PORT");
  cmd.add_flag("--wait-for-start", f->console.wait_for_start,
               "with --http: hold the present pose until the console's POST /api/start");
  return [f] { return run_run(*f); };
}

}  // namespace snake3::app
