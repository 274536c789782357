#pragma once
// The physics model from the project's configuration: the same file, hence the same numbers, the
// gait and its Lagrange model use (robot.*, contact.*, limits.joint_range_deg). Conventions are
// taken through config's own conversion to the gait library (config/gait_params.hpp), so the
// CoM offset reference (rear joint in the YAML, front point in the model) is converted in one
// place only.
#include "config/config.hpp"
#include "snake3/core/result.hpp"
#include "snake3/physics/model.hpp"
#include "snake3/physics/servo_model.hpp"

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

}  // namespace snake3::sim::physics
