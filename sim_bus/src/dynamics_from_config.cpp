#include "snake3/sim/dynamics_from_config.hpp"

#include <cstddef>
#include <set>
#include <utility>

#include "snake3/config/gait_params.hpp"

namespace snake3::sim {

std::vector<ServoJoint> servo_joints(const config::Config& c) {
  std::vector<ServoJoint> out;
  out.reserve(c.servos.size());
  for (const auto& s : c.servos) {
    out.push_back({static_cast<std::uint8_t>(s.id), s.offset, s.direction});
  }
  return out;
}

Result<std::unique_ptr<DynamicsLoadModel>, std::string> make_dynamics_load_model(
    const config::Config& c, Chain& chain) {
  auto g = config::to_gait(c);
  if (!g) return fail(g.error().describe());
  auto servos = servo_joints(c);
  // The configuration's own validation already holds these; the model relies on them.
  if (static_cast<int>(servos.size()) != c.robot.links - 1) {
    return fail("servos: one servo per joint: " + std::to_string(c.robot.links - 1) + " joints, " +
                std::to_string(servos.size()) + " servos");
  }
  std::set<int> ids;
  for (std::size_t j = 0; j < servos.size(); ++j) {
    if (servos[j].direction != 1 && servos[j].direction != -1) {
      return fail("servos[" + std::to_string(j) + "].direction: must be +1 or -1");
    }
    if (!ids.insert(servos[j].id).second) {
      return fail("servos[" + std::to_string(j) + "].id: " + std::to_string(servos[j].id) +
                  " is used twice");
    }
  }
  auto m =
      std::make_unique<DynamicsLoadModel>(g.value().robot, g.value().contact, std::move(servos));
  chain.set_load_model(m.get());
  return m;
}

}  // namespace snake3::sim
