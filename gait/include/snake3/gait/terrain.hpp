#pragma once
// Beyond the flat floor: the terrain along the direction of travel and the body at rest on it
// (docs/terrain.md). Pure: Eigen-free arithmetic on fixed-size arrays, no I/O, no allocation in
// rest_on_terrain().
//
// Terrain frame: d is the distance forward (head first) from the head tip's start position, z is
// up, the flat floor at z = 0. A gap [at, at + width) has no floor (a trench deeper than the
// robot is tall); a step at `at` changes the floor's height by `height` from there on (+ up,
// - down; steps add up). The empty terrain is the flat floor of the rest of the library.
//
// The body in the paper's frame (model.hpp): x = -d, so a body lying straight behind its head
// lies along +x, as Locomotion's does. Joints and links in our numbering (params.hpp).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "snake3/gait/model.hpp"
#include "snake3/gait/params.hpp"

namespace snake3::gait {

struct TerrainFeature {
  enum class Kind { kGap, kStep };
  Kind kind = Kind::kGap;
  double at_m = 0;    // distance from the head tip's start, > 0
  double size_m = 0;  // gap: width (> 0); step: height (+ up, - down, != 0)
  // Where the feature ends (a step is a line: at_m).
  [[nodiscard]] double end_m() const { return kind == Kind::kGap ? at_m + size_m : at_m; }
};

struct Terrain {
  std::vector<TerrainFeature> features;  // in order of at_m, none overlapping (validate())
  [[nodiscard]] bool flat() const { return features.empty(); }
  // The floor's height under the point d metres ahead of the head's start; empty over a gap.
  // At a gap's near edge (d == at) the floor is still there; at its far edge (d == at + width)
  // it is there again. A step's new height holds from d >= at.
  [[nodiscard]] std::optional<double> floor_at(double d_m) const;
  // The floor's height just before d (the side a body arriving head first comes from).
  [[nodiscard]] double level_before(double d_m) const;
};

[[nodiscard]] std::string_view to_string(TerrainFeature::Kind k);

// Empty when the terrain is well formed; otherwise a message naming the feature
// ("terrain[1].gap.width must be > 0, got -0.1"), and in `index` the feature (-1: none).
// Checks: every number finite, at > 0, widths > 0, heights != 0, features in order and not
// overlapping (a feature may start where the previous one ends).
[[nodiscard]] std::optional<std::string> validate(const Terrain& terrain, int* index = nullptr);

// The body resting on the terrain in a given shape with its head tip at d = head_d_m.
struct RestPose {
  bool ok = false;       // a resting pose was found (at least one point over floor)
  bool stable = false;   // the CoM lies between the outermost supports (section 6.2)
  bool dropped = false;  // a point of the body is below the rim of a gap it is over
  double theta1_rad = 0;
  BodyState q;  // theta, x_b (= -head_d), z_b; rates zero
  BodyKinematics kin;
  int joints = 0;
  std::array<double, kMaxJoints> tau_nm{};    // static joint torques, index k = our joint k+1
  ContactForces contact;                      // the supports (0-based points) and their loads
  int support_left = -1, support_right = -1;  // outermost supports (0-based points)
  double stability_margin_m = 0;              // CoM inside the outermost supports (< 0: outside)
  double lowest_z_m = 0;                      // lowest body point (m, terrain frame)
  double min_normal_n = 0;
};

// Rests the body (shape: joint angles phi, our numbering, index k = joint k+1) on the terrain
// with its head tip at distance head_d_m: the rotation about the head tip and the height at which
// its points P_1..P_{n+1} lie on or above the floor and the lowest of them, under the CoM, touch
// it - the flat floor's resting edge (locomotion.hpp) with each point measured from the floor under
// it and points over a gap never supports. The loads of every touching support (within
// touch_tolerance_m): the least-squares split that carries the weight and its moment, supports
// that would pull dropped. Static: speeds and accelerations zero; the torques are the theta rows
// of eq. 40 with the gravity and support terms only. `theta1_hint_rad` starts the search.
[[nodiscard]] RestPose rest_on_terrain(const BodyModel& model, const ContactParams& contact,
                                       const Terrain& terrain, const double* phi_rad,
                                       double head_d_m, double theta1_hint_rad = 0);

// The static torque at joint `joint` (our numbering) of a straight horizontal cantilever of the
// first `joint` links held from that joint: sum of m_i g x_i, x_i the distance of link i's CoM
// from the joint. The figure the planner's statics are tested against.
[[nodiscard]] double cantilever_torque_nm(const RobotParams& robot, double gravity_mps2, int joint);

}  // namespace snake3::gait
