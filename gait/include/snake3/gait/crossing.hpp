#pragma once
// Crossing the terrain (terrain.hpp): the manoeuvre's body shapes and their check against the
// limits, before the robot moves (docs/terrain.md).
//
// The manoeuvre is follow-the-leader along a path laid over the terrain: the flat floor, straight
// across a gap at the height of its rim, and over a step a ramp at `ramp_angle_deg` to
// `clearance_m` above the step's corner, then onto the new level. The head tip runs along the
// path and every point of the body lies on it behind the head, one link length (a chord) apart:
// the body's shape at a head position is a pure function of that position. Along a crossing the
// phases follow from where the head and the body are:
//   wave      the body on level floor (the travelling wave's business, plan.hpp);
//   lift_head the head on the ramp up to a step (the front links raised as a cantilever);
//   reach     the head over a gap, nothing of the body beyond it yet (a cantilever from the near
//             side) - or over a step's new level before it touches it;
//   place     the head's first link length beyond the gap or on the step;
//   bridge    the body over the gap on both sides or held from the far side (the section above
//             the gap held clear of it);
//   climb     the body on a step's ramp behind a placed head.
// At every head position (every step_m) the body rests on the terrain (rest_on_terrain: supports
// only where there is floor) and the check asks: the CoM between the outermost supports, no
// point below a gap's rim, every |phi| within the joint range, every static |tau| within the
// usable torque. Static: the manoeuvre is slow (its speed terms are the wave's, checked by
// plan.hpp); the quasi-static torques are gravity and supports, which is what bounds a crossing.
#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include "snake3/gait/plan.hpp"
#include "snake3/gait/terrain.hpp"

namespace snake3::gait {

enum class CrossPhase { kWave, kLiftHead, kReach, kPlace, kBridge, kClimb };
[[nodiscard]] std::string_view to_string(CrossPhase p);

struct CrossingOptions {
  double clearance_m = 0.01;   // above a step's corner
  double ramp_angle_deg = 30;  // the path's slope up or down a step
  double step_m = 0.002;       // head advance between two checked poses
  bool check_torque = true;    // false: geometry and balance only (what the body can reach)
};

// The path over the terrain: z at d (terrain frame), piecewise linear.
class CrossingPath {
 public:
  CrossingPath() = default;
  CrossingPath(const Terrain& terrain, const CrossingOptions& options);
  [[nodiscard]] double z(double d_m) const;
  // The head positions over which feature i's manoeuvre acts: from the start of its ramp (or the
  // gap's near edge) to its end (the ramp's end or the gap's far edge).
  [[nodiscard]] double begin_m(std::size_t feature) const { return begin_[feature]; }
  [[nodiscard]] double end_m(std::size_t feature) const { return end_[feature]; }

 private:
  std::vector<double> d_, z_;  // vertices, d increasing
  std::vector<double> begin_, end_;
};

// The body's joint angles (our numbering, index k = joint k+1) with the head tip at head_d_m on
// `path`; `joints` = robot.links - 1 entries written.
void path_shape(const RobotParams& robot, const CrossingPath& path, double head_d_m,
                double* phi_rad);

// The phase of feature `feature` with the head tip at head_d_m and the tail tip at tail_d_m (the
// same rule as check_crossing()'s).
[[nodiscard]] CrossPhase crossing_phase(const RobotParams& robot, const Terrain& terrain,
                                        int feature, double head_d_m, double tail_d_m,
                                        const CrossingOptions& options = {});

// A refusal: what, where and in which phase of which feature.
struct CrossingLimit {
  int feature = -1;  // index into terrain.features
  CrossPhase phase = CrossPhase::kWave;
  Violation::Kind kind = Violation::Kind::kJointTorque;
  int joint = 0;     // our numbering; 0 for the whole body (stability)
  double value = 0;  // SI: rad, N m; stability: the CoM's distance outside its supports (m),
                     // or, resting but off the manoeuvre's path, the head's distance from it (m)
  double limit = 0;  // SI: the usable limit (0 for stability)
  bool dropped = false;  // stability: a point below a gap's rim (else: tipped)
  double head_d_m = 0;   // where the head was
};

// One feature's crossing as planned.
struct FeatureCrossing {
  int feature = 0;
  double peak_torque_nm = 0;
  int peak_joint = 0;  // our numbering
  CrossPhase peak_phase = CrossPhase::kWave;
  double peak_head_d_m = 0;
  double lowest_z_m = 0;  // lowest body point over the feature (gap: over the trench)
  double min_stability_margin_m = 0;
  double head_begin_m = 0, head_end_m = 0;  // head positions from its start to the tail's clear
  double max_sag_m = 0;  // the loop's crossing (check_crossing_run): the deepest below a rim
};

// One rested pose's lowest body point over `f` (a gap: over the trench; a step: within half a body
// of its face) and its CoM margin, folded into `fc`: the planner's crossing and the loop's check
// record the same figures.
void record_rest(const TerrainFeature& f, const RestPose& rp, int points, double body_m,
                 FeatureCrossing& fc);

struct CrossingCheck {
  std::optional<CrossingLimit> violation;  // empty: the whole crossing holds (the worst one)
  std::vector<FeatureCrossing> features;
  std::size_t poses = 0;
};

// The crossing of every feature of `terrain` (with the head from its start to the tail clear of
// the last feature). Preconditions: validate(terrain) and the params' validate() are empty.
[[nodiscard]] CrossingCheck check_crossing(const RobotParams& robot, const ContactParams& contact,
                                           const Limits& limits, const Terrain& terrain,
                                           const CrossingOptions& options = {});

// The crossing's poses for pictures (`snake3 plan --plot`): every `step_m` of head travel over the
// same span as check_crossing(), the body resting on the terrain (terrain frame: d forward, z up).
struct CrossingSample {
  double head_d_m = 0;
  int feature = 0;
  CrossPhase phase = CrossPhase::kWave;
  bool stable = false;
  std::vector<double> point_d_m, point_z_m;  // P_1..P_{n+1}
  std::vector<double> tau_nm;                // our joint k at index k-1 (0 when not stable)
};
[[nodiscard]] std::vector<CrossingSample> crossing_samples(const RobotParams& robot,
                                                           const ContactParams& contact,
                                                           const Terrain& terrain, double step_m,
                                                           const CrossingOptions& options = {});

// The widest gap (m) this body crosses within the limits (one gap on level floor), by bisection
// to `tolerance_m`; 0 if not even a narrow one.
[[nodiscard]] double widest_gap_m(const RobotParams& robot, const ContactParams& contact,
                                  const Limits& limits, const CrossingOptions& options = {},
                                  double tolerance_m = 5e-4);
// The tallest step (m, > 0) up (`up`) or down this body crosses within the limits; with
// options.check_torque = false, the tallest it can reach (geometry and balance only).
[[nodiscard]] double tallest_step_m(const RobotParams& robot, const ContactParams& contact,
                                    const Limits& limits, bool up,
                                    const CrossingOptions& options = {}, double tolerance_m = 5e-4);

}  // namespace snake3::gait
