// The head lift in the loop (docs/terrain.md): the configured maneuvers started on their time,
// the console's lifts and lowerings (runtime_console.cpp) through the same calls, and what the
// servos measure while a lift is held. The tick's part neither allocates nor logs.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "run/runtime.hpp"

namespace snake3::app {

gait::RetargetRefusal Robot::start_lift(double t0_s, int links, double angle_rad, double ramp_s,
                                        const char* source, int index) {
  const gait::RetargetRefusal r = live_.lift_head(t0_s, links, angle_rad, ramp_s);
  if (r != gait::RetargetRefusal::kNone) return r;
  if (summary_.lifts.size() < summary_.lifts.capacity()) {
    LiftSummary l;
    char name[16];
    if (index >= 0) {
      std::snprintf(name, sizeof name, "%s[%d]", source, index);
    } else {
      std::snprintf(name, sizeof name, "%s", source);
    }
    l.source = name;  // fits the string's own buffer: no allocation
    l.links = links;
    l.angle_rad = angle_rad;
    l.start_s = t0_s;
    summary_.lifts.push_back(l);
    lift_index_ = static_cast<int>(summary_.lifts.size()) - 1;
  } else {
    lift_index_ = -1;
  }
  return r;
}

gait::RetargetRefusal Robot::start_lowering(double t0_s, double ramp_s) {
  const gait::RetargetRefusal r = live_.lower_head(t0_s, ramp_s);
  if (r != gait::RetargetRefusal::kNone) return r;
  if (lift_index_ >= 0) {
    auto& l = summary_.lifts[static_cast<std::size_t>(lift_index_)];
    l.lowered = true;
    l.lower_s = t0_s;
  }
  return r;
}

void Robot::run_maneuvers(double period_s) {
  const auto& ms = cfg_.maneuvers;
  // Started on the tick before their time: the blend begins exactly at `at`.
  while (next_maneuver_ < ms.size() && ms[next_maneuver_].at_s <= last_t_s_ + period_s) {
    const auto& m = ms[next_maneuver_];
    const int i = static_cast<int>(next_maneuver_);
    ++next_maneuver_;
    const double t0 = std::max(m.at_s, last_t_s_);
    const gait::RetargetRefusal r =
        m.kind == config::ManeuverConfig::Kind::kLiftHead
            ? start_lift(t0, m.links, m.angle_deg * std::acos(-1.0) / 180.0, m.ramp_s, "maneuvers",
                         i)
            : start_lowering(t0, m.ramp_s);
    if (r != gait::RetargetRefusal::kNone && summary_.maneuver_refused.empty()) {
      // Outside the tick's normal path: a stop ramp refuses a later lift (the string is
      // reserved in plan_gait()).
      char buf[96];
      std::snprintf(
          buf, sizeof buf, "maneuvers[%d] not started at %.2f s: %s", i, t0,
          r == gait::RetargetRefusal::kStopping ? "the run was stopping" : "the loop refused it");
      summary_.maneuver_refused = buf;
    }
  }
}

void Robot::measure_lift() {
  if (lift_index_ < 0) return;
  auto& l = summary_.lifts[static_cast<std::size_t>(lift_index_)];
  const double t = last_t_s_;
  // Held: the lift's blend over and the lowering's not begun.
  const bool in_hold = live_.head_lifted() ? t >= live_.lift_end_s() : t < live_.lift_start_s();
  if (!in_hold || t < l.start_s) return;
  const auto hold = static_cast<std::size_t>(l.links - 1);
  if (!row_.have_feedback[hold]) return;
  const double a = row_.pos_rad[hold];
  if (!l.held) {
    l.held = true;
    l.held_from_s = t;
    l.hold_angle_min_rad = a;
    l.hold_angle_max_rad = a;
  }
  l.held_to_s = t;
  l.hold_angle_min_rad = std::min(l.hold_angle_min_rad, a);
  l.hold_angle_max_rad = std::max(l.hold_angle_max_rad, a);
  for (int j = 0; j < n_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (!row_.have_feedback[k]) continue;
    if (j < l.links - 1)
      l.straight_worst_rad = std::max(l.straight_worst_rad, std::fabs(row_.pos_rad[k]));
    const double load = std::fabs(row_.load_nm[k]);
    if (load > l.peak_load_nm) {
      l.peak_load_nm = load;
      l.peak_joint = j + 1;
    }
  }
}

}  // namespace snake3::app
