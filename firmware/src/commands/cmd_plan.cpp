// `snake3 plan`: sample the whole gait of a configuration, run the inverse dynamics along it,
// check the limits, print a summary, and optionally write the samples as CSV and a PNG plot.
// Exit 0 when every limit holds, 4 when one is broken (the planner's message on stderr), 2 on a
// usage or configuration error (the config error names file:line or the --set, and the key).
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "plan/plan_report.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/maneuver_plan.hpp"
#include "snake3/config/plan_advice.hpp"
#include "snake3/config/terrain_plan.hpp"
#if SNAKE3_WITH_PLOT
#include "plan/plot_plan.hpp"
#include "plan/plot_telemetry.hpp"
#include "plot/chart.hpp"
#endif
#include "snake3/gait/plan.hpp"

namespace snake3::app {

namespace {

// The rate of the samples printed, written and plotted (1 kHz by default: the fastest joint
// motion the limits allow, 360 deg/s, to a fraction of a degree). The verdict does not depend on
// it: the planner's check samples at the rate the gait needs (gait/plan.hpp).
constexpr double kDefaultRateHz = 1000.0;
constexpr double kMaxRateHz = 100'000.0;

constexpr const char* kSynopsis =
    "--config FILE [--set key=value ...] [--rate HZ] [--csv FILE] [--plot FILE.png] "
    "[--telemetry-plot RUN.csv]";

struct PlanFlags {
  std::string config;
  std::vector<std::string> sets;
  double rate_hz = kDefaultRateHz;
  std::string csv;
  std::string plot;
  std::string plot_joints;
  std::string telemetry_plot;  // a physics run's telemetry CSV: --plot draws it as a film strip
};

int usage_error(const std::string& message) {
  std::fprintf(stderr, "snake3 plan: %s (see snake3 plan --help)\n", message.c_str());
  return kExitUsage;
}

int run_plan(const PlanFlags& flags) {
  if (flags.config.empty()) return usage_error("--config FILE is required");
  const auto cfg = config::load_config(flags.config, flags.sets);
  if (!cfg) {
    std::fprintf(stderr, "snake3 plan: %s\n", cfg.error().describe().c_str());
    return kExitUsage;
  }
  const auto inputs = config::to_gait(*cfg);
  if (!inputs) {
    std::fprintf(stderr, "snake3 plan: %s\n", inputs.error().describe().c_str());
    return kExitUsage;
  }

  const double rate_hz = flags.rate_hz;
  const int joints = cfg->robot.links - 1;
#if SNAKE3_WITH_PLOT
  // A physics run's telemetry, read before anything is planned: a bad file is a usage error.
  std::optional<TelemetryTrack> track;
  if (!flags.telemetry_plot.empty()) {
    if (flags.plot.empty()) {
      return usage_error("--telemetry-plot " + flags.telemetry_plot + " needs --plot FILE.png");
    }
    auto t = read_telemetry_csv(flags.telemetry_plot, joints);
    if (!t) {
      std::fprintf(stderr, "snake3 plan: --telemetry-plot %s\n", t.error().c_str());
      return kExitUsage;
    }
    track = std::move(*t);
  }
#else
  if (!flags.telemetry_plot.empty()) {
    std::fprintf(stderr,
                 "snake3 plan: --telemetry-plot: this build has no plots (configured with "
                 "SNAKE3_WITH_PLOT=OFF)\n");
    return kExitUsage;
  }
#endif
  std::vector<int> plot_joints;
  bool plot_joints_given = false;
  if (!flags.plot_joints.empty()) {
    const auto ids = parse_id_list(flags.plot_joints, 1, joints);
    if (!ids) {
      return usage_error("--plot-joints must list joints 1.." + std::to_string(joints) +
                         " (our numbering), got '" + flags.plot_joints + "'");
    }
    for (int id : *ids) plot_joints.push_back(id - 1);
    plot_joints_given = true;
  }

  const auto planned = plan_for_report(*inputs, rate_hz);
  if (!planned) {
    std::fprintf(stderr, "snake3 plan: %s\n", planned.error().c_str());
    return kExitUsage;
  }
  const gait::PlanResult& result = *planned;
  const PlanTable table = table_from_plan(result.plan);

  std::string verdict;
  const auto& p = result.plan;
  verdict += "stability: ";
  verdict += cfg->limits.check_stability ? "checked" : "not checked (limits.check_stability)";
  verdict += fmt::format(
      ", smallest margin of the CoM inside its supports {:.4f} m, {} samples "
      "tipped\n",
      p.min_stability_margin_m(), p.tip_count());
  if (result.violation) {
    verdict += "REFUSED: " + config::describe(*result.violation);
  } else {
    verdict += "limits: all respected";
  }
  std::printf("%s", format_summary(table, *cfg, rate_hz, verdict).c_str());
  // The terrain's crossing (docs/terrain.md): one line per feature, the widest gap and tallest
  // steps this body crosses, and a refusal naming the feature, phase, joint, limit and value.
  const config::TerrainPlan terrain = config::plan_terrain(*inputs, *cfg, true);
  if (!cfg->terrain.empty()) {
    std::printf("terrain: %zu features, %zu poses checked\n", cfg->terrain.size(),
                terrain.check.poses);
    for (const auto& line : terrain.lines) std::printf("  %s\n", line.c_str());
    if (terrain.widest_gap_m) {
      std::printf("  widest gap within the limits: %.3f m\n", *terrain.widest_gap_m);
    }
    if (terrain.tallest_up_m) {
      std::printf("  tallest step up within the limits: %.3f m\n", *terrain.tallest_up_m);
    }
    if (terrain.tallest_down_m) {
      std::printf("  tallest step down within the limits: %.3f m\n", *terrain.tallest_down_m);
    }
    if (terrain.refusal) std::printf("  REFUSED: %s\n", terrain.refusal->c_str());
  }
  // The head lifts of `maneuvers:` as `snake3 run` plans them before it moves: one line each.
  const config::ManeuverPlan maneuvers = config::plan_maneuvers(*inputs, *cfg);
  std::printf("%s", format_maneuvers(maneuvers, inputs->limits).c_str());
  std::fflush(stdout);

  // The files are written even for a refused gait: they show where and why it breaks.
  if (const auto* csv = flags.csv.empty() ? nullptr : &flags.csv) {
    if (const auto w = write_csv(table, *csv); !w) {
      std::fprintf(stderr, "snake3 plan: %s\n", w.error().c_str());
      return kExitUsage;
    }
    std::printf("csv: %s (%zu rows)\n", csv->c_str(), table.samples());
  }
  if (const auto* png = flags.plot.empty() ? nullptr : &flags.plot) {
#if SNAKE3_WITH_PLOT
    if (!plot_joints_given) plot_joints = default_plot_joints(table, *cfg);
    plot::Figure figure = track ? telemetry_figure(*track, *cfg, flags.telemetry_plot)
                                : plan_figure(table, *cfg, plot_joints);
    if (!track) add_crossing_panels(figure, *cfg, *inputs);  // the terrain's film strip, if any
    if (const auto w = plot::write_png(figure, *png); !w) {
      std::fprintf(stderr, "snake3 plan: %s\n", w.error().c_str());
      return kExitUsage;
    }
    if (track) {
      std::printf("plot: %s (the physics run %s as a film strip, %zu rows)\n", png->c_str(),
                  flags.telemetry_plot.c_str(), track->rows());
    } else {
      std::printf("plot: %s\n", png->c_str());
    }
#else
    (void)png;
    (void)plot_joints_given;
    std::fprintf(stderr,
                 "snake3 plan: --plot: this build has no plots (configured with "
                 "SNAKE3_WITH_PLOT=OFF); plot the --csv file on a PC\n");
    return kExitUsage;
#endif
  }

  if (result.violation) {
    std::fprintf(stderr, "snake3 plan: refused: %s\n", config::describe(*result.violation).c_str());
    return kExitRefused;
  }
  if (terrain.refusal) {
    std::fprintf(stderr, "snake3 plan: refused: %s\n", terrain.refusal->c_str());
    return kExitRefused;
  }
  if (maneuvers.refusal) {
    std::fprintf(stderr, "snake3 plan: refused: %s\n", maneuvers.refusal->c_str());
    return kExitRefused;
  }
  return kExitOk;
}

}  // namespace

Action add_plan(CLI::App& parent) {
  auto& cmd = add_subcommand(
      parent, "plan", "plan a gait from a configuration, check the limits, write CSV and a plot",
      kSynopsis,
      "exit: 0 every limit holds, 4 a limit is broken (message on stderr), 2 usage or "
      "configuration error");
  auto f = std::make_shared<PlanFlags>();
  cmd.add_option("--config", f->config, "robot configuration (YAML), e.g. configs/fum-snake3.yaml")
      ->type_name("FILE");
  cmd.add_option("--set", f->sets, "override a configuration key (repeatable)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  cmd.add_option("--rate", f->rate_hz, "sampling rate of the plan (default 1000)")
      ->type_name("HZ")
      ->check(positive_number() & CLI::Range(0.0, kMaxRateHz).description(""));
  cmd.add_option("--csv", f->csv, "write every sample as CSV (SI units)")->type_name("FILE");
  cmd.add_option("--plot", f->plot, "draw joint torques and angles over time")
      ->type_name("FILE.png");
  cmd.add_option("--plot-joints", f->plot_joints,
                 "joints to plot, our numbering, e.g. 6,8,12 (default: Table 1 -> 6,8,12, else "
                 "the largest torque peak and its neighbours)")
      ->type_name("LIST");
  cmd.add_option("--telemetry-plot", f->telemetry_plot,
                 "with --plot: draw this physics run's telemetry CSV (snake3 run --sim --set "
                 "sim.backend=physics --telemetry RUN.csv) as a film strip over the terrain, and "
                 "its measured loads, instead of the plan")
      ->type_name("RUN.csv");
  return [f] { return run_plan(*f); };
}

}  // namespace snake3::app
