#pragma once
// The picture `snake3 tune --plot FILE.png` draws: every candidate's steady speed against its
// largest measured servo load (planner-refused ones at their planned peak torque), feasible and
// infeasible apart, the feasible frontier (the fastest feasible gait at or below each load), the
// usable torque as a vertical line and the chosen gait marked.
#include <optional>
#include <string>

#include "plot/chart.hpp"
#include "snake3/config/config.hpp"
#include "tune.hpp"

namespace snake3::app {

[[nodiscard]] plot::Figure tune_figure(const TuneResult& r, const config::Config& cfg,
                                       TuneObjective objective);

}  // namespace snake3::app
