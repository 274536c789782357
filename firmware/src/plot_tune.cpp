#include "plot_tune.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace snake3::app {
namespace {

// The load a candidate is plotted at: the largest measured peak load of its run, or for one the
// planner refused (no run) the largest planned peak torque.
double peak_torque(const TuneEvaluation& e) {
  const auto& v = e.ran ? e.peak_load_nm : e.peak_predicted_nm;
  return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
}

}  // namespace

plot::Figure tune_figure(const TuneResult& r, const config::Config& cfg, TuneObjective objective) {
  plot::Figure f;
  f.title = fmt::format("snake3 tune: {} ({} candidates)", cfg.robot.name, r.evaluations.size());
  const double usable = cfg.limits.max_torque_nm * (1.0 - cfg.limits.torque_margin);
  f.subtitle = fmt::format(
      "steady CoM speed over gait time [ramp + settle, duration - ramp] of a {:g} s physics run; "
      "usable torque {:.2f} N·m (limits.max_torque_nm {:g} x (1 - torque_margin {:g}))",
      cfg.tune.duration_s, usable, cfg.limits.max_torque_nm, cfg.limits.torque_margin);
  if (r.best) {
    const auto& b = r.evaluations[*r.best];
    f.subtitle += fmt::format(
        "\nchosen ({}): α {:.4f} rad, K_n {:.4f}, wave speed {:.4f} m/s (period {:.3f} s): "
        "{:.1f} mm/s, cost of transport {:.3f}, peak load {:.3f} N·m",
        objective == TuneObjective::kSpeed ? "fastest" : "lowest cost of transport", b.x[0], b.x[1],
        b.x[2], b.period_s, b.speed_mps * 1e3, b.cost_of_transport, peak_torque(b));
  }
  f.panel_height_px = 560;

  plot::LinePanel p;
  p.title = "candidates: steady speed against peak servo torque";
  p.x_label = "peak servo torque: measured load, or planned when refused (N·m)";
  p.y_label = "steady speed (mm/s)";
  plot::Series feasible{"feasible", {}, {}, plot::Series::Style::kMarkers, 3.5};
  plot::Series run_bad{"ran, infeasible", {}, {}, plot::Series::Style::kMarkers, 3.0};
  plot::Series refused{"planner refused", {}, {}, plot::Series::Style::kMarkers, 2.5};
  // Refused candidates far beyond the servo's torque (a bent joint lifting half the body) would
  // squeeze the interesting region into a corner: left out, and counted in the subtitle.
  const double x_cap = 1.5 * cfg.limits.max_torque_nm;
  int off_chart = 0;
  std::vector<std::pair<double, double>> pts;  // feasible (torque, speed)
  double vmin = 0.0, vmax = 0.0;
  for (const auto& e : r.evaluations) {
    const double t = peak_torque(e);
    const double v = e.speed_mps * 1e3;
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
    if (!e.ran && !(t <= x_cap)) {
      ++off_chart;
      continue;
    }
    plot::Series& s = e.feasible ? feasible : e.ran ? run_bad : refused;
    s.x.push_back(t);
    s.y.push_back(v);
    if (e.feasible) pts.emplace_back(t, v);
  }
  // The frontier: walking up in torque, every new fastest feasible gait.
  std::sort(pts.begin(), pts.end());
  plot::Series frontier{"feasible frontier", {}, {}, plot::Series::Style::kLine, 3.0};
  double best = -1e300;
  for (const auto& [t, v] : pts) {
    if (v <= best) continue;
    if (!frontier.x.empty()) {  // a step: the best so far holds until this torque
      frontier.x.push_back(t);
      frontier.y.push_back(best);
    }
    frontier.x.push_back(t);
    frontier.y.push_back(v);
    best = v;
  }
  plot::Series chosen{"chosen", {}, {}, plot::Series::Style::kMarkers, 8.0};
  if (r.best) {
    const auto& b = r.evaluations[*r.best];
    chosen.x.push_back(peak_torque(b));
    chosen.y.push_back(b.speed_mps * 1e3);
  }
  plot::Series limit{"usable torque",
                     {vmin, vmax > vmin ? vmax : vmin + 1.0},
                     {usable, usable},
                     plot::Series::Style::kLine,
                     3.0};
  p.series = {std::move(feasible), std::move(run_bad), std::move(refused),
              std::move(frontier), std::move(chosen),  std::move(limit)};
  if (off_chart > 0) {
    f.subtitle += fmt::format(
        "\n{} planner-refused candidates with a planned peak torque above "
        "{:.2f} N·m are not shown; speeds of refused candidates are 0",
        off_chart, x_cap);
  }
  f.panels.emplace_back(std::move(p));
  return f;
}

}  // namespace snake3::app
