#pragma once
// The simple backend's body model (DynamicsLoadModel) from the project's configuration: the same
// file, hence the same numbers, the planner checks a gait with (robot.*, contact.*, servos.*),
// converted through config's own conversion to the gait library (snake3/config/gait_params.hpp),
// as the physics backend's adapter does. A separate target (snake3_sim_dynamics_config) so the
// chain and the model stay free of yaml-cpp and the config types.
#include <memory>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "snake3/core/result.hpp"
#include "snake3/sim/chain.hpp"
#include "snake3/sim/dynamics_load_model.hpp"

namespace snake3::sim {

// Which servo drives which joint, from c.servos (joint 1, the head end, first).
[[nodiscard]] std::vector<ServoJoint> servo_joints(const config::Config& c);

// The body of c.robot on c.contact behind `chain`, its servos mapped by c.servos, installed as
// the chain's load model. `chain` must outlive the returned model's use by it (the chain holds
// a plain pointer). The one place that assembles it: `snake3 <command> --sim` with
// sim.backend: simple and a robot description, and dxl-sim --robot. The error is a sentence
// naming the key.
[[nodiscard]] Result<std::unique_ptr<DynamicsLoadModel>, std::string> make_dynamics_load_model(
    const config::Config& c, Chain& chain);

}  // namespace snake3::sim
