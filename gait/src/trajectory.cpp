#include "snake3/gait/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace snake3::gait {

WaveState paper_wave(double t_s, double duration_s, double accel_mps2) {
  // Eq. 49 integrated twice from s(0) = s-dot(0) = 0. Phase boundaries t1 = T/10, t2 = 9T/10.
  const double T = duration_s;
  const double a = accel_mps2;
  const double t1 = 0.1 * T;
  const double t2 = 0.9 * T;
  const double v = a * t1;              // cruise s-dot
  const double s1 = 0.5 * a * t1 * t1;  // s at t1
  const double s2 = s1 + v * (t2 - t1);
  WaveState w;
  if (t_s <= 0) return w;
  if (t_s < t1) {
    w.s_m = 0.5 * a * t_s * t_s;
    w.sdot_mps = a * t_s;
    w.sddot_mps2 = a;
  } else if (t_s < t2) {
    w.s_m = s1 + v * (t_s - t1);
    w.sdot_mps = v;
  } else if (t_s < T) {
    const double u = t_s - t2;
    w.s_m = s2 + v * u - 0.5 * a * u * u;
    w.sdot_mps = v - a * u;
    w.sddot_mps2 = -a;
  } else {
    w.s_m = s2 + 0.5 * v * (T - t2);
  }
  return w;
}

Smoothstep smoothstep5(double u) {
  if (u <= 0) return {0, 0, 0};
  if (u >= 1) return {1, 0, 0};
  const double u2 = u * u;
  const double u3 = u2 * u;
  return {u3 * (10 - 15 * u + 6 * u2), 30 * u2 * (1 - 2 * u + u2), 60 * u * (1 - 3 * u + 2 * u2)};
}

Trajectory::Trajectory(const RobotParams& robot, const GaitParams& gait)
    : gait_(gait), joints_(robot.links - 1) {
  sigma_m_[0] = 0;
  for (int i = 0; i < robot.links; ++i) {
    sigma_m_[static_cast<std::size_t>(i) + 1] =
        sigma_m_[static_cast<std::size_t>(i)] + robot.link_length_m[static_cast<std::size_t>(i)];
  }
  body_length_m_ = gait.body_length_m > 0 ? gait.body_length_m : robot.total_length_m();
  c_per_m_ = 2.0 * std::numbers::pi * gait.kn / body_length_m_;
}

WaveState Trajectory::wave(double t_s) const {
  if (gait_.profile == Profile::kPaper) return paper_wave(t_s, gait_.duration_s, gait_.accel_mps2);
  // Continuous: constant s-dot from t = 0; the amplitude envelope, not s, is ramped, so the
  // joints start and stop smoothly while the wave speed never jumps under load.
  WaveState w;
  const double t = std::max(t_s, 0.0);
  const double end = gait_.duration_s > 0 ? gait_.duration_s : kNever;
  const double tc = std::min(t, end);
  w.s_m = gait_.wave_speed_mps * tc;
  w.sdot_mps = t < end ? gait_.wave_speed_mps : 0.0;
  return w;
}

Envelope Trajectory::envelope(double t_s, double stop_t_s, double ramp_s) const {
  Envelope e;
  if (gait_.profile == Profile::kContinuous) {
    const double r = gait_.ramp_s;
    const Smoothstep up = smoothstep5(t_s / r);
    e = {up.v, up.dv / r, up.ddv / (r * r)};
    if (gait_.duration_s > 0) {
      // The run's own stop ramp ends exactly at duration_s.
      const Smoothstep dn = smoothstep5((gait_.duration_s - t_s) / r);
      // Product rule: A = up * dn (dn falls as t grows: d/dt = -dv / r).
      const double b = dn.v;
      const double db = -dn.dv / r;
      const double ddb = dn.ddv / (r * r);
      e = {e.a * b, e.da_per_s * b + e.a * db, e.dda_per_s2 * b + 2 * e.da_per_s * db + e.a * ddb};
    }
  }
  if (stop_t_s < kNever && ramp_s > 0) {
    const Smoothstep st = smoothstep5((t_s - stop_t_s) / ramp_s);
    const double b = 1.0 - st.v;
    const double db = -st.dv / ramp_s;
    const double ddb = -st.ddv / (ramp_s * ramp_s);
    e = {e.a * b, e.da_per_s * b + e.a * db, e.dda_per_s2 * b + 2 * e.da_per_s * db + e.a * ddb};
  }
  return e;
}

void Trajectory::sample(double t_s, JointSample& out) const {
  sample_stopping(t_s, stop_t_s_, stop_ramp_s_, out);
}

void Trajectory::sample_stopping(double t_s, double stop_t_s, double ramp_s,
                                 JointSample& out) const {
  out.t_s = t_s;
  out.wave = wave(t_s);
  out.envelope = envelope(t_s, stop_t_s, ramp_s);
  out.joints = joints_;
  const double c = c_per_m_;
  const double al = gait_.alpha_rad;
  const double s = out.wave.s_m;
  const double sd = out.wave.sdot_mps;
  const double sdd = out.wave.sddot_mps2;
  const auto [A, dA, ddA] = out.envelope;
  // Eq. 2 integrated exactly: g_i(s) = cos(c(s + sigma_i)) - cos(c(s + sigma_{i-1})), with
  // g' = dg/ds and g'' = d2g/ds2 taken analytically (corrects eqs. 4-5, which print sin where the
  // derivative of eq. 3 gives cos and the wrong sign on the s-dot^2 term; paper-corrections
  // C2-C4).
  // phi = alpha A g;  phi-dot = alpha (A' g + A g' s-dot);
  // phi-ddot = alpha (A'' g + 2 A' g' s-dot + A (g'' s-dot^2 + g' s-ddot)).
  double cos_prev = std::cos(c * s);
  double sin_prev = std::sin(c * s);
  for (int i = 0; i < joints_; ++i) {
    const double arg = c * (s + sigma_m_[static_cast<std::size_t>(i) + 1]);
    const double cos_i = std::cos(arg);
    const double sin_i = std::sin(arg);
    const double g = cos_i - cos_prev;
    const double g1 = -c * (sin_i - sin_prev);
    const double g2 = -c * c * g;
    const auto k = static_cast<std::size_t>(i);
    out.phi_rad[k] = al * A * g;
    out.dphi_radps[k] = al * (dA * g + A * g1 * sd);
    out.ddphi_radps2[k] = al * (ddA * g + 2 * dA * g1 * sd + A * (g2 * sd * sd + g1 * sdd));
    cos_prev = cos_i;
    sin_prev = sin_i;
  }
}

void Trajectory::stop_at(double stop_t_s, double ramp_s) {
  stop_t_s_ = stop_t_s;
  stop_ramp_s_ = ramp_s;
}

double Trajectory::end_time_s() const {
  double end = kNever;
  if (gait_.profile == Profile::kPaper) {
    end = gait_.duration_s;
  } else if (gait_.duration_s > 0) {
    end = gait_.duration_s;
  }
  if (stop_t_s_ < kNever) end = std::min(end, stop_t_s_ + stop_ramp_s_);
  return end;
}

double Trajectory::wave_period_s() const {
  const double v = gait_.profile == Profile::kPaper ? gait_.accel_mps2 * 0.1 * gait_.duration_s
                                                    : std::abs(gait_.wave_speed_mps);
  return (body_length_m_ / gait_.kn) / v;
}

}  // namespace snake3::gait
