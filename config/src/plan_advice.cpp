#include "snake3/config/plan_advice.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace snake3::config {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string remedy_text(const gait::Remedy& r) {
  const std::string key(config_key(r.param));
  switch (r.param) {
    case gait::Param::kKn:
      return "raise " + key + " to " + fmt("%g", r.value) +
             " (at least two supports under the CoM, section 6.2)";
    case gait::Param::kAlpha:
      return "reduce " + key + " below " + fmt("%.3f", r.value) + " rad";
    case gait::Param::kWaveSpeed:
      return "slow the wave (" + key + " below " + fmt("%.4g", r.value) + " m/s)";
    case gait::Param::kAccel:
      return "slow the wave (" + key + " below " + fmt("%.4g", r.value) + " m/s^2)";
    case gait::Param::kRamp:
      return "lengthen " + key + " above " + fmt("%.3f", r.value) + " s";
    case gait::Param::kJointRange:
    case gait::Param::kMaxTorque:
      break;
  }
  const char* how = r.bound == gait::Remedy::Bound::kBelow   ? " below "
                    : r.bound == gait::Remedy::Bound::kAbove ? " above "
                                                             : " to ";
  return "set " + key + how + fmt("%g", r.value);
}

}  // namespace

std::string_view config_key(gait::Param p) {
  switch (p) {
    case gait::Param::kAlpha:
      return "gait.alpha";
    case gait::Param::kKn:
      return "gait.kn";
    case gait::Param::kWaveSpeed:
      return "gait.wave_speed";
    case gait::Param::kAccel:
      return "gait.accel";
    case gait::Param::kRamp:
      return "gait.ramp";
    case gait::Param::kJointRange:
      return "limits.joint_range_deg";
    case gait::Param::kMaxTorque:
      return "limits.max_torque_nm";
  }
  return "?";
}

std::string describe_remedies(const gait::Violation& v) {
  std::string fix;
  for (const gait::Remedy& r : v.remedies) {
    fix += fix.empty() ? remedy_text(r) : " or " + remedy_text(r);
  }
  const std::string alpha(config_key(gait::Param::kAlpha));
  if (fix.empty()) {
    fix = "no smaller " + alpha + " or slower wave fixes it";
    if (v.kind == gait::Violation::Kind::kJointTorque) {
      fix +=
          ": raise " + std::string(config_key(gait::Param::kMaxTorque)) + " or lighten the links";
    }
  } else if (v.gravity_bound) {
    fix += " (slowing the wave does not help: the load is mostly gravity)";
  }
  return fix;
}

std::string describe(const gait::Violation& v) {
  using Kind = gait::Violation::Kind;
  const std::string at = " at t = " + fmt("%.2f", v.t_s) + " s";
  const std::string joint = "joint " + std::to_string(v.joint);
  const std::string fix = describe_remedies(v);
  switch (v.kind) {
    case Kind::kJointRange:
      return joint + " bends " + fmt("%.1f", v.value * kDeg) + "°" + at + " > " +
             fmt("%.1f", v.limit * kDeg) + "° (half of " +
             std::string(config_key(gait::Param::kJointRange)) + "); " + fix;
    case Kind::kJointSpeed:
      return joint + " turns at " + fmt("%.1f", v.value * kDeg) + "°/s" + at + " > " +
             fmt("%.1f", v.limit * kDeg) + "°/s; " + fix;
    case Kind::kJointTorque:
      return joint + " needs " + fmt("%.2f", v.value) + " N·m" + at + " > " + fmt("%.2f", v.limit) +
             " N·m; " + fix;
    case Kind::kStability:
      return "static stability lost" + at +
             ": the CoM left the span of its outermost supports and the body tips; " + fix;
    case Kind::kUnchecked:
      switch (v.unchecked) {
        case gait::Violation::Unchecked::kCancelled:
          return "planning stopped by a signal before the gait was verified";
        case gait::Violation::Unchecked::kTooManySamples:
          return "the planner cannot verify this gait: its check needs " +
                 (std::isfinite(v.value) ? fmt("%.3g", v.value) : std::string("unboundedly many")) +
                 " samples, more than the " + fmt("%.0f", v.limit) +
                 " it evaluates (the step follows the wave period); lower " +
                 std::string(config_key(gait::Param::kKn)) + " or the wave's speed (" +
                 std::string(config_key(gait::Param::kWaveSpeed)) + ", " +
                 std::string(config_key(gait::Param::kAccel)) + "), or shorten gait.duration";
        case gait::Violation::Unchecked::kNoSamples:
        case gait::Violation::Unchecked::kNone:
          break;
      }
      return "the planner checked no sample of this gait, so nothing was verified; check "
             "gait.kn, gait.wave_speed, gait.ramp and gait.duration";
  }
  return fix;
}

}  // namespace snake3::config
