#pragma once
// The planner's refusal in the configuration's words: the gait library returns which parameter
// to change and its bound (gait::Remedy); this names it by its configuration key and writes the
// message the user reads, e.g.
//   "joint 4 needs 1.71 N·m at t = 3.20 s > 1.50 N·m; reduce gait.alpha below 0.410 rad or slow
//    the wave (gait.wave_speed below 0.031 m/s)"
#include <string>
#include <string_view>

#include "snake3/gait/plan.hpp"

namespace snake3::config {

// The configuration key of a gait or limit parameter ("gait.alpha", "limits.max_torque_nm").
[[nodiscard]] std::string_view config_key(gait::Param p);

// The remedies joined by "or" (or why none exists).
[[nodiscard]] std::string describe_remedies(const gait::Violation& v);

// What is broken, where and when, then the remedies.
[[nodiscard]] std::string describe(const gait::Violation& v);

}  // namespace snake3::config
