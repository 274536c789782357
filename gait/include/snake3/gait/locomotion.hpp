#pragma once
// Inverse dynamics along a gait (paper sections 4.1, 4.2.2 and 6.2, made well-posed): a
// deterministic stepping object that turns the body shape (phi, phi', phi'' from a Trajectory)
// into the body's pose, the ground forces and the joint torques, one sample at a time.
//
// Why not eqs. 47-48 integrated as printed: the paper integrates theta_1 and r_b from eq. 47-48
// with the normal forces of eqs. 29-30, but eq. 30 is the z_b row of eq. 45 itself, so the
// vertical motion is left undetermined and the body drifts through (or off) the ground. Here the
// contact closes the problem (docs/paper-corrections.md, C18; the split over three supports, C19):
//  - Pose: the body rests on the ground with its lowest points: the edge of the convex hull of
//    its points P_1..P_{n+1} (eq. 9 plus the tail tip) under which the CoM lies (static
//    stability, section 6.2); theta_1 and z_b follow from the shape, theta_1' , theta_1'', z_b',
//    z_b'' from the two supports' zero vertical velocity and acceleration. The previous support
//    pair is kept while it still carries the CoM; if the CoM leaves it the body tips onto the next
//    edge (`tipped`: static stability lost).
//  - Friction (eq. 28) with sticking: one support may stick (zero horizontal velocity, friction
//    within mu N, which fixes x_b'); the others slide with f = -mu sign(v) N. If no support can
//    stick, all slide and x_b'' comes from the x_b row of eq. 40, integrated with dt.
//  - Ground forces from the three rigid-body rows of eq. 40 (x_b, z_b and the sum of the theta
//    rows, where the joint torques cancel), then the joint torques from the theta rows (eq. 40
//    with B = [D; 0] inverted by a running sum). With three or more touching points the split is
//    chosen by ContactParams::rule.
// The result satisfies eq. 40 (and eq. 48) exactly; test_locomotion checks it against the
// Newton-Euler recursion and the energy balance.
#include "snake3/gait/model.hpp"
#include "snake3/gait/params.hpp"
#include "snake3/gait/trajectory.hpp"

namespace snake3::gait {

struct BodySample {
  double t_s = 0;
  BodyState q;         // theta, x_b, z_b with first and second derivatives
  BodyKinematics kin;  // points, link CoMs, body CoM
  int joints = 0;
  std::array<double, kMaxJoints> tau_nm{};  // index k = our joint k+1
  ContactForces contact;                    // the load-carrying points (0-based point index)
  int touching = 0;                         // points within touch_tolerance_m of the ground
  int support_left = -1;                    // outermost supports (0-based points, left = low x)
  int support_right = -1;
  int stick_point = -1;            // the sticking support, -1 when every support slides
  double stability_margin_m = 0;   // distance of the CoM inside the outermost supports
  bool tipped = false;             // the CoM left the previous supports (static instability)
  double min_normal_n = 0;         // smallest normal force (< 0: a support would lift off)
  double friction_power_w = 0;     // sum f v over the supports (<= 0)
  double balance_residual_nm = 0;  // sum of the theta rows after the solve (~ 0)
};

class Locomotion {
 public:
  Locomotion(const RobotParams& robot, const ContactParams& contact);

  // Start over: head tip at x = x_b0_m; the first pose is the stable resting edge nearest to
  // theta_1 = theta1_hint_rad (0: body along +x, the paper's frame).
  void reset(double x_b0_m = 0, double theta1_hint_rad = 0);

  // One sample at shape.t_s; dt_s is the time since the previous step (integrates x_b when all
  // supports slide; ignored on the first step).
  void step(const JointSample& shape, double dt_s, BodySample& out);

  [[nodiscard]] const BodyModel& model() const { return model_; }

 private:
  struct Solve {
    bool ok = false;
    double w = 0;  // stick: the sticking friction; slide: x_b''
    std::array<double, kMaxPoints> n{};
  };
  Solve solve_forces(int stick, const std::array<double, kMaxPoints>& sigma, double ddxb);

  BodyModel model_;
  ContactParams contact_;
  int n_;
  // State carried between steps.
  bool started_ = false;
  double x0_ = 0;
  double hint_ = 0;
  double xb_ = 0, dxb_ = 0, ddxb_ = 0;
  int anchor_ = -1;
  double anchor_x_ = 0;
  int prev_left_ = -1, prev_right_ = -1;
  // Scratch, sized at construction (no allocation per step).
  LagrangeTerms terms_;
  BodyState q_;
  int load_count_ = 0;
  std::array<int, kMaxPoints> load_{};
  VecQ iq_;                                 // M q'' + H + G with x_b'' = 0
  std::array<double, kMaxPoints> arm_x_{};  // x_p - x_b
  std::array<double, kMaxPoints> arm_z_{};  // z_p - z_b
};

}  // namespace snake3::gait
