#pragma once
// The crossing the loop runs (docs/terrain.md, "The crossing the loop runs"): where the body is
// relative to each feature, from the configuration and the gait's own motion, and each joint's
// part of the manoeuvre as a CrossingSchedule (crossing_schedule.hpp) that LiveGait samples
// every tick; and the check of what the loop will command against the limits before it starts.
//
// Where the head is: the robot has no terrain or position sensor. The estimate is odometry of
// the wave: the head travels `stride_m` per wave cycle at full amplitude, calibrated by the user
// on a run over the kind of feature it is to cross (the physics summary's "stride" line: the
// steady speed times the wave's period; a body partly held straight goes slower than on the flat
// floor), d(t) = stride * (1/2 pi) * integral of A(t)^2 dpsi, psi the wave's phase (a change of
// wave speed through the console moves psi, and so the estimate) and A the amplitude envelope
// (the start ramp, the end, a stop: a smaller wave travels less, about as the square of its
// amplitude). The planner's own flat-floor motion is no estimate: its model moves the body at a
// fraction of the physics body's speed.
//
// The schedule tolerates an estimate `tolerance` (relative) off: a joint takes its hold when the
// fastest estimate, d (1 + tolerance), puts it `margin_m` before the feature, and leaves it when
// the slowest, d (1 - tolerance), puts it `margin_m` beyond. Each feature:
//   lift_head / reach / place: the front `lift_links` links raised at joint lift_links (a gap by
//     `gap_lift_deg`, a step by `lift_deg`) from the head `margin` before the feature until the
//     lifted links are surely beyond its far edge, then lowered (to straight over a gap, to the
//     wave on a step);
//   bridge (a gap [a, b)): every joint whose links reach over [a - m, b + m] held straight: the
//     section over the gap a straight beam from one link on the near floor to one on the far
//     floor, while the joints on the floor keep the wave moving the body;
//   the tail (a gap): the joint `lift_links` links ahead of the tail tip raised by gap_lift_deg
//     from the tail tip `margin` before the near edge until it is surely beyond the far edge.
//   climb (a step up of height h): joint J (between links J and J+1) raised by asin(h / l) while
//     link J straddles the face and lowered by as much while link J+1 does, from the fastest
//     estimate's margin before to the hand-over at the nominal estimate, and on to the slowest
//     estimate's margin beyond: the straddling link inclined onto the step, the links ahead level
//     on it, those behind level on the floor, the rest of the body on the wave.
// Where holds overlap a lift sets the pose. A step down's body behind the head runs the wave.
// Pure: allocates only while building and checking, never in LiveGait::sample().
#include <optional>
#include <string>
#include <vector>

#include "snake3/gait/crossing.hpp"
#include "snake3/gait/crossing_schedule.hpp"
#include "snake3/gait/live_gait.hpp"
#include "snake3/gait/terrain.hpp"

namespace snake3::gait {

// The head's estimated travel d(t) (m from its start) along the gait, tabulated from t = 0 to
// `horizon_s` every `dt_s`; `at()` interpolates, `time_to()` inverts (the first time it reaches
// d; +infinity if it never does within the horizon).
class HeadOdometry {
 public:
  HeadOdometry(const LiveGait& gait, double stride_m, double horizon_s, double dt_s = 0.01);
  [[nodiscard]] double at(double t_s) const;
  [[nodiscard]] double time_to(double d_m) const;
  [[nodiscard]] double horizon_s() const { return horizon_s_; }

 private:
  double dt_s_ = 0.01, horizon_s_ = 0;
  std::vector<double> d_;
};

enum class ScheduleError {
  kNone,
  kBadOptions,  // stride <= 0, tolerance outside [0, 0.9], margin < 0, ramp <= 0, lift out of range
  kTooNear,     // a joint would have to start blending before options.earliest_s
  kTooMany,     // more knots than a joint holds (features too many or too close together)
  kOverlap,     // two features' holds overlap at a joint (features too close together)
};
[[nodiscard]] const char* to_string(ScheduleError e);

struct ScheduleResult {
  ScheduleError error = ScheduleError::kNone;
  int feature = -1;  // the feature that failed
  int joint = 0;     // our numbering
  double value = 0;  // kTooNear: the earliest `at` (m) the feature could have
  CrossingSchedule schedule;
};

// The schedule of every feature of `terrain` (positions from the head's start) for `gait` (its
// wave as it will run). Preconditions: validate(terrain) empty, the params' validate() empty.
[[nodiscard]] ScheduleResult schedule_crossing(const RobotParams& robot, const LiveGait& gait,
                                               const Terrain& terrain,
                                               const CrossingRunOptions& options);

// The check of the crossing the loop will run: `gait` with its schedule (LiveGait::cross) sampled
// over the schedule's span, every sample's commanded shape rested on the terrain (rest_on_terrain)
// at the slowest, the nominal and the fastest estimate of the head's position, against the
// balance (the CoM between its supports), a point below a gap's rim (dropped), the joint range,
// the static torque and, over the span, the joint speed. The limit found is the worst one, named
// with its feature, phase (from the estimated head position), joint and value.
struct CrossingRunCheck {
  std::optional<CrossingLimit> violation;
  std::vector<FeatureCrossing> features;  // peak torque, lowest point, least CoM margin
  std::size_t samples = 0;
  double peak_speed_radps = 0;
  double begin_s = 0, end_s = 0;  // the span checked (gait time)
};
[[nodiscard]] CrossingRunCheck check_crossing_run(const RobotParams& robot,
                                                  const ContactParams& contact,
                                                  const Limits& limits, const Terrain& terrain,
                                                  const LiveGait& gait,
                                                  const CrossingRunOptions& options);

}  // namespace snake3::gait
