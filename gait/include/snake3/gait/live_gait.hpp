#pragma once
// The serpenoid gait with parameters that change at run time (the operator console's
// POST /api/gait): alpha, K_n and the wave speed move from one set to another over a ramp
// without a jump in any joint's angle or speed.
//
// Same curve as Trajectory (trajectory.hpp), written with an integrated phase:
//   phi_i(t) = alpha(t) A(t) [cos(psi(t) + c(t) sigma_i) - cos(psi(t) + c(t) sigma_{i-1})],
// c = 2 pi K_n / L, psi-dot = omega = c s-dot (rad/s). Trajectory's phase c s = c v t is the
// special case of constant parameters (sample() then agrees with Trajectory::sample to rounding).
// A change at t0 over ramp R blends alpha, c and omega from the old values to the new with the
// quintic smoothstep b(u), u = (t - t0) / R, whose first and second derivatives vanish at both
// ends: phi, phi-dot and phi-ddot stay continuous across t0 and t0 + R. psi integrates omega
// exactly (the integral of b is u^4 (5/2 - 3u + u^2)), so a change of wave speed never jumps
// the phase, and a change of K_n only moves the c sigma_i terms (bounded by the body length), not
// the phase accumulated over the run. A(t) is the amplitude envelope of the underlying
// Trajectory (start ramp, end of the run, stop request), unchanged.
//
// One change at a time: a change may start only once the previous blend is over, and only on
// the continuous profile (the paper profile's eq. 49 drives s itself). Pure: no allocation after
// construction, trivially copyable (the console's planner takes a copy to check a change before
// the loop applies it), deterministic.
#include <cstddef>
#include <optional>

#include "snake3/gait/crossing_schedule.hpp"
#include "snake3/gait/plan.hpp"
#include "snake3/gait/trajectory.hpp"

namespace snake3::gait {

// The parameters a live change sets. wave_speed_mps is signed: > 0 crawls head first (the wave
// runs from the tail to the head), < 0 tail first.
struct LiveParams {
  double alpha_rad = 0;
  double kn = 0;
  double wave_speed_mps = 0;
};

// Why a change cannot start (LiveGait::can_retarget).
enum class RetargetRefusal {
  kNone,
  kPaperProfile,  // gait.profile paper: s(t) is eq. 49's, not a free wave speed
  kBlending,      // the previous change's blend is not over at t0
  kInPast,        // t0 before the current change's start
  kStopping,      // a stop was requested (the run is ramping to rest)
  kBadParams,     // not finite, alpha <= 0, K_n <= 0, wave speed 0, ramp <= 0
  kLiftBlending,  // a head lift's (or lowering's) blend is not over at t0
  kLifted,        // lift_head: the head is lifted already (lower it first)
  kNotLifted,     // lower_head: the head is not lifted
  kCrossing,      // a crossing is scheduled and not over at t0 (cross: or a lift is held)
};

class LiveGait {
 public:
  LiveGait() = default;
  // Precondition: validate(robot, gait) is empty.
  LiveGait(const RobotParams& robot, const GaitParams& gait);

  // Angles, speeds and accelerations at t_s (s since the gait started).
  void sample(double t_s, JointSample& out) const;

  // Whether a change to `to` starting at t0_s over ramp_s may be planned.
  [[nodiscard]] RetargetRefusal can_retarget(double t0_s, const LiveParams& to,
                                             double ramp_s) const;
  // Starts the change (can_retarget must be kNone; returns it).
  RetargetRefusal retarget(double t0_s, const LiveParams& to, double ramp_s);

  // The (blended) parameters at t_s, and the ones the current change ends at.
  [[nodiscard]] LiveParams params_at(double t_s) const;
  [[nodiscard]] LiveParams target() const { return to_params(to_); }
  // The current change's start and end (equal when no change was made: 0, 0).
  [[nodiscard]] double change_start_s() const { return t0_s_; }
  [[nodiscard]] double blend_end_s() const { return t0_s_ + ramp_s_; }
  [[nodiscard]] bool blending(double t_s) const { return t_s < blend_end_s(); }
  // Changes made so far (0 for the configured gait).
  [[nodiscard]] int changes() const { return changes_; }

  // The head lift (head_lift.hpp): from t0 over ramp the joints blend from the wave to the held
  // pose head_lift_pose(joints, links, angle) with the weight w(t) = b(u) (the same quintic as a
  // gait change: angle, speed and acceleration continuous), phi = (1 - w) wave + w pose; the
  // wave's phase runs on underneath, so lower_head() blends back (w from 1 to 0) into the wave
  // where it is then. One blend at a time; a gait change may run while the head is lifted.
  // Planning is check_head_lift()'s and check_lift_blend()'s business. No allocation.
  [[nodiscard]] RetargetRefusal can_lift_head(double t0_s, int links, double angle_rad,
                                              double ramp_s) const;
  RetargetRefusal lift_head(double t0_s, int links, double angle_rad, double ramp_s);
  [[nodiscard]] RetargetRefusal can_lower_head(double t0_s, double ramp_s) const;
  RetargetRefusal lower_head(double t0_s, double ramp_s);
  // The lift's weight at t_s (0: the wave, 1: the held pose) and its current blend.
  [[nodiscard]] double lift_weight(double t_s) const;
  [[nodiscard]] int lift_links() const { return lift_links_; }
  [[nodiscard]] double lift_angle_rad() const { return lift_angle_rad_; }
  [[nodiscard]] bool head_lifted() const { return lift_to_ > 0.5; }  // lifted or lifting
  [[nodiscard]] double lift_start_s() const { return lift_t0_s_; }
  [[nodiscard]] double lift_end_s() const { return lift_t0_s_ + lift_ramp_s_; }
  [[nodiscard]] int lifts() const { return lifts_; }

  // The crossing (crossing_run.hpp builds the schedule, crossing_schedule.hpp samples it): each
  // joint blends from the wave into its held poses and back on its own knots, after the head
  // lift's blend. Refused while a lift is held or blends, while stopping, or while a previous
  // crossing is not over at the new one's first knot; a gait change or a lift is refused while
  // a crossing is not over (its timing is the wave's odometry). No allocation.
  [[nodiscard]] RetargetRefusal can_cross(const CrossingSchedule& s) const;
  RetargetRefusal cross(const CrossingSchedule& s);
  [[nodiscard]] const CrossingSchedule& crossing() const { return crossing_; }
  [[nodiscard]] double crossing_end_s() const { return crossing_.empty() ? 0 : crossing_.end_s(); }
  [[nodiscard]] int crossings() const { return crossings_; }
  // The wave's phase psi (rad) and amplitude envelope A at t_s: the odometry's inputs.
  [[nodiscard]] double wave_phase_rad(double t_s) const;
  [[nodiscard]] double envelope_at(double t_s) const {
    return base_.envelope(t_s, base_.stop_time_s(), base_.stop_ramp_s()).a;
  }

  // The GaitParams of the steady gait at `p` (the configured gait with alpha, K_n and the wave
  // speed replaced): what the planner's check() takes for a change.
  [[nodiscard]] GaitParams steady_gait(const LiveParams& p) const;

  // The envelope's stop request and run end, as Trajectory's.
  void stop_at(double stop_t_s, double ramp_s) { base_.stop_at(stop_t_s, ramp_s); }
  [[nodiscard]] double stop_time_s() const { return base_.stop_time_s(); }
  [[nodiscard]] double end_time_s() const { return base_.end_time_s(); }
  [[nodiscard]] const Trajectory& base() const { return base_; }
  [[nodiscard]] int joints() const { return base_.joints(); }
  [[nodiscard]] double body_length_m() const { return body_length_m_; }

 private:
  // A parameter set in the phase form: alpha (rad), c (rad/m), omega = c s-dot (rad/s).
  struct Phase {
    double alpha = 0, c = 0, omega = 0;
  };
  [[nodiscard]] LiveParams to_params(const Phase& p) const;
  [[nodiscard]] Phase to_phase(const LiveParams& p) const;
  // psi and its first two derivatives at t_s.
  void phase(double t_s, double& psi, double& dpsi, double& ddpsi) const;
  void apply_lift(double t_s, JointSample& out) const;

  Trajectory base_{};
  int joints_ = 0;
  double body_length_m_ = 0;
  std::array<double, kMaxPoints> sigma_m_{};
  double run_end_s_ = Trajectory::kNever;  // the wave stops here (continuous duration > 0)
  // The current change: from_ before t0, to_ after t0 + ramp, blended in between.
  double t0_s_ = 0;
  double ramp_s_ = 0;
  double psi0_ = 0;  // psi at t0
  Phase from_{}, to_{};
  int changes_ = 0;
  // The head lift's blend: weight lift_from_ before lift_t0_s_, lift_to_ after its ramp.
  double lift_t0_s_ = 0;
  double lift_ramp_s_ = 0;
  double lift_from_ = 0, lift_to_ = 0;
  int lift_links_ = 0;
  double lift_angle_rad_ = 0;
  std::array<double, kMaxJoints> lift_pose_{};
  int lifts_ = 0;
  CrossingSchedule crossing_{};
  int crossings_ = 0;
};

// What check_blend() looked at.
struct BlendCheck {
  std::size_t samples = 0;
  double peak_angle_rad = 0;
  double peak_speed_radps = 0;
};

// The blend of `gait`'s current change, [change_start_s(), blend_end_s()], against the joint
// range and the joint speed limit, sampled by the planner's step rule (plan.hpp: kMinCheckRateHz,
// kSamplesPerRamp over the blend, kSamplesPerWave a period at the faster wave). The steady gait
// after the change is check()'s business (steady_gait()); the blend is where a change of wave
// speed and amplitude adds its own joint speed (alpha-dot g and the c-dot sigma terms). Empty when
// every sample holds; otherwise the worst excess (range before speed), as Violation without
// remedies.
[[nodiscard]] std::optional<Violation> check_blend(const LiveGait& gait, const Limits& limits,
                                                   BlendCheck* stats = nullptr);
// The same over [t0_s, t1_s] of whatever `gait` runs (a crossing's span).
[[nodiscard]] std::optional<Violation> check_window(const LiveGait& gait, const Limits& limits,
                                                    double t0_s, double t1_s,
                                                    BlendCheck* stats = nullptr);
// The same for the current head lift's (or lowering's) blend, [lift_start_s(), lift_end_s()],
// and a wave period of the pose held after it: the blend's own speed is the distance from the
// wave to the pose over the ramp (up to 15/8 of it at the ramp's middle).
[[nodiscard]] std::optional<Violation> check_lift_blend(const LiveGait& gait, const Limits& limits,
                                                        BlendCheck* stats = nullptr);

}  // namespace snake3::gait
