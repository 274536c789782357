#include "snake3/config/gait_params.hpp"

#include <cstddef>

namespace snake3::config {

gait::RobotParams to_gait(const RobotConfig& r) {
  gait::RobotParams p;
  p.links = r.links;
  p.link_length_m = r.link_length_m;
  p.link_mass_kg = r.link_mass_kg;
  p.inertia_kgm2 = r.inertia_kgm2;
  p.com_offset_m.resize(r.com_offset_m.size());
  for (std::size_t i = 0; i < r.com_offset_m.size(); ++i) {
    // YAML: from the rear joint; gait (eq. 15): from the front point P_i.
    p.com_offset_m[i] = r.link_length_m[i] - r.com_offset_m[i];
  }
  return p;
}

gait::GaitParams to_gait(const GaitConfig& g) {
  gait::GaitParams p;
  p.alpha_rad = g.alpha_rad;
  p.kn = g.kn;
  p.body_length_m = g.body_length_m;
  p.profile = g.profile == Profile::kPaper ? gait::Profile::kPaper : gait::Profile::kContinuous;
  p.duration_s = g.duration_s;
  p.accel_mps2 = g.accel_mps2;
  p.wave_speed_mps = g.wave_speed_mps;
  p.ramp_s = g.ramp_s;
  return p;
}

gait::ContactParams to_gait(const ContactConfig& c) {
  gait::ContactParams p;
  p.mu = c.mu;
  p.gravity_mps2 = c.gravity_mps2;
  p.rule = c.support_rule == SupportRule::kOutermost ? gait::SupportRule::kOutermost
                                                     : gait::SupportRule::kMinimumNorm;
  p.touch_tolerance_m = c.touch_tolerance_m;
  return p;
}

gait::Limits to_gait(const LimitsConfig& l) {
  gait::Limits p;
  p.joint_range_deg = l.joint_range_deg;
  p.max_joint_speed_dps = l.max_joint_speed_dps;
  p.max_torque_nm = l.max_torque_nm;
  p.torque_margin = l.torque_margin;
  p.check_stability = l.check_stability;
  return p;
}

Result<GaitInputs, ConfigError> to_gait(const Config& c) {
  GaitInputs in{to_gait(c.robot), to_gait(c.gait), to_gait(c.contact), to_gait(c.limits)};
  // validate() and the ranges of a real snake (the loader checks them under the key first).
  auto problem = gait::validate_ranges(in.robot, in.gait);
  if (!problem) problem = gait::validate(in.contact);
  if (!problem) problem = gait::validate(in.limits);
  if (problem) {
    ConfigError e;
    e.kind = ConfigError::Kind::kBadValue;
    e.file = c.source;
    // The gait library's messages start with the dotted key ("gait.kn must be > 0").
    e.key = problem->substr(0, problem->find(' '));
    e.message = "refused by the gait library: " + *problem;
    return fail(e);
  }
  return in;
}

}  // namespace snake3::config
