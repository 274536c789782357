#pragma once
// The physics backend behind the virtual servo bus: a sim::LoadModel that owns the
// MuJoCo world of the worm. Goals written over the (virtual) wire move the simulated body; the
// servos' present position, speed and load come back from the physics.
//
// How it plugs in (the chain's seams, sim_bus/include/snake3/sim/load_model.hpp): the chain's
// servos are built with ServoOptions::external_motion, so their horns move only by the velocity
// back_drive() imposes, while each servo's internal reference still approaches its Goal Position
// at its Moving Speed. Every motion piece of the chain (1..5 ms of simulated time):
//   back_drive(t): each servo's reference, Torque Enable / Torque Limit / compliance margins and
//     slopes / Punch become the AX-12 law's settings in joint coordinates (offset, direction);
//     the world steps in lockstep to t; the velocity that lands each horn exactly on its
//     physical joint angle at t is imposed.
//   loads(t): each servo's load = what its controller demands (N·m, + = CCW): the motor torque
//     while the duty is not saturated, more than the torque limit when it is - so a gait beyond
//     1.5 N·m trips the servo's own Overload alarm, as the AX-12 does when "the load cannot be
//     controlled with the set maximum torque". Present Load encodes it (clamped at 1023).
// The reference read in back_drive() is the one of the previous piece (at most 5 ms old).
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "snake3/core/result.hpp"
#include "snake3/physics/world.hpp"
#include "snake3/sim/chain.hpp"
#include "snake3/sim/load_model.hpp"

namespace snake3::sim::physics {

// Which servo drives which joint: joint j (0-based, joint 1 = head end) is servo `id`, whose
// straight pose is 512 + offset_units and whose position grows with the joint angle when
// direction = +1 (the configuration's servos list).
struct JointServo {
  std::uint8_t id = 1;
  int offset_units = 0;
  int direction = 1;
};

class PhysicsLoadModel final : public LoadModel {
 public:
  // `chain` must outlive the model (the model reads the servos' registers); `servos` has one
  // entry per joint of `body`.
  [[nodiscard]] static Result<std::unique_ptr<PhysicsLoadModel>, PhysicsError> create(
      const BodyParams& body, const WorldParams& world, const MotorParams& motor,
      std::vector<JointServo> servos, Chain& chain);

  void back_drive(hal::Nanos t, std::span<const sim::JointState> chain,
                  std::span<double> velocity_units_per_s) override;
  void loads(hal::Nanos t, std::span<const sim::JointState> chain,
             std::span<double> load_nm) override;

  [[nodiscard]] World& world() { return *world_; }
  // Body CoM now and at the start (m): x forward (head first), z up. com() neither allocates
  // nor throws (snake3 run samples it every tick for the telemetry's com_x_m,com_z_m).
  [[nodiscard]] Vec3 com() { return world_->com(); }
  [[nodiscard]] const Vec3& start_com() const { return start_com_; }
  [[nodiscard]] double time_s() const { return world_->time_s(); }

 private:
  PhysicsLoadModel() = default;
  [[nodiscard]] int joint_of(std::uint8_t id) const;

  std::unique_ptr<World> world_;
  std::vector<JointServo> servos_;
  Chain* chain_ = nullptr;
  Vec3 start_com_;
  hal::Nanos last_t_{0};
  bool started_ = false;
};

}  // namespace snake3::sim::physics
