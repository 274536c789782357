#include "snake3/gait/head_lift.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "snake3/gait/model.hpp"
#include "snake3/gait/terrain.hpp"

namespace snake3::gait {
namespace {

HeadLiftCheck check_one(const BodyModel& model, const RobotParams& robot,
                        const ContactParams& contact, const Limits& limits, int links,
                        double angle_rad) {
  HeadLiftCheck out;
  out.links = links;
  out.angle_rad = angle_rad;
  const int joints = robot.links - 1;
  if (links < 1 || links > joints) {
    out.limit = HeadLiftCheck::Limit::kLinks;
    out.value = links;
    out.limit_value = joints;
    return out;
  }
  if (!std::isfinite(angle_rad) || !(angle_rad > 0)) {
    out.limit = HeadLiftCheck::Limit::kAngle;
    out.value = angle_rad;
    return out;
  }
  const double half_range = 0.5 * limits.joint_range_deg * std::numbers::pi / 180.0;
  out.joint = links;
  if (angle_rad > half_range) {
    out.limit = HeadLiftCheck::Limit::kJointRange;
    out.value = angle_rad;
    out.limit_value = half_range;
    return out;
  }
  const auto phi = head_lift_pose(joints, links, angle_rad);
  const RestPose rp = rest_on_terrain(model, contact, Terrain{}, phi.data(), 0.0);
  const auto k = static_cast<std::size_t>(links - 1);
  out.holding_torque_nm = rp.tau_nm[k];
  for (int j = 0; j < joints; ++j) {
    const double t = std::abs(rp.tau_nm[static_cast<std::size_t>(j)]);
    if (t > out.peak_torque_nm) {
      out.peak_torque_nm = t;
      out.joint = j + 1;
    }
  }
  out.head_clear_m = rp.kin.p[0].z;
  out.lowest_lifted_m = 1e300;
  for (int p = 0; p < links; ++p) {
    out.lowest_lifted_m = std::min(out.lowest_lifted_m, rp.kin.p[static_cast<std::size_t>(p)].z);
  }
  out.stability_margin_m = rp.stability_margin_m;
  if (!rp.ok || (limits.check_stability && !rp.stable)) {
    out.limit = HeadLiftCheck::Limit::kStability;
    out.value = rp.stability_margin_m;
    out.limit_value = 0;
    return out;
  }
  if (out.peak_torque_nm > limits.usable_torque_nm()) {
    out.limit = HeadLiftCheck::Limit::kJointTorque;
    out.value = out.peak_torque_nm;
    out.limit_value = limits.usable_torque_nm();
    return out;
  }
  if (out.lowest_lifted_m < kLiftClearanceM) {
    out.limit = HeadLiftCheck::Limit::kClearance;
    out.value = out.lowest_lifted_m;
    out.limit_value = kLiftClearanceM;
  }
  return out;
}

}  // namespace

std::array<double, kMaxJoints> head_lift_pose(int joints, int links, double angle_rad) {
  std::array<double, kMaxJoints> phi{};
  if (links >= 1 && links <= joints) phi[static_cast<std::size_t>(links - 1)] = angle_rad;
  return phi;
}

const char* to_string(HeadLiftCheck::Limit l) {
  switch (l) {
    case HeadLiftCheck::Limit::kNone:
      return "none";
    case HeadLiftCheck::Limit::kLinks:
      return "links";
    case HeadLiftCheck::Limit::kAngle:
      return "angle";
    case HeadLiftCheck::Limit::kJointRange:
      return "joint range";
    case HeadLiftCheck::Limit::kJointTorque:
      return "joint torque";
    case HeadLiftCheck::Limit::kStability:
      return "static stability";
    case HeadLiftCheck::Limit::kClearance:
      return "clearance";
  }
  return "?";
}

HeadLiftCheck check_head_lift(const RobotParams& robot, const ContactParams& contact,
                              const Limits& limits, int links, double angle_rad) {
  const BodyModel model(robot, contact.gravity_mps2);
  HeadLiftCheck out = check_one(model, robot, contact, limits, links, angle_rad);
  // The most links that can be lifted: the largest count whose pose holds (the statics of the
  // flat rest behind the holding joint are not monotonic in the count, so every count is tried).
  int most = 0;
  for (int k = 1; k < robot.links; ++k) {
    if (check_one(model, robot, contact, limits, k, angle_rad).ok()) most = k;
  }
  out.most_links = most;
  return out;
}

}  // namespace snake3::gait
