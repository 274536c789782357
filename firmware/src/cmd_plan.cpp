// `snake3 plan`: sample the whole gait of a configuration, run the inverse dynamics along it,
// check the limits, print a summary, and optionally write the samples as CSV and a PNG plot.
// Exit 0 when every limit holds, 4 when one is broken (the planner's message on stderr), 2 on a
// usage or configuration error (the config error names file:line or the --set, and the key).
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "command.hpp"
#include "exit_codes.hpp"
#include "plan_report.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/plan_advice.hpp"
#if SNAKE3_WITH_PLOT
#include "plot/chart.hpp"
#include "plot_plan.hpp"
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
    "--config FILE [--set key=value ...] [--rate HZ] [--csv FILE] [--plot FILE.png]";

struct PlanFlags {
  std::string config;
  std::vector<std::string> sets;
  double rate_hz = kDefaultRateHz;
  std::string csv;
  std::string plot;
  std::string plot_joints;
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
    if (const auto w = plot::write_png(plan_figure(table, *cfg, plot_joints), *png); !w) {
      std::fprintf(stderr, "snake3 plan: %s\n", w.error().c_str());
      return kExitUsage;
    }
    std::printf("plot: %s\n", png->c_str());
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
  return [f] { return run_plan(*f); };
}

}  // namespace snake3::app
