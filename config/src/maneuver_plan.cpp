#include "snake3/config/maneuver_plan.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace snake3::config {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

std::string fmt(const char* f, double v) {
  if (std::abs(v) < 5e-7) v = 0;  // no "-0.000"
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string what(const gait::HeadLiftCheck& c, const gait::Limits& lim) {
  using L = gait::HeadLiftCheck::Limit;
  switch (c.limit) {
    case L::kNone:
      return "holds";
    case L::kLinks:
      return "links must be 1.." + std::to_string(static_cast<int>(c.limit_value)) + ", got " +
             std::to_string(c.links);
    case L::kAngle:
      return "the angle must be a number > 0 deg";
    case L::kJointRange:
      return "joint range at joint " + std::to_string(c.joint) + ": " +
             fmt("%.1f", c.value * kDeg) + " deg beyond the " + fmt("%.1f", c.limit_value * kDeg) +
             " deg (half of limits.joint_range_deg)";
    case L::kJointTorque:
      return "joint torque at joint " + std::to_string(c.joint) + ": " + fmt("%.3f", c.value) +
             " N·m beyond the usable " + fmt("%.2f", lim.usable_torque_nm()) + " N·m";
    case L::kStability:
      return "static stability lost: the CoM " + fmt("%.3f", -c.value) + " m outside its supports";
    case L::kClearance:
      return "clearance: the lifted links reach down to " + fmt("%.3f", c.value) + " m (at least " +
             fmt("%.3f", c.limit_value) + " m needed): the body tips forward onto its head";
  }
  return "?";
}

}  // namespace

std::string describe_blend(const gait::Violation& v) {
  const bool range = v.kind == gait::Violation::Kind::kJointRange;
  const char* unit = range ? " deg" : " deg/s";
  return std::string(range ? "joint range" : "joint speed") + " at joint " +
         std::to_string(v.joint) + " during the blend: " + fmt("%.1f", v.value * kDeg) + unit +
         " beyond " + fmt("%.1f", v.limit * kDeg) + unit + " at " + fmt("%.2f", v.t_s) +
         " s (a longer ramp blends it slower)";
}

std::string describe(gait::RetargetRefusal r) {
  using R = gait::RetargetRefusal;
  switch (r) {
    case R::kNone:
      return "accepted";
    case R::kPaperProfile:
      return "the paper profile's wave cannot be changed";
    case R::kBlending:
      return "the previous gait change is still blending";
    case R::kInPast:
      return "it would start before the current change";
    case R::kStopping:
      return "the run is stopping";
    case R::kBadParams:
      return "bad parameters (links, angle and ramp must be finite and > 0)";
    case R::kLiftBlending:
      return "the previous lift or lowering is still blending";
    case R::kLifted:
      return "the head is lifted already (lower it first)";
    case R::kNotLifted:
      return "the head is not lifted";
    case R::kCrossing:
      return "a crossing is under way (its timing is the wave's)";
  }
  return "?";
}

LiftPlan plan_lift(const GaitInputs& in, gait::LiveGait gait, double t0_s, int links,
                   double angle_deg, double ramp_s) {
  LiftPlan out;
  const double angle = angle_deg / kDeg;
  out.check = gait::check_head_lift(in.robot, in.contact, in.limits, links, angle);
  const std::string name =
      "lift_head " + std::to_string(links) + " links at " + fmt("%.0f", angle_deg) + " deg";
  const std::string most = "; the most links this body lifts at " + fmt("%.0f", angle_deg) +
                           " deg within the limits is " + std::to_string(out.check.most_links);
  if (!out.check.ok()) {
    out.refusal = name + ": " + what(out.check, in.limits) + most;
    out.line = name + ": REFUSED";
    return out;
  }
  if (gait.lift_head(t0_s, links, angle, ramp_s) == gait::RetargetRefusal::kNone) {
    out.blend = gait::check_lift_blend(gait, in.limits);
    if (out.blend) out.refusal = name + ": " + describe_blend(*out.blend);
  }
  out.line = name + ": " + (out.refusal ? "REFUSED" : "holds") + ", " +
             fmt("%.3f", out.check.holding_torque_nm) + " N·m at joint " + std::to_string(links) +
             " (peak " + fmt("%.3f", out.check.peak_torque_nm) + " N·m at joint " +
             std::to_string(out.check.joint) + ", usable " +
             fmt("%.2f", in.limits.usable_torque_nm()) + "), head tip " +
             fmt("%.3f", out.check.head_clear_m) + " m and the lifted links at least " +
             fmt("%.3f", out.check.lowest_lifted_m) + " m clear, CoM margin " +
             fmt("%.3f", out.check.stability_margin_m) + " m" + most;
  return out;
}

ManeuverPlan plan_maneuvers(const GaitInputs& in, const Config& cfg) {
  ManeuverPlan out;
  gait::LiveGait gait(in.robot, in.gait);
  for (std::size_t i = 0; i < cfg.maneuvers.size(); ++i) {
    const ManeuverConfig& m = cfg.maneuvers[i];
    const std::string key = "maneuvers[" + std::to_string(i) + "].";
    if (m.kind == ManeuverConfig::Kind::kLiftHead) {
      const LiftPlan lp = plan_lift(in, gait, m.at_s, m.links, m.angle_deg, m.ramp_s);
      out.lines.push_back(key + lp.line);
      out.entries.push_back({m, lp, gait::RetargetRefusal::kNone, std::nullopt, lp.refusal});
      if (lp.refusal && !out.refusal) {
        out.refusal = key + *lp.refusal;
        out.refusal_is_torque = lp.check.limit == gait::HeadLiftCheck::Limit::kJointTorque;
      }
      (void)gait.lift_head(m.at_s, m.links, m.angle_deg / kDeg, m.ramp_s);
    } else {
      const gait::RetargetRefusal r = gait.lower_head(m.at_s, m.ramp_s);
      std::string line = key + "lower_head at " + fmt("%.2f", m.at_s) + " s";
      out.entries.push_back({m, std::nullopt, r, std::nullopt, std::nullopt});
      if (r == gait::RetargetRefusal::kNone) {
        if (const auto v = gait::check_lift_blend(gait, in.limits)) {
          line += ": REFUSED";
          out.entries.back().lower_blend = v;
          out.entries.back().refusal = "lower_head: " + describe_blend(*v);
          if (!out.refusal) out.refusal = key + "lower_head: " + describe_blend(*v);
        } else {
          line += ": back into the wave by " + fmt("%.2f", m.at_s + m.ramp_s) + " s";
        }
      }
      out.lines.push_back(line);
    }
  }
  return out;
}

}  // namespace snake3::config
