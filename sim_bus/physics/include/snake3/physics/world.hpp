#pragma once
// The physics of the worm: MuJoCo stepping the generated model (model.hpp) at a fixed step, every
// joint driven by the AX-12 law (servo_model.hpp). Deterministic: the state is a function of the
// initial pose and of the goals given at each simulated time, nothing else (single thread, no
// wall clock, no random numbers).
//
// Joint numbering as the rest of the project: joint j (0-based here, j = 0..n-2) is the paper's
// joint j+1, between link j+1 and link j+2, link 1 being the head. Angles are φ (eq. 41), in rad.
#include <memory>
#include <string>
#include <vector>

#include "snake3/core/result.hpp"
#include "snake3/physics/model.hpp"
#include "snake3/physics/servo_model.hpp"

struct mjModel_;
struct mjData_;

namespace snake3::sim::physics {

struct PhysicsError {
  std::string message;
};

struct JointState {
  double angle_rad = 0.0;    // φ
  double speed_radps = 0.0;  // φ̇
  double torque_nm = 0.0;    // what the motor delivers (drive minus back-EMF), + = toward +φ
  double duty = 0.0;         // the servo's commanded duty, [-limit, +limit]
  // The torque the servo's controller asks for (N·m): = torque_nm unless the duty saturates,
  // then more than the servo can give. What the AX-12 judges Overload by.
  double demand_nm = 0.0;
};

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

class World {
 public:
  [[nodiscard]] static Result<std::unique_ptr<World>, PhysicsError> create(
      const BodyParams& body, const WorldParams& world, const MotorParams& motor = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  [[nodiscard]] int joints() const { return joints_; }
  [[nodiscard]] int links() const { return joints_ + 1; }
  [[nodiscard]] double time_s() const;
  [[nodiscard]] double timestep_s() const;
  [[nodiscard]] const std::string& mjcf() const { return mjcf_; }

  // Goal of servo j in joint coordinates (rad). Held until changed (the servo's register).
  void set_goal(int joint, double goal_rad);
  void set_servo(int joint, const ServoSettings& settings);
  [[nodiscard]] const ServoSettings& servo(int joint) const;
  // Sets every goal to the current angle (a servo that is just enabled holds where it is).
  void hold_current();

  // One fixed step. The servo law is evaluated on the state at the start of the step.
  void step();
  // Fixed steps until the simulated time reaches t_s (to within half a step); never backwards.
  // Returns the number of steps taken.
  int step_to(double t_s);

  [[nodiscard]] JointState joint(int joint) const;
  // Largest |torque| any motor delivered over the steps since the last call (N·m): the peak the
  // bus samples would miss between two reads.
  [[nodiscard]] double take_peak_torque(int joint);

  // Mechanical work the motors have done since create() (J): the sum over joints and steps of
  // |torque x joint speed| x step, motoring and braking alike (a servo does not recover energy),
  // the numerator of the cost of transport (`snake3 tune --objective cost-of-transport`).
  [[nodiscard]] double mechanical_work_j() const { return work_j_; }

  // Whole-body CoM (m), world frame: x forward (head-first), z up, floor at z = 0.
  [[nodiscard]] Vec3 com();
  // Absolute pitch of the head link, θ_1 (rad), the paper's sign.
  [[nodiscard]] double head_pitch_rad() const;
  // Number of active contacts (link geoms on the floor) after the last step.
  [[nodiscard]] int contacts() const;
  // Whether a link touches the plane under the terrain (the bottom of a gap) after the last step;
  // false on the flat floor (the plane is the floor there).
  [[nodiscard]] bool touches_bottom() const;
  // Point p of the body's axis line (m, world frame): p = 0 the head's front joint axis (the
  // head tip's), p = 1..links-1 joint p, p = links the tail's rear axis. Neither allocates nor
  // throws.
  [[nodiscard]] Vec3 axis_point(int p);

 private:
  World() = default;
  void apply_servo_law();

  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  std::string mjcf_;
  MotorParams motor_;
  WorldParams world_;
  int joints_ = 0;
  std::vector<int> qpos_adr_, dof_adr_;
  std::vector<double> goal_rad_, torque_nm_, duty_, demand_nm_, peak_nm_;
  std::vector<ServoSettings> servo_;
  bool kinematics_stale_ = true;
  bool terrain_ = false;  // the floor is blocks over a trench bottom
  int bottom_geom_ = -1;
  std::vector<double> link_length_m_;
  void refresh_kinematics();
  double work_j_ = 0.0;
};

}  // namespace snake3::sim::physics
