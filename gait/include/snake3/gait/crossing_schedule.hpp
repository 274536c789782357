#pragma once
// The crossing the loop runs (docs/terrain.md, "The crossing the loop runs"): each joint's part
// of a manoeuvre over the terrain as knots in gait time. A knot is (t, w, pose): w the weight of
// the joint's held pose against the wave (0: the wave, 1: the pose), pose the held angle. Between
// two knots both blend with the quintic smoothstep b(u) (the gait change's), so
//   phi = (1 - w(t)) wave(t) + w(t) pose(t)
// keeps angle, speed and acceleration continuous at every knot; before a joint's first knot and
// after its last it runs the wave (its last knot has w = 0). The schedule is built before the
// crossing starts (crossing_run.hpp) and sampled every tick by LiveGait::sample(): fixed-size,
// trivially copyable, no allocation, no I/O.
#include <array>

#include "snake3/gait/params.hpp"
#include "snake3/gait/trajectory.hpp"

namespace snake3::gait {

// Knots per joint: a gap takes 4 (blend in, hold, blend out), a step 4 to 8.
inline constexpr int kMaxCrossingKnots = 20;

struct CrossingKnot {
  double t_s = 0;
  double w = 0;         // 0..1
  double pose_rad = 0;  // the held angle (our joint numbering, + raises the links ahead)
};

struct JointCrossing {
  int knots = 0;  // [0, knots) valid, t_s increasing
  std::array<CrossingKnot, kMaxCrossingKnots> k{};
};

struct CrossingSchedule {
  int joints = 0;  // 0: no crossing scheduled
  std::array<JointCrossing, kMaxJoints> joint{};
  int features = 0;  // how many terrain features it covers
  [[nodiscard]] bool empty() const { return joints == 0; }
  // The first knot of any joint and the last (the manoeuvre's span; 0, 0 when empty).
  [[nodiscard]] double begin_s() const;
  [[nodiscard]] double end_s() const;
  // Whether joint j (index, our joint j+1) departs from the wave at t_s (its weight > 0).
  [[nodiscard]] double weight(int j, double t_s) const;
  // Adds a knot to joint j; false when it is full or t_s is not after its last knot.
  bool add(int j, double t_s, double w, double pose_rad);
  // Blends the schedule into `out` (the wave's sample at out.t_s): angle, speed and
  // acceleration of phi = (1 - w) g + w p for every joint with knots.
  void apply(JointSample& out) const;
};

// How a crossing is scheduled and checked (crossing_run.hpp).
struct CrossingRunOptions {
  double stride_m = 0;       // head travel per wave cycle on the flat floor (> 0)
  double tolerance = 0.05;   // the estimate's relative error allowed for, [0, 0.9]
  double margin_m = 0.03;    // beyond the tolerance, before and after each feature
  double ramp_s = 1.0;       // each joint's blend into and out of its hold (> 0)
  double lift_deg = 25;      // step: the head's lift
  double gap_lift_deg = 25;  // gap: the head's lift while it reaches across (0: none)
  int lift_links = 1;        // links raised ahead of the lifting joint (gap and step)
  // check: a point over a gap more than this far below its rim is refused. The rest pose's
  // supports are the body's points only (a link lying across a rim's corner is not one), so a
  // rigid pose over a gap may rest pivoted into it where the body lies on the corner: the sag is
  // reported (FeatureCrossing::max_sag_m) and refused only beyond this (default: never).
  double max_sag_m = 1e9;
  double earliest_s = 0;  // no joint may start its blend before this gait time
};

}  // namespace snake3::gait
