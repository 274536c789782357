#pragma once
// The FUM Snake-3 as the physics tests and benchmarks drive it without the firmware: nine
// uniform links of configs/fum-snake3.yaml and its gait, run without end.
#include "snake3/gait/params.hpp"

namespace snake3::sim::physics::fum_body {

inline constexpr int kLinks = 9;
inline constexpr double kLinkLength = 0.0744444444;  // m
inline constexpr double kLinkMass = 0.155555556;     // kg

// The shipped gait (continuous, 30° winding, two waves at 5 cm/s, 2 s ramp), no end.
inline gait::GaitParams fum_gait() {
  gait::GaitParams g;
  g.alpha_rad = 0.5236;
  g.kn = 2.0;
  g.profile = gait::Profile::kContinuous;
  g.duration_s = 0.0;
  g.wave_speed_mps = 0.05;
  g.ramp_s = 2.0;
  return g;
}

// One wave with a large winding angle: it lifts half the body as a cantilever, and the
// planner's Lagrange torques exceed the AX-12's 1.5 N·m (gait/ refuses it).
inline gait::GaitParams beyond_torque_gait() {
  gait::GaitParams g = fum_gait();
  g.kn = 1.0;
  g.alpha_rad = 1.4;
  return g;
}

}  // namespace snake3::sim::physics::fum_body
