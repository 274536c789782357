#pragma once
// The simple backend's body: a LoadModel whose loads are the joint torques the planner's own
// inverse dynamics (gait::Locomotion, the function `snake3 plan` checks every sample with) gives
// for the chain's present state, plus SimpleLoadModel's servo-lag and viscous terms:
//
//   load_i = direction_j · tau_j(phi, phi', phi'')                      (the body on the servo)
//          + stall · (reference_i - position_i) / compliance_slope_i    (the servo's own lag)
//          + viscous · omega_i                                          (gear friction)
//
// so a gait that needs more than the AX-12's torque limit overloads the virtual servos (as on the
// physics backend and the real robot), and a blocked servo still stalls into Overload.
//
// State, from the servos alone (the chain's JointState, every motion piece):
//  - phi_j = direction_j · (position - 512 - offset_j) · rad/unit: the configuration's servo
//    mapping (servos[j].offset, servos[j].direction), as the firmware's JointMap writes goals and
//    the physics backend reads its joints. A joint whose servo is not on the chain is straight.
//  - phi'_j and phi''_j from the servo's velocity through two first-order low-pass stages
//    (time constant filter_s each, backward Euler: stable for any step): phi' is the second
//    stage, phi'' its finite difference. The virtual AX-12 moves at a constant Moving Speed and
//    stops at each goal, so its raw velocity is a square wave at the loop rate; its raw
//    difference would be impulses of hundreds of rad/s² per goal. The filter keeps the gait's
//    own rates (a wave period of seconds) and lags them by ~2·filter_s.
// What the joints cannot tell - the body's pose and rigid-body motion (theta_1, x_b, z_b and
// their rates) - is the planner's own rule, not a measurement: the body rests on the edge of the
// convex hull of its points under its CoM (it tips onto the next edge when the CoM leaves it; it
// never bounces or flies), the two supports do not move vertically (which gives theta_1' and
// theta_1'', z_b' and z_b'' from the joint rates), one support sticks when friction allows
// (x_b'' from it) or all slide, and three or more touching points share the load by
// contact.support_rule. So the loads are those the planner predicts for the motion the servos
// actually make, including their lag behind the plan and anything the gait does not plan
// (approach, stops, a stuck servo's frozen joint). Where two supports could both stick (the
// friction is statically indeterminate) the one that stuck before keeps sticking, as in the
// planner; a run may reach that switch a step apart from the plan's samples and stick at the
// other end, which moves the shipped gait's peaks at joints 2 and 7 by about 0.15 N·m.
//
// Torque off: the servo delivers nothing (load 0; the body is still computed as if the joint held,
// the model has no limp joint). A servo whose ID is not in the mapping gets SimpleLoadModel's
// terms only. A pose with no resting edge (a degenerate shape) keeps the last finite torques.
//
// Cost: the body is re-solved at most every min_update of simulated time (the chain's lazy
// motion step is 1 ms; its motion pieces are up to 5 ms); the lag and friction terms every call.
// Allocation-free after construction (fixed-capacity state, gait's fixed-max Eigen storage).
#include <array>
#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

#include "snake3/gait/locomotion.hpp"
#include "snake3/gait/params.hpp"
#include "snake3/gait/trajectory.hpp"
#include "snake3/sim/load_model.hpp"

namespace snake3::sim {

// Joint j (0-based, joint 1 = head end) is servo `id`; its straight pose is 512 + offset_units
// and its position grows with the joint angle when direction = +1.
struct ServoJoint {
  std::uint8_t id = 1;
  int offset_units = 0;
  int direction = 1;
};

class DynamicsLoadModel final : public LoadModel {
 public:
  struct Params {
    double viscous_nm_per_radps = SimpleLoadModel::Params{}.viscous_nm_per_radps;
    double filter_s = 0.05;  // each of the two velocity low-pass stages
    hal::Nanos min_update = std::chrono::milliseconds(1);
  };

  // Preconditions (checked by make_dynamics_load_model, or the caller): gait::validate(robot)
  // and gait::validate(contact) are empty, servos has robot.links - 1 entries with direction
  // ±1 and distinct IDs. Everything is allocated here.
  DynamicsLoadModel(const gait::RobotParams& robot, const gait::ContactParams& contact,
                    std::vector<ServoJoint> servos, Params p);
  DynamicsLoadModel(const gait::RobotParams& robot, const gait::ContactParams& contact,
                    std::vector<ServoJoint> servos)
      : DynamicsLoadModel(robot, contact, std::move(servos), Params{}) {}

  void loads(hal::Nanos t, std::span<const JointState> chain, std::span<double> load_nm) override;

  // The body as last solved (the planner's BodySample: pose, supports, joint torques tau_nm in
  // joint coordinates, + = phi grows); valid once loads() has run.
  [[nodiscard]] const gait::BodySample& body() const { return body_; }
  // The shape the last solve used (phi, filtered phi', phi'').
  [[nodiscard]] const gait::JointSample& shape() const { return shape_; }
  [[nodiscard]] int joints() const { return joints_; }

 private:
  void solve(std::span<const JointState> chain, double dt_s);

  Params p_;
  int joints_;
  std::vector<ServoJoint> servos_;
  std::array<std::int16_t, 256> joint_of_id_{};  // -1: not a joint's servo
  gait::Locomotion loco_;
  gait::JointSample shape_;
  gait::BodySample body_;
  std::array<double, gait::kMaxJoints> tau_nm_{};  // last finite torques (joint coordinates)
  // Velocity filter state per joint (rad/s): first and second stage.
  std::array<double, gait::kMaxJoints> v1_{}, v2_{};
  std::array<double, gait::kMaxJoints> acc_{};  // d(v2)/dt (rad/s²)
  bool started_ = false;
  bool solved_ = false;
  hal::Nanos last_t_{0};      // last loads() call
  hal::Nanos last_solve_{0};  // last body solve
};

}  // namespace snake3::sim
