#pragma once
// The head lift: the front `links` links raised as a straight cantilever by `angle` at joint
// `links` (our numbering, params.hpp), the rest of the body flat on the floor, held there, then
// lowered back into the wave (LiveGait::lift_head / lower_head blend it in). check_head_lift()
// proves the held pose at rest on the flat floor before it is accepted: the joint range, the
// static torque at every joint (the holding joint carries the cantilever: sum m g x cos(angle)),
// the static stability (the CoM between the supports) and the lifted links clear of the floor.
// Pure: no allocation, no I/O.
#include <array>

#include "snake3/gait/params.hpp"

namespace snake3::gait {

// The angle a lift raises the front links by when none is asked for (30 deg).
inline constexpr double kDefaultLiftAngleRad = 30.0 * 3.14159265358979323846 / 180.0;
// A lifted link's lowest point must be at least this high above the floor (m).
inline constexpr double kLiftClearanceM = 0.005;

// The held pose's joint angles (index k = joint k+1): joint `links` at `angle_rad`, every other
// joint 0. Precondition: 1 <= links <= joints.
[[nodiscard]] std::array<double, kMaxJoints> head_lift_pose(int joints, int links,
                                                            double angle_rad);

// What check_head_lift() found. `limit` names the first limit broken (kNone: the lift holds).
struct HeadLiftCheck {
  enum class Limit { kNone, kLinks, kAngle, kJointRange, kJointTorque, kStability, kClearance };
  Limit limit = Limit::kNone;
  int links = 0;
  double angle_rad = 0;
  int joint = 0;     // the joint of the worst torque (or the one that breaks the limit)
  double value = 0;  // SI: rad, N m, m (stability: the CoM margin; clearance: the height)
  double limit_value = 0;
  double holding_torque_nm = 0;  // at joint `links`
  double peak_torque_nm = 0;     // the largest at any joint, and its joint in `joint`
  double head_clear_m = 0;       // the head tip's height above the floor
  double lowest_lifted_m = 0;    // the lowest of the lifted links' points (joints 1..links)
  double stability_margin_m = 0;
  int most_links = 0;  // the most links this body can lift at this angle within the limits
  [[nodiscard]] bool ok() const { return limit == Limit::kNone; }
};

[[nodiscard]] const char* to_string(HeadLiftCheck::Limit l);

// The lift of `links` links by `angle_rad` against `limits` (and the most links feasible at that
// angle, found by trying 1..joints).
[[nodiscard]] HeadLiftCheck check_head_lift(const RobotParams& robot, const ContactParams& contact,
                                            const Limits& limits, int links,
                                            double angle_rad = kDefaultLiftAngleRad);

}  // namespace snake3::gait
