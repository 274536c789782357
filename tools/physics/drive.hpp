#pragma once
// Drives the physics world from the gait's trajectory, the way the firmware does (goals at the
// loop rate, the servo law in between), and records what the comparisons need.
#include <array>
#include <vector>

#include "snake3/gait/trajectory.hpp"
#include "snake3/physics/from_config.hpp"
#include "snake3/physics/world.hpp"

namespace snake3::tools {

using JointArray = std::array<double, gait::kMaxJoints>;

struct Trace {
  int joints = 0;
  double sample_dt_s = 0.0;
  std::vector<double> t_s, com_x_m, com_z_m;
  std::vector<JointArray> torque_nm;  // motor torque at each sample
  std::vector<JointArray> phi_rad;    // joint angle at each sample
  std::vector<JointArray> goal_rad;   // goal the servo held at each sample
};

struct DriveOptions {
  double duration_s = 20.0;
  double goal_rate_hz = 100.0;  // the firmware's loop rate: goals are held between ticks
  double sample_hz = 1000.0;    // recording rate (impacts last a few ms)
};

// Runs one gait on a fresh world. Errors are the physics model's.
[[nodiscard]] Result<Trace, sim::physics::PhysicsError> drive(const sim::physics::PhysicsInputs& p,
                                                              const gait::RobotParams& robot,
                                                              const gait::GaitParams& gait,
                                                              const DriveOptions& o);

// Forward CoM speed (m/s, + = head first) over whole wave periods after the start ramp and one
// period of settling; NaN if the run is too short for one period.
[[nodiscard]] double forward_speed(const Trace& tr, double start_s, double period_s);

struct JointStats {
  double peak_nm = 0.0;         // max |tau|
  double rms_nm = 0.0;          // RMS of tau
  double peak_rate_nmps = 0.0;  // max |d tau / dt| between samples
  double p99_rate_nmps = 0.0;   // its 99th percentile: impacts without the single worst
};
[[nodiscard]] JointStats joint_stats(const Trace& tr, int joint, double from_s);

}  // namespace snake3::tools
