#include "tune/plot_tune.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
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

// One CSV line split at the commas outside double quotes (the note is quoted).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

}  // namespace

TuneTrace trace_of(const TuneResult& r, const std::string& label) {
  TuneTrace t;
  t.label = label;
  double best = -1;
  for (const auto& e : r.evaluations) {
    if (e.feasible) best = std::max(best, e.speed_mps * 1e3);
    if (!e.ran) continue;
    t.runs.push_back(e.physics_runs_total);
    t.best_mm_s.push_back(std::max(0.0, best));
  }
  if (r.best) {
    const auto& b = r.evaluations[*r.best];
    t.chosen = std::make_pair(peak_torque(b), b.speed_mps * 1e3);
  }
  return t;
}

std::optional<TuneTrace> read_trace(const std::string& path, std::string& why) {
  std::ifstream in(path);
  if (!in) {
    why = path + ": cannot be read";
    return std::nullopt;
  }
  std::string line;
  if (!std::getline(in, line)) {
    why = path + ": empty";
    return std::nullopt;
  }
  std::map<std::string, std::size_t> col;
  const auto head = split_csv(line);
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  for (const char* need : {"ran", "feasible", "speed_mps", "peak_load_max_nm"}) {
    if (col.count(need) == 0) {
      why = fmt::format("{}: no column '{}' (not a snake3 tune CSV)", path, need);
      return std::nullopt;
    }
  }
  const bool counted = col.count("physics_runs") > 0;
  TuneTrace t;
  t.label = std::filesystem::path(path).filename().string();
  double best = -1, best_load = 0;
  int runs = 0;
  while (std::getline(in, line)) {
    const auto f = split_csv(line);
    const auto num = [&](const char* name) {
      const auto i = col[name];
      return i < f.size() && !f[i].empty() ? std::strtod(f[i].c_str(), nullptr) : 0.0;
    };
    const bool ran = num("ran") != 0;
    if (num("feasible") != 0 && num("speed_mps") * 1e3 > best) {
      best = num("speed_mps") * 1e3;
      best_load = num("peak_load_max_nm");
    }
    if (!ran) continue;
    runs = counted ? static_cast<int>(num("physics_runs")) : runs + 1;
    t.runs.push_back(runs);
    t.best_mm_s.push_back(std::max(0.0, best));
  }
  if (best >= 0) t.chosen = std::make_pair(best_load, best);
  return t;
}

plot::Figure tune_figure(const TuneResult& r, const config::Config& cfg, TuneObjective objective,
                         const TuneTrace* other) {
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
  if (other != nullptr && other->chosen) {
    p.series.push_back(plot::Series{fmt::format("chosen by {}", other->label),
                                    {other->chosen->second},
                                    {other->chosen->first},
                                    plot::Series::Style::kMarkers,
                                    8.0});
  }
  if (off_chart > 0) {
    f.subtitle += fmt::format(
        "\n{} planner-refused candidates with a planned peak torque above "
        "{:.2f} N·m are not shown; speeds of refused candidates are 0",
        off_chart, x_cap);
  }
  f.panels.emplace_back(std::move(p));

  // Progress: the best feasible speed against the physics runs, beside the other search's.
  plot::LinePanel g;
  g.title = "best feasible steady speed so far against physics runs";
  g.x_label = "physics runs";
  g.y_label = "best feasible speed (mm/s)";
  const TuneTrace mine = trace_of(r, "this search");
  g.series.push_back(
      plot::Series{mine.label, mine.best_mm_s, mine.runs, plot::Series::Style::kLine, 3.0});
  if (other != nullptr) {
    g.series.push_back(
        plot::Series{other->label, other->best_mm_s, other->runs, plot::Series::Style::kLine, 3.0});
  }
  f.panels.emplace_back(std::move(g));

  // Robust: the chosen gait on each body (speed, and the margin to its servos' usable torque).
  if (r.best && r.evaluations[*r.best].bodies.size() > 1) {
    const auto& b = r.evaluations[*r.best];
    plot::LinePanel q;
    q.title = "the chosen gait on each body (1 = heaviest; names in the summary)";
    q.x_label = "body";
    q.y_label = "speed (mm/s) | load margin (% of usable)";
    plot::Series sp{"steady speed (mm/s)", {}, {}, plot::Series::Style::kMarkers, 6.0};
    plot::Series mg{"load margin (% of usable)", {}, {}, plot::Series::Style::kMarkers, 6.0};
    for (std::size_t i = 0; i < b.bodies.size(); ++i) {
      const auto& x = b.bodies[i];
      sp.x.push_back(static_cast<double>(i + 1));
      sp.y.push_back(x.speed_mps * 1e3);
      mg.x.push_back(static_cast<double>(i + 1));
      double load = 0;
      for (double v : x.peak_load_nm) load = std::max(load, v);
      mg.y.push_back(x.usable_nm > 0 ? 100.0 * (x.usable_nm - load) / x.usable_nm : 0.0);
    }
    q.series = {std::move(sp), std::move(mg)};
    f.panels.emplace_back(std::move(q));
  }
  return f;
}

}  // namespace snake3::app
