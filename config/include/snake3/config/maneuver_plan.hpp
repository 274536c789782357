#pragma once
// The head lift (gait/head_lift.hpp) in the configuration's words: a lift checked against the
// configured limits, its refusal naming the limit, the value and the most links this body lifts,
// e.g. "lift_head 5 links at 30 deg: the lifted links touch the floor (lowest 0.000 m, at least
// 0.005 m needed): the body tips onto its head; the most links this body lifts at 30 deg within
// the limits is 4", and the `maneuvers:` schedule planned on the gait it runs on.
#include <optional>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/gait/head_lift.hpp"
#include "snake3/gait/live_gait.hpp"

namespace snake3::config {

// The held pose's check: empty `refusal` when it holds.
struct LiftPlan {
  gait::HeadLiftCheck check;
  std::optional<gait::Violation> blend;  // the blend's joint range / speed
  std::optional<std::string> refusal;
  std::string line;  // "lift_head 2 links at 30 deg: holds, 0.197 N·m at joint 2 ..."
};

// The lift of `links` links by `angle_deg` over `ramp_s` starting at t0_s on `gait` (a copy: the
// blend is checked on it). `gait` may be in any state the loop's is.
[[nodiscard]] LiftPlan plan_lift(const GaitInputs& in, gait::LiveGait gait, double t0_s, int links,
                                 double angle_deg, double ramp_s);

// "joint range", "joint speed" ... of a blend's violation, with value and limit.
[[nodiscard]] std::string describe_blend(const gait::Violation& v);

// What the refusal of a lift or a lowering by LiveGait means ("the head is lifted already").
[[nodiscard]] std::string describe(gait::RetargetRefusal r);

// Every lift of cfg.maneuvers checked on the configured gait (each lowering's blend too); the
// first refusal, prefixed "maneuvers[i].lift_head: ", and one line per entry.
struct ManeuverPlan {
  std::optional<std::string> refusal;
  bool refusal_is_torque = false;  // only --no-plan-check lets a torque refusal through
  std::vector<std::string> lines;
  // What was planned for each entry of cfg.maneuvers, in order (`snake3 plan` reports them).
  struct Entry {
    ManeuverConfig m;
    std::optional<LiftPlan> lift;                                // lift_head: its check
    gait::RetargetRefusal lower = gait::RetargetRefusal::kNone;  // lower_head: taken by the gait?
    std::optional<gait::Violation> lower_blend;  // lower_head: its blend's violation
    std::optional<std::string> refusal;          // this entry's, without its key
  };
  std::vector<Entry> entries;
};
[[nodiscard]] ManeuverPlan plan_maneuvers(const GaitInputs& in, const Config& cfg);

}  // namespace snake3::config
