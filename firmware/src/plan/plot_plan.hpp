#pragma once
// The picture `snake3 plan --plot FILE.png` draws: joint torques over time (the paper's Fig. 5
// for Table 1: its joints 7, 9, 13 = our 6, 8, 12), the same joints' angles, and every joint's
// angle as a colour map (the travelling wave reads as diagonal stripes), with the limits as
// dashed lines.
#include <string>
#include <vector>

#include "plan/plan_report.hpp"
#include "plot/chart.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"

namespace snake3::app {

// The joints (0-based, ours) whose torques are plotted when the user names none: the paper's
// Fig. 5 choice (paper joints 7, 9, 13) for its 16-link Table 1 model; otherwise the joint with
// the largest peak torque and its two neighbours.
[[nodiscard]] std::vector<int> default_plot_joints(const PlanTable& table,
                                                   const config::Config& cfg);

// With a terrain (docs/terrain.md): the crossing as a film strip (the body's axis line resting on
// the terrain, a frame every 0.05 m of head travel, each frame drawn below the last, coloured by
// phase) and every joint's static torque along the crossing against the usable limit.
void add_crossing_panels(plot::Figure& f, const config::Config& cfg, const config::GaitInputs& in);

[[nodiscard]] plot::Figure plan_figure(const PlanTable& table, const config::Config& cfg,
                                       const std::vector<int>& joints);

}  // namespace snake3::app
