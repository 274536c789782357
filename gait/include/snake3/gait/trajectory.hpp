#pragma once
// The serpenoid gait as a pure function of time (paper section 2, eqs. 1-5 and 49, corrected;
// see docs/paper-corrections.md). Built once at start-up (the only allocation); sample() is
// const, allocation-free and deterministic, so the firmware calls it every tick and the planner
// every sample.
//
// Relative joint angles, our numbering (joint i between link i and link i+1, link 1 = head):
//   phi_i(t) = alpha A(t) [cos(c (s + sigma_i)) - cos(c (s + sigma_{i-1}))],  c = 2 pi K_n / L,
// the exact integral of the curvature (eq. 1) over the arc [s + sigma_{i-1}, s + sigma_i]
// (eq. 2), sigma_i = l_1 + ... + l_i. For equal links (l = L/n) this is
//   phi_i = -2 alpha sin(K_n pi / n) sin(2 K_n pi s / L + 2 K_n pi i / n - K_n pi / n),
// the paper's eq. 3 with its typo sin(K_n pi / L) corrected. A(t) in [0, 1] is the amplitude
// envelope (1 for the paper profile; smooth ramps for the continuous profile and after a stop
// request). phi-dot and phi-ddot are the exact time derivatives (eqs. 4-5 as printed are not).
// s-dot > 0 moves the wave from the tail toward the head, which crawls head first.
#include <array>
#include <limits>
#include <vector>

#include "snake3/gait/params.hpp"

namespace snake3::gait {

// The wave coordinate s(t) of eqs. 1-5 with its derivatives.
struct WaveState {
  double s_m = 0;
  double sdot_mps = 0;
  double sddot_mps2 = 0;
};

// The amplitude envelope A(t) and its derivatives.
struct Envelope {
  double a = 1;
  double da_per_s = 0;
  double dda_per_s2 = 0;
};

struct JointSample {
  double t_s = 0;
  WaveState wave;
  Envelope envelope;
  int joints = 0;  // n - 1; entries [0, joints) are valid, index i-1 = our joint i
  std::array<double, kMaxJoints> phi_rad{};
  std::array<double, kMaxJoints> dphi_radps{};
  std::array<double, kMaxJoints> ddphi_radps2{};
};

// s(t) of the paper's eq. 49 (s(0) = 0, s-dot(0) = 0): accelerate at a for T/10, cruise, brake
// at -a over the last T/10; after T it rests at s(T).
[[nodiscard]] WaveState paper_wave(double t_s, double duration_s, double accel_mps2);

// The quintic smoothstep 10u^3 - 15u^4 + 6u^5 and its derivatives in u: 0 -> 1 on [0, 1] with
// zero first and second derivatives at both ends, so an amplitude ramped with it leaves every
// joint's angle, speed and acceleration continuous (no jerk step at start or stop).
struct Smoothstep {
  double v, dv, ddv;
};
[[nodiscard]] Smoothstep smoothstep5(double u);

class Trajectory {
 public:
  static constexpr double kNever = std::numeric_limits<double>::infinity();

  // An empty trajectory (no joints), to be assigned; sample() then yields no joints.
  Trajectory() = default;

  // Precondition: validate(robot, gait) is empty (checked by the caller at start-up).
  Trajectory(const RobotParams& robot, const GaitParams& gait);

  // Angles, speeds and accelerations of every joint at time t_s (s since the gait started).
  void sample(double t_s, JointSample& out) const;

  // The same with a stop requested at stop_t_s: the amplitude falls to zero over ramp_s
  // (smoothstep) while the wave keeps running, so the robot comes to rest straight without a
  // jerk. Pure: sample(t) == sample_stopping(t, kNever, ...).
  void sample_stopping(double t_s, double stop_t_s, double ramp_s, JointSample& out) const;

  // Stateful convenience for the firmware: later sample() calls honour the stop request.
  void stop_at(double stop_t_s, double ramp_s);
  [[nodiscard]] double stop_time_s() const { return stop_t_s_; }
  [[nodiscard]] double stop_ramp_s() const { return stop_ramp_s_; }

  // Time after which every joint is at rest (paper: T; continuous: duration, or the end of the
  // stop ramp; kNever for a continuous gait that runs forever and has no stop request).
  [[nodiscard]] double end_time_s() const;
  // One temporal period of the wave at cruise speed: (L / K_n) / s-dot (s).
  [[nodiscard]] double wave_period_s() const;

  [[nodiscard]] int joints() const { return joints_; }
  [[nodiscard]] const GaitParams& gait() const { return gait_; }

  [[nodiscard]] WaveState wave(double t_s) const;
  [[nodiscard]] Envelope envelope(double t_s, double stop_t_s, double ramp_s) const;

 private:
  GaitParams gait_;
  int joints_ = 0;
  double body_length_m_ = 0;
  double c_per_m_ = 0;                        // 2 pi K_n / L
  std::array<double, kMaxPoints> sigma_m_{};  // arc length from the head tip to point i
  double stop_t_s_ = kNever;
  double stop_ramp_s_ = 1.0;
};

}  // namespace snake3::gait
