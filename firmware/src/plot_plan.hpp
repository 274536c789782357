#pragma once
// The picture `snake3 plan --plot FILE.png` draws: joint torques over time (the paper's Fig. 5
// for Table 1: its joints 7, 9, 13 = our 6, 8, 12), the same joints' angles, and every joint's
// angle as a colour map (the travelling wave reads as diagonal stripes), with the limits as
// dashed lines.
#include <string>
#include <vector>

#include "plan_report.hpp"
#include "plot/chart.hpp"
#include "snake3/config/config.hpp"

namespace snake3::app {

// The joints (0-based, ours) whose torques are plotted when the user names none: the paper's
// Fig. 5 choice (paper joints 7, 9, 13) for its 16-link Table 1 model; otherwise the joint with
// the largest peak torque and its two neighbours.
[[nodiscard]] std::vector<int> default_plot_joints(const PlanTable& table,
                                                   const config::Config& cfg);

[[nodiscard]] plot::Figure plan_figure(const PlanTable& table, const config::Config& cfg,
                                       const std::vector<int>& joints);

}  // namespace snake3::app
