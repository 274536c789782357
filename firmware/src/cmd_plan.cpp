// `snake3 plan`: sample the whole gait of a configuration, run the inverse dynamics along it,
// check the limits, print a summary, and optionally write the samples as CSV and a PNG plot.
// Exit 0 when every limit holds, 4 when one is broken (the planner's message on stderr), 2 on a
// usage or configuration error (the config error names file:line or the --set, and the key).
#include <fmt/format.h>

#include <cstdio>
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

const std::vector<FlagSpec>& flag_specs() {
  static const std::vector<FlagSpec> specs{
      {"config", true, false, "FILE  robot configuration (YAML), e.g. configs/fum-snake3.yaml"},
      {"set", true, true, "KEY=VALUE  override a configuration key (repeatable)"},
      {"rate", true, false, "HZ  sampling rate of the plan (default 1000)"},
      {"csv", true, false, "FILE  write every sample as CSV (SI units)"},
      {"plot", true, false, "FILE.png  draw joint torques and angles over time"},
      {"plot-joints", true, false,
       "LIST  joints to plot, our numbering, e.g. 6,8,12 (default: Table 1 -> 6,8,12, else "
       "the largest torque peak and its neighbours)"},
  };
  return specs;
}

int usage_error(const std::string& message) {
  std::fprintf(stderr, "snake3 plan: %s\n\n%s", message.c_str(),
               usage_text("plan",
                          "--config FILE [--set key=value ...] [--rate HZ] [--csv FILE] "
                          "[--plot FILE.png]",
                          flag_specs())
                   .c_str());
  return kExitUsage;
}

int run_plan(Args args) {
  const auto parsed = parse_flags(args, flag_specs());
  if (parsed.help) {
    std::printf("%s", usage_text("plan",
                                 "--config FILE [--set key=value ...] [--rate HZ] [--csv FILE] "
                                 "[--plot FILE.png]",
                                 flag_specs())
                          .c_str());
    std::printf(
        "\nexit: 0 every limit holds, 4 a limit is broken (message on stderr), 2 usage or "
        "configuration error\n");
    return kExitOk;
  }
  if (!parsed.error.empty()) return usage_error(parsed.error);
  const auto& flags = parsed.flags;
  const auto path = flags.get("config");
  if (!path) return usage_error("--config FILE is required");

  const auto sets = flags.all("set");
  const auto cfg = config::load_config(*path, sets);
  if (!cfg) {
    std::fprintf(stderr, "snake3 plan: %s\n", cfg.error().describe().c_str());
    return kExitUsage;
  }
  const auto inputs = config::to_gait(*cfg);
  if (!inputs) {
    std::fprintf(stderr, "snake3 plan: %s\n", inputs.error().describe().c_str());
    return kExitUsage;
  }

  double rate_hz = kDefaultRateHz;
  if (const auto r = flags.get("rate")) {
    const auto v = parse_double(*r);
    if (!v || !(*v > 0.0) || *v > kMaxRateHz) {
      return usage_error("--rate must be a number of Hz in (0, 100000], got '" + *r + "'");
    }
    rate_hz = *v;
  }
  const int joints = cfg->robot.links - 1;
  std::vector<int> plot_joints;
  bool plot_joints_given = false;
  if (const auto list = flags.get("plot-joints")) {
    const auto ids = parse_id_list(*list, 1, joints);
    if (!ids) {
      return usage_error("--plot-joints must list joints 1.." + std::to_string(joints) +
                         " (our numbering), got '" + *list + "'");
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
  if (const auto csv = flags.get("csv")) {
    if (const auto w = write_csv(table, *csv); !w) {
      std::fprintf(stderr, "snake3 plan: %s\n", w.error().c_str());
      return kExitUsage;
    }
    std::printf("csv: %s (%zu rows)\n", csv->c_str(), table.samples());
  }
  if (const auto png = flags.get("plot")) {
#if SNAKE3_WITH_PLOT
    if (!plot_joints_given) plot_joints = default_plot_joints(table, *cfg);
    if (const auto w = plot::write_png(plan_figure(table, *cfg, plot_joints), *png); !w) {
      std::fprintf(stderr, "snake3 plan: %s\n", w.error().c_str());
      return kExitUsage;
    }
    std::printf("plot: %s\n", png->c_str());
#else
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

}  // namespace snake3::app

SNAKE3_COMMAND(plan, "plan a gait from a configuration, check the limits, write CSV and a plot",
               snake3::app::run_plan)
