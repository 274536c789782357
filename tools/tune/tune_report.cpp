// snake3 tune's report: the summary table of the best candidates and the CSV of every
// evaluation (tune_report.hpp).
#include "tune/tune_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace snake3::app {
namespace {

constexpr std::size_t kTableRows = 5;

}  // namespace

std::string duration_text(double s) {
  const auto t = static_cast<long long>(std::max(0.0, s) + 0.5);
  return t >= 60 ? fmt::format("{}m{:02d}s", t / 60, static_cast<int>(t % 60))
                 : fmt::format("{}s", t);
}

double max_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

std::string figure_of_merit(const TuneEvaluation& e, TuneObjective o) {
  return o == TuneObjective::kSpeed ? fmt::format("{:.1f} mm/s", e.speed_mps * 1e3)
                                    : fmt::format("cost of transport {:.3f}", e.cost_of_transport);
}

void write_csv(const TuneResult& r, std::FILE* f, int joints) {
  std::string head =
      "eval,island,phase,alpha_rad,kn,wave_speed_mps,period_s,planner_ok,ran,run_exit,feasible,"
      "binding,constraint,objective,speed_mps,cost_of_transport,travel_m,peak_load_max_nm,"
      "peak_predicted_max_nm";
  for (int j = 1; j <= joints; ++j) head += fmt::format(",load{}_nm", j);
  for (int j = 1; j <= joints; ++j) head += fmt::format(",predicted{}_nm", j);
  head +=
      ",angle_margin_deg,speed_margin_dps,torque_margin_nm,load_margin_nm,stability_margin_m,"
      "note,physics_runs,planner_checks,run_s,bodies,worst_body";
  const std::size_t bodies = std::max<std::size_t>(1, r.bodies.size());
  for (std::size_t b = 1; b <= bodies; ++b) {
    head += fmt::format(",body{0}_speed_mps,body{0}_peak_load_nm,body{0}_usable_nm", b);
  }
  head += "\n";
  std::fputs(head.c_str(), f);
  for (const auto& e : r.evaluations) {
    std::string row = fmt::format(
        "{},{},{},{:.9g},{:.9g},{:.9g},{:.6g},{},{},{},{},{},{:.6g},{:.9g},{:.9g},{:.6g},{:.9g},"
        "{:.6g},{:.6g}",
        e.index, e.island, csv_name(e.phase), e.x[0], e.x[1], e.x[2], e.period_s,
        e.planner_ok ? 1 : 0, e.ran ? 1 : 0, e.run_exit, e.feasible ? 1 : 0, csv_name(e.binding),
        e.constraint, e.objective, e.speed_mps, e.cost_of_transport, e.travel_m,
        max_of(e.peak_load_nm), max_of(e.peak_predicted_nm));
    for (int j = 0; j < joints; ++j) {
      const auto k = static_cast<std::size_t>(j);
      row += k < e.peak_load_nm.size() ? fmt::format(",{:.6g}", e.peak_load_nm[k]) : ",";
    }
    for (int j = 0; j < joints; ++j) {
      const auto k = static_cast<std::size_t>(j);
      row += k < e.peak_predicted_nm.size() ? fmt::format(",{:.6g}", e.peak_predicted_nm[k]) : ",";
    }
    std::string note = e.note;
    std::replace(note.begin(), note.end(), '"', '\'');
    row += fmt::format(",{:.6g},{:.6g},{:.6g},{},{:.6g},\"{}\"", e.angle_margin_deg,
                       e.speed_margin_dps, e.torque_margin_nm,
                       e.ran ? fmt::format("{:.6g}", e.load_margin_nm) : std::string(),
                       e.stability_margin_m, note);
    // 1-based worst body, 0 when nothing ran; a body not run (the candidate failed on an
    // earlier one) has empty cells.
    row += fmt::format(",{},{},{},{},{}", e.physics_runs_total, e.planner_checks_total,
                       e.ran ? fmt::format("{:g}", e.run_s) : std::string(), e.bodies.size(),
                       e.worst_body + 1);
    for (std::size_t b = 0; b < bodies; ++b) {
      if (b < e.bodies.size()) {
        const auto& x = e.bodies[b];
        row +=
            fmt::format(",{:.9g},{:.6g},{:.6g}", x.speed_mps, max_of(x.peak_load_nm), x.usable_nm);
      } else {
        row += ",,,";
      }
    }
    row += "\n";
    std::fputs(row.c_str(), f);
  }
}

// The top of the feasible candidates, best first (ties: the earlier evaluation).
std::vector<std::size_t> ranking(const TuneResult& r) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < r.evaluations.size(); ++i) {
    if (r.evaluations[i].feasible) idx.push_back(i);
  }
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    return r.evaluations[a].objective < r.evaluations[b].objective;
  });
  return idx;
}

std::string table(const TuneResult& r, const config::Config& cfg) {
  const auto idx = ranking(r);
  const int joints = cfg.robot.links - 1;
  std::string s = fmt::format(
      "rank  alpha rad   K_n   wave m/s  period s  speed mm/s   CoT   peak measured load per "
      "joint (N·m){}  | margins: range deg  speed deg/s  torque N·m  load N·m  stability mm\n",
      std::string(static_cast<std::size_t>(std::max(0, joints * 6 - 32)), ' '));
  // Distinct gaits: COBYLA's last steps differ in the fifth digit; one row for them.
  std::vector<const TuneEvaluation*> shown;
  for (std::size_t i : idx) {
    const auto& e = r.evaluations[i];
    const bool seen = std::any_of(shown.begin(), shown.end(), [&](const TuneEvaluation* o) {
      for (int k = 0; k < kTuneParams; ++k) {
        const auto p = static_cast<std::size_t>(k);
        if (std::fabs(o->x[p] - e.x[p]) > 1e-3 * std::fabs(o->x[p])) return false;
      }
      return true;
    });
    if (!seen) shown.push_back(&e);
    if (shown.size() == kTableRows) break;
  }
  for (std::size_t k = 0; k < shown.size(); ++k) {
    const auto& e = *shown[k];
    std::string loads;
    for (double v : e.peak_load_nm) loads += fmt::format(" {:5.3f}", v);
    s += fmt::format(
        "{:4}  {:9.4f} {:6.3f} {:9.4f} {:9.3f} {:11.1f} {:6.3f} {}  | {:18.1f} {:12.1f} {:11.3f} "
        "{:9.3f} {:13.1f}\n",
        k + 1, e.x[0], e.x[1], e.x[2], e.period_s, e.speed_mps * 1e3, e.cost_of_transport, loads,
        e.angle_margin_deg, e.speed_margin_dps, e.torque_margin_nm, e.load_margin_nm,
        e.stability_margin_m * 1e3);
  }
  return s;
}

std::string no_feasible_message(const TuneResult& r) {
  // Only the survey of the whole box can say a limit binds everywhere: every one of its grid
  // points (corners included) broke it.
  if (r.survey_points > 0 && r.survey_ok == 0) {
    std::string all;
    for (unsigned l = 1; l < kTuneLimits; ++l) {
      if (r.survey_broken[l] == r.survey_points) {
        all += (all.empty() ? "" : " and ") + describe(static_cast<TuneLimit>(l));
      }
    }
    if (!all.empty()) {
      return fmt::format(
          "no feasible gait in the bounds: {} binds everywhere (at every one of the {} points of "
          "the planner's grid over the box, corners included)",
          all, r.survey_points);
    }
  }
  TuneLimit worst = TuneLimit::kNone;
  int most = 0;
  for (unsigned l = 1; l < kTuneLimits; ++l) {
    const auto limit = static_cast<TuneLimit>(l);
    const auto count =
        static_cast<int>(std::count_if(r.evaluations.begin(), r.evaluations.end(),
                                       [&](const TuneEvaluation& e) { return e.breaks(limit); }));
    if (count > most) {
      most = count;
      worst = limit;
    }
  }
  const TuneEvaluation* closest = nullptr;
  for (const auto& e : r.evaluations) {
    if (closest == nullptr || e.constraint < closest->constraint) closest = &e;
  }
  std::string s = fmt::format("no feasible gait {}: ", r.interrupted      ? "found before the stop"
                                                       : r.survey_ok == 0 ? "in the bounds"
                                                                          : "found");
  if (r.survey_ok == 0 && r.survey_points > 0) {
    s += fmt::format("no point of the planner's {}-point grid over the box passes the planner",
                     r.survey_points);
  } else {
    s += fmt::format("{} binds most often ({} of {} candidates)", describe(worst), most,
                     r.evaluations.size());
  }
  if (closest != nullptr && !closest->note.empty()) {
    s += fmt::format("; the closest (alpha {:.4g}, K_n {:.4g}, {:.4g} m/s): {}", closest->x[0],
                     closest->x[1], closest->x[2], closest->note);
  }
  return s;
}

std::string body_spread(const TuneResult& r, const TuneEvaluation& e) {
  if (e.bodies.size() < 2) return {};
  std::string s =
      "spread          per body of the chosen gait (speed; peak measured load of usable):\n";
  for (std::size_t i = 0; i < e.bodies.size() && i < r.bodies.size(); ++i) {
    const auto& b = e.bodies[i];
    s += fmt::format("  {}{:<36} {:7.1f} mm/s  {:.3f} of {:.3f} N·m{}\n",
                     static_cast<int>(i) == e.worst_body ? "*" : " ", r.bodies[i].name,
                     b.speed_mps * 1e3, max_of(b.peak_load_nm), b.usable_nm,
                     b.feasible ? "" : "  (fails)");
  }
  return s;
}

}  // namespace snake3::app
