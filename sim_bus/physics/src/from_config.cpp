#include "snake3/physics/from_config.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "snake3/config/gait_params.hpp"

namespace snake3::sim::physics {

Result<PhysicsInputs, config::ConfigError> from_config(const config::Config& c, double timestep_s) {
  auto g = config::to_gait(c);
  if (!g) return fail(g.error());
  const gait::RobotParams& r = g.value().robot;
  PhysicsInputs p;
  p.body.link_length_m = r.link_length_m;
  p.body.link_mass_kg = r.link_mass_kg;
  p.body.com_offset_m = r.com_offset_m;  // d_i, from the front point (eq. 15)
  p.body.inertia_kgm2 = r.inertia_kgm2;
  p.body.width_m = c.robot.width_m;
  p.body.height_m = c.robot.height_m;
  p.body.joint_axis_height_m = c.robot.joint_axis_height_m;
  p.body.link_end = c.robot.link_end == config::LinkEnd::kFlat ? LinkEnd::kFlat : LinkEnd::kRounded;
  p.world.mu = c.contact.mu;
  p.world.gravity_mps2 = c.contact.gravity_mps2;
  p.world.joint_range_rad = c.limits.joint_range_deg / 2.0 * M_PI / 180.0;
  if (!c.terrain.empty()) {
    // The terrain as floor blocks (x = distance ahead of the head's start) over a trench bottom
    // deeper than the robot is tall below the lowest floor, so a link that drops into a gap is
    // seen (World::touches_bottom).
    double x = -50.0, level = 0.0, lowest = 0.0;
    for (const auto& f : c.terrain) {
      if (f.at_m > x) p.world.floor_boxes.push_back({x, f.at_m, level});
      if (f.kind == config::TerrainFeatureConfig::Kind::kGap) {
        x = f.at_m + f.size_m;
      } else {
        level += f.size_m;
        x = f.at_m;
      }
      lowest = std::min(lowest, level);
    }
    p.world.floor_boxes.push_back({x, 50.0, level});
    p.world.trench_bottom_z_m = lowest - std::max(0.1, 2.0 * c.robot.height_m);
  }
  if (timestep_s > 0.0) {
    p.world.timestep_s = timestep_s;
    p.world.contact_timeconst_s = std::max(p.world.contact_timeconst_s, 2.0 * timestep_s);
  }
  // The stall torque is the limit the planner uses; the no-load speed stays the AX-12's
  // (limits.max_joint_speed_dps is what the planner allows, not what the motor can do).
  p.motor.stall_torque_nm = c.limits.max_torque_nm;
  if (auto why = validate(p.body, p.world); !why.empty()) {
    config::ConfigError e;
    e.kind = config::ConfigError::Kind::kBadValue;
    e.file = c.source;
    e.key = "robot";
    e.message = "physics model: " + why;
    return fail(e);
  }
  return p;
}

std::vector<JointServo> joint_servos(const config::Config& c) {
  std::vector<JointServo> out;
  out.reserve(c.servos.size());
  for (const auto& s : c.servos) {
    out.push_back({static_cast<std::uint8_t>(s.id), s.offset, s.direction});
  }
  return out;
}

Result<std::unique_ptr<PhysicsLoadModel>, std::string> make_physics_load_model(
    const config::Config& c, Chain& chain, double timestep_s) {
  auto in = from_config(c, timestep_s);
  if (!in) return fail(in.error().describe());
  auto m = PhysicsLoadModel::create(in.value().body, in.value().world, in.value().motor,
                                    joint_servos(c), chain);
  if (!m) return fail("physics model: " + m.error().message);
  chain.set_load_model(m.value().get());
  return std::move(m).value();
}

}  // namespace snake3::sim::physics
