#pragma once
// The robots and gaits the gait/ tests and benchmarks share: the paper's Table 1 study robot
// and gait (16 uniform links of 0.1 m and 0.1 kg, the eq. 49 profile), and the FUM Snake-3
// (9 links, 0.670 m and 1.4 kg in all) with the continuous profile the firmware runs.
#include <numbers>

#include "snake3/gait/params.hpp"

namespace snake3::gait::testing {

inline RobotParams table1_robot() {
  return RobotParams::uniform_rods(16, 0.1, 0.1);
}
inline RobotParams fum_robot() {
  return RobotParams::uniform_rods(9, 0.670 / 9, 1.4 / 9);
}

// Table 1: alpha = 30 deg, K_n = 2, L = 1.6 m, the paper's 20 s profile with a = 0.0625 m/s^2.
inline GaitParams table1_gait() {
  GaitParams g;
  g.alpha_rad = std::numbers::pi / 6;
  g.kn = 2;
  g.body_length_m = 1.6;
  g.profile = Profile::kPaper;
  g.duration_s = 20;
  g.accel_mps2 = 0.0625;
  return g;
}

// The FUM robot's continuous gait: 12 s at 0.05 m/s wave speed with 2 s amplitude ramps.
inline GaitParams fum_gait(double alpha_rad = std::numbers::pi / 6) {
  GaitParams g;
  g.alpha_rad = alpha_rad;
  g.kn = 2;
  g.profile = Profile::kContinuous;
  g.duration_s = 12;
  g.wave_speed_mps = 0.05;
  g.ramp_s = 2;
  return g;
}

}  // namespace snake3::gait::testing
