// snake3-softfloat-probe: the floating-point cost of the per-tick path of a cross-built snake3,
// as counts of soft-float helper (__aeabi_*) and libm calls per tick. The ARM920T has no FPU:
// every double operation is one of these calls. Linked with ld --wrap counters
// (softfloat_wrap.S), so the figures are exact counts of the calls our code makes (the calls
// libm makes inside itself are not counted: they are in the libm entry's cost).
//
//   snake3-softfloat-probe gait [--ticks N]             Trajectory::sample + goal conversion
//   snake3-softfloat-probe tick --config FILE (--sim | --port PATH) [--ticks N] [--set k=v]
//                                                        the firmware's whole Robot::tick()
//   --budget F   exit 1 when the estimated cycles per tick exceed F x the tick period at
//                405 MHz (the Mini2440's ARM920T clock); default 0.25
//
// With --sim the in-process simulated chain runs inside the tick and is counted too (an upper
// bound); with --port against dxl-sim (toolchain/cross-sim-run.sh) only the firmware is.
// Cycle figures are estimates from per-call costs (kCost below), not board measurements.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "run/runtime.hpp"
#include "snake3/dxl/units.hpp"
#include "snake3/gait/params.hpp"
#include "snake3/gait/trajectory.hpp"

#define X(name) extern "C" std::uint32_t snake3_sf_count_##name;
#include "softfloat_symbols.def"
#undef X

namespace {

struct Counter {
  std::string_view name;
  const std::uint32_t* count;
};

const std::vector<Counter>& counters() {
  static const std::vector<Counter> v = {
#define X(name) {#name, &snake3_sf_count_##name},
#include "softfloat_symbols.def"
#undef X
  };
  return v;
}

std::vector<std::uint32_t> snapshot() {
  std::vector<std::uint32_t> s;
  for (const auto& c : counters()) s.push_back(*c.count);
  return s;
}

// Estimated ARM920T cycles per call (libgcc's hand-written ieee754-df/sf.S routines; glibc's
// soft-float libm). Orders of magnitude for the budget, not measurements: see
// docs/soft-float.md for where they come from and how to measure them on the board.
double cost_cycles(std::string_view n) {
  const auto has = [&](std::string_view s) { return n.find(s) != std::string_view::npos; };
  if (n.starts_with("__aeabi_")) {
    const bool single = n[8] == 'f' || n.ends_with("2f") || has("cf");
    if (has("div")) return single ? 150 : 300;
    if (has("mul")) return single ? 60 : 110;
    if (has("add") || has("sub")) return single ? 50 : 90;
    return 40;  // compares, negation, conversions
  }
  if (n == "fabs" || n == "floor" || n == "ceil" || n == "trunc" || n == "round" || n == "lround" ||
      n == "llround")
    return 60;
  if (n == "sqrt" || n == "sqrtf" || n == "hypot") return 1500;
  if (n == "sincos") return 4500;
  return 3000;  // sin, cos, atan2, exp, log, pow, fmod...
}

struct Report {
  double calls_per_tick = 0;
  double libm_per_tick = 0;
  double cycles_per_tick = 0;
};

Report report(std::string_view title, const std::vector<std::uint32_t>& before,
              const std::vector<std::uint32_t>& after, std::int64_t ticks, double rate_hz) {
  Report r;
  std::printf("%.*s: %lld ticks at %.0f Hz\n", static_cast<int>(title.size()), title.data(),
              static_cast<long long>(ticks), rate_hz);
  std::printf("  %-18s %12s %14s\n", "call", "per tick", "est. cycles");
  const auto& c = counters();
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double per_tick = static_cast<double>(after[i] - before[i]) / static_cast<double>(ticks);
    if (per_tick == 0.0) continue;
    const double cycles = per_tick * cost_cycles(c[i].name);
    std::printf("  %-18.*s %12.2f %14.0f\n", static_cast<int>(c[i].name.size()), c[i].name.data(),
                per_tick, cycles);
    (c[i].name.starts_with("__aeabi_") ? r.calls_per_tick : r.libm_per_tick) += per_tick;
    r.cycles_per_tick += cycles;
  }
  constexpr double kCpuHz = 405e6;  // ARM920T of the Mini2440
  const double period_cycles = kCpuHz / rate_hz;
  std::printf(
      "  total: %.1f soft-float helper calls + %.1f libm calls a tick, ~%.0f cycles = %.2f %% "
      "of a %.1f ms tick at 405 MHz\n",
      r.calls_per_tick, r.libm_per_tick, r.cycles_per_tick,
      100.0 * r.cycles_per_tick / period_cycles, 1e3 / rate_hz);
  return r;
}

int check_budget(const Report& r, double rate_hz, double budget) {
  const double fraction = r.cycles_per_tick / (405e6 / rate_hz);
  if (fraction > budget) {
    std::printf("softfloat-probe: FAIL: %.1f %% of the tick is over the budget of %.0f %%\n",
                100.0 * fraction, 100.0 * budget);
    return 1;
  }
  return 0;
}

// The pure part of the tick: the serpenoid sample of every joint and its conversion to servo
// units (goal position and, from phi-dot, the moving speed), as Robot::tick does it.
int probe_gait(std::int64_t ticks, double budget) {
  constexpr double kRateHz = 100;
  const auto robot = snake3::gait::RobotParams::uniform_rods(9, 0.07444, 0.15556);
  snake3::gait::GaitParams gait;  // the FUM Snake-3 defaults (configs/fum-snake3.yaml)
  gait.duration_s = 0;            // continuous, forever: every tick is a cruise tick
  if (const auto e = snake3::gait::validate(robot, gait)) {
    std::fprintf(stderr, "softfloat-probe: %s\n", e->c_str());
    return 2;
  }
  const snake3::gait::Trajectory trajectory(robot, gait);
  snake3::gait::JointSample sample;
  std::int64_t checksum = 0;  // keeps the conversions from being optimised away
  const auto before = snapshot();
  for (std::int64_t k = 0; k < ticks; ++k) {
    trajectory.sample(static_cast<double>(k) / kRateHz, sample);
    for (int j = 0; j < sample.joints; ++j) {
      const auto i = static_cast<std::size_t>(j);
      checksum += snake3::dxl::rad_to_position(sample.phi_rad[i]);
      checksum += snake3::dxl::radps_to_speed(sample.dphi_radps[i]);
    }
  }
  const auto after = snapshot();
  const auto r =
      report("gait path (Trajectory::sample + rad_to_position + radps_to_speed, 8 joints)", before,
             after, ticks, kRateHz);
  std::printf("  (checksum %lld)\n", static_cast<long long>(checksum));
  return check_budget(r, kRateHz, budget);
}

int probe_tick(const snake3::app::ConnectionFlags& flags, std::int64_t ticks, double budget) {
  using namespace snake3::app;
  auto cfg = load_config_from_flags(flags);
  if (!cfg) return 2;
  std::string error;
  int code = 2;
  auto conn = Connection::from_flags(flags, *cfg, error, code);
  if (!conn) {
    std::fprintf(stderr, "softfloat-probe: %s\n", error.c_str());
    return code;
  }
  RunOptions opt;
  opt.port_path = conn->path();
  opt.baud = conn->baud();
  opt.realtime_priority = false;
  opt.status_line = false;
  opt.handle_signals = false;
  // Longer than the probe (every counted tick is a gait tick), but no longer: planning the whole
  // run is start-up work, and an hour of gait takes minutes to plan under qemu.
  opt.duration_s = static_cast<double>(ticks) / cfg->loop.rate_hz + 2.0 * cfg->gait.ramp_s + 5.0;
  Robot robot(conn->port(), conn->clock(), conn->pin(), *cfg, opt);
  for (auto step : {&Robot::open_and_check, &Robot::configure_servos, &Robot::plan_gait,
                    &Robot::activate, &Robot::begin_loop}) {
    if (auto s = (robot.*step)(); !s) {
      std::fprintf(stderr, "softfloat-probe: start-up: %s\n", s.error().message.c_str());
      return s.error().exit_code;
    }
  }
  // The approach to the first pose is not the steady state: run it out first.
  while (robot.gait_time_s() < 0.0) {
    if (!robot.tick()) break;
  }
  const auto before = snapshot();
  std::int64_t n = 0;
  while (n < ticks && robot.tick()) ++n;
  const auto after = snapshot();
  const int rc = robot.finish();
  if (n == 0) {
    std::fprintf(stderr, "softfloat-probe: the loop ended before the gait (exit %d)\n", rc);
    return rc == 0 ? 3 : rc;
  }
  const auto r = report(conn->simulated() ? "Robot::tick on the in-process virtual bus "
                                            "(firmware + simulated chain)"
                                          : "Robot::tick on " + conn->path() + " (firmware only)",
                        before, after, n, cfg->loop.rate_hz);
  return rc != 0 ? rc : check_budget(r, cfg->loop.rate_hz, budget);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("the soft-float cost of the per-tick path", "snake3-softfloat-probe");
  app.require_subcommand(1);
  std::int64_t ticks = 1000;
  double budget = 0.25;
  auto add_common = [&](CLI::App& cmd) {
    cmd.add_option("--ticks", ticks, "ticks to count (default 1000)")
        ->check(CLI::PositiveNumber.description(""));
    cmd.add_option("--budget", budget, "fraction of the tick period (default 0.25)")
        ->check(CLI::PositiveNumber.description(""));
  };
  CLI::App* gait = app.add_subcommand("gait", "Trajectory::sample + goal conversion");
  add_common(*gait);
  CLI::App* tick = app.add_subcommand("tick", "the firmware's whole Robot::tick()");
  add_common(*tick);
  snake3::app::ConnectionFlags flags;
  snake3::app::add_connection_flags(*tick, flags);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (gait->parsed()) return probe_gait(ticks, budget);
  return probe_tick(flags, ticks, budget);
}
