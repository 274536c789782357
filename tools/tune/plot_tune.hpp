#pragma once
// The picture `snake3 tune --plot FILE.png` draws: every candidate's steady speed against its
// largest measured servo load (planner-refused ones at their planned peak torque), feasible and
// infeasible apart, the feasible frontier (the fastest feasible gait at or below each load), the
// usable torque as a vertical line and the chosen gait marked; the best feasible speed against the
// physics runs (beside another search's, when given); robust, the chosen gait on each body.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "plot/chart.hpp"
#include "snake3/config/config.hpp"
#include "tune/tune.hpp"

namespace snake3::app {

// A search's progress: the best feasible steady speed (mm/s) after each candidate, against the
// physics runs made so far, and its chosen gait (peak measured load N·m, speed mm/s).
struct TuneTrace {
  std::string label;
  std::vector<double> runs, best_mm_s;
  std::optional<std::pair<double, double>> chosen;
};
[[nodiscard]] TuneTrace trace_of(const TuneResult& r, const std::string& label);
// The same from a tune's CSV (this one's or an earlier version's: physics runs are counted from
// the `ran` column when there is no `physics_runs`). Empty with the reason when it is not one.
[[nodiscard]] std::optional<TuneTrace> read_trace(const std::string& path, std::string& why);

// `other`: another search drawn beside this one (its progress and its chosen gait), or null.
[[nodiscard]] plot::Figure tune_figure(const TuneResult& r, const config::Config& cfg,
                                       TuneObjective objective, const TuneTrace* other = nullptr);

}  // namespace snake3::app
