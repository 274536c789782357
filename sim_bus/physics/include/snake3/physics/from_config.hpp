#pragma once
// The physics model from the project's configuration: the same file, hence the same numbers, the
// gait and its Lagrange model use (robot.*, contact.*, limits.joint_range_deg). Conventions are
// taken through config's own conversion to the gait library (snake3/config/gait_params.hpp), so the
// CoM offset reference (rear joint in the YAML, front point in the model) is converted in one
// place only.
#include <memory>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "snake3/hal/result.hpp"
#include "snake3/physics/model.hpp"
#include "snake3/physics/physics_load_model.hpp"
#include "snake3/physics/servo_model.hpp"
#include "snake3/sim/chain.hpp"

namespace snake3::sim::physics {

struct PhysicsInputs {
  BodyParams body;
  WorldParams world;
  MotorParams motor;
};

// Physics parameters of a validated configuration; `timestep_s` overrides the default step
// when > 0. An error is config's own (naming the key).
[[nodiscard]] Result<PhysicsInputs, config::ConfigError> from_config(const config::Config& c,
                                                                     double timestep_s = 0.0);

// Which servo drives which joint, from c.servos (joint 1, the head end, first).
[[nodiscard]] std::vector<JointServo> joint_servos(const config::Config& c);

// The physics-backed bus of `c`: the MuJoCo body of c.robot, c.contact and c.limits behind
// `chain`, its servos mapped by c.servos, installed as the chain's load model. `chain` must have
// been built with ServoOptions::external_motion (the body moves the horns) and must outlive the
// returned model. The one place that assembles it: dxl-sim --physics and `snake3 run --sim`
// with sim.backend: physics both call this. The error is a sentence naming the key or the
// model's complaint.
[[nodiscard]] Result<std::unique_ptr<PhysicsLoadModel>, std::string> make_physics_load_model(
    const config::Config& c, Chain& chain, double timestep_s = 0.0);

}  // namespace snake3::sim::physics
