#pragma once
// The terrain's crossing (gait/crossing.hpp) in the configuration's words: the terrain section as
// the gait library's Terrain, the crossing checked against the configured limits, one line per
// feature for `snake3 plan`, and a refusal naming the feature, the phase, the joint, the limit
// and the value - and the widest gap / tallest step this body crosses within the limits, e.g.
//   "terrain[0].gap (0.35 m wide at 0.30 m), phase reach: the body tips (its CoM 0.022 m beyond
//    its supports, head 0.60 m ahead); the widest gap this body crosses within the limits is
//    0.299 m"
#include <optional>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/gait/crossing.hpp"
#include "snake3/gait/crossing_run.hpp"
#include "snake3/gait/live_gait.hpp"
#include "snake3/gait/terrain.hpp"

namespace snake3::config {

[[nodiscard]] gait::Terrain to_gait(const std::vector<TerrainFeatureConfig>& terrain);

struct TerrainPlan {
  gait::CrossingCheck check;
  // Found by bisection when asked for (plan), or for the refused feature's kind (run).
  std::optional<double> widest_gap_m, tallest_up_m, tallest_down_m;
  std::optional<std::string> refusal;  // the message, empty when the crossing holds
  std::vector<std::string> lines;      // one per feature: "terrain[0].gap ...: crossed ..."
};

// `with_extremes`: also find the widest gap and the tallest steps of the terrain's feature kinds
// (a refusal always names the one of its kind). Preconditions: the config loaded (its terrain
// validated).
[[nodiscard]] TerrainPlan plan_terrain(const GaitInputs& in, const Config& cfg, bool with_extremes);

// The crossing the loop runs (gait/crossing_run.hpp) from `crossing:`; precondition: its stride
// is set. earliest_s: no joint's blend may begin before it.
[[nodiscard]] gait::CrossingRunOptions crossing_run_options(const Config& cfg, double earliest_s);

// The crossing the loop will run, scheduled on `gait` (the wave as it will run) and checked
// (check_crossing_run) before it starts. `names[i]` names feature i in the messages.
struct CrossingRunPlan {
  gait::ScheduleResult schedule;  // schedule.schedule: what LiveGait::cross() takes
  gait::CrossingRunCheck check;
  std::optional<std::string> refusal;  // a schedule that cannot be made, or a limit broken
  bool refusal_is_torque = false;      // only the static torque broken (--no-plan-check)
  std::vector<std::string> lines;      // one per feature: its span, peak torque, lowest point
};
[[nodiscard]] CrossingRunPlan plan_crossing_run(const GaitInputs& in,
                                                const gait::CrossingRunOptions& options,
                                                const gait::LiveGait& gait,
                                                const gait::Terrain& terrain,
                                                const std::vector<std::string>& names);

// "terrain[i].gap (W m wide at A m)" / "terrain[i].step (H m up at A m)".
[[nodiscard]] std::string feature_name(const Config& cfg, int index);

}  // namespace snake3::config
