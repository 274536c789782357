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

}  // namespace snake3::gait
