#include "snake3/gait/live_gait.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "snake3/gait/head_lift.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::gait {
namespace {

// The blend b(u) = smoothstep5(u) and its integral over [0, u] (b integrates to 1/2 on [0, 1]).
double smoothstep5_integral(double u) {
  if (u <= 0) return 0;
  if (u >= 1) return 0.5 + (u - 1);
  const double u2 = u * u;
  return u2 * u2 * (2.5 - 3 * u + u2);
}

}  // namespace

LiveGait::LiveGait(const RobotParams& robot, const GaitParams& gait)
    : base_(robot, gait), joints_(robot.links - 1) {
  sigma_m_[0] = 0;
  for (int i = 0; i < robot.links; ++i) {
    const auto k = static_cast<std::size_t>(i);
    sigma_m_[k + 1] = sigma_m_[k] + robot.link_length_m[k];
  }
  body_length_m_ = gait.body_length_m > 0 ? gait.body_length_m : robot.total_length_m();
  if (gait.profile == Profile::kContinuous && gait.duration_s > 0) run_end_s_ = gait.duration_s;
  from_ = to_phase({gait.alpha_rad, gait.kn, gait.wave_speed_mps});
  to_ = from_;
}

LiveGait::Phase LiveGait::to_phase(const LiveParams& p) const {
  const double c = 2.0 * std::numbers::pi * p.kn / body_length_m_;
  return {p.alpha_rad, c, c * p.wave_speed_mps};
}

LiveParams LiveGait::to_params(const Phase& p) const {
  const double kn = p.c * body_length_m_ / (2.0 * std::numbers::pi);
  return {p.alpha, kn, p.c > 0 ? p.omega / p.c : 0.0};
}

LiveParams LiveGait::params_at(double t_s) const {
  const double u = ramp_s_ > 0 ? (t_s - t0_s_) / ramp_s_ : (t_s >= t0_s_ ? 1.0 : 0.0);
  const double b = smoothstep5(u).v;
  return to_params({from_.alpha + (to_.alpha - from_.alpha) * b, from_.c + (to_.c - from_.c) * b,
                    from_.omega + (to_.omega - from_.omega) * b});
}

GaitParams LiveGait::steady_gait(const LiveParams& p) const {
  GaitParams g = base_.gait();
  g.alpha_rad = p.alpha_rad;
  g.kn = p.kn;
  g.wave_speed_mps = p.wave_speed_mps;
  return g;
}

RetargetRefusal LiveGait::can_retarget(double t0_s, const LiveParams& to, double ramp_s) const {
  if (base_.gait().profile != Profile::kContinuous) return RetargetRefusal::kPaperProfile;
  const bool finite = std::isfinite(t0_s) && std::isfinite(to.alpha_rad) && std::isfinite(to.kn) &&
                      std::isfinite(to.wave_speed_mps) && std::isfinite(ramp_s);
  if (!finite || !(to.alpha_rad > 0) || !(to.kn > 0) || to.wave_speed_mps == 0 || !(ramp_s > 0)) {
    return RetargetRefusal::kBadParams;
  }
  if (base_.stop_time_s() < Trajectory::kNever) return RetargetRefusal::kStopping;
  if (t0_s < t0_s_) return RetargetRefusal::kInPast;
  if (t0_s < blend_end_s()) return RetargetRefusal::kBlending;
  if (!crossing_.empty() && t0_s < crossing_.end_s()) return RetargetRefusal::kCrossing;
  return RetargetRefusal::kNone;
}

RetargetRefusal LiveGait::retarget(double t0_s, const LiveParams& to, double ramp_s) {
  const RetargetRefusal r = can_retarget(t0_s, to, ramp_s);
  if (r != RetargetRefusal::kNone) return r;
  double psi = 0, dpsi = 0, ddpsi = 0;
  phase(t0_s, psi, dpsi, ddpsi);
  // At t0 the previous change is over: its end values are the new start.
  from_ = to_;
  to_ = to_phase(to);
  psi0_ = psi;
  t0_s_ = t0_s;
  ramp_s_ = ramp_s;
  ++changes_;
  return r;
}

void LiveGait::phase(double t_s, double& psi, double& dpsi, double& ddpsi) const {
  // The wave runs on [0, run end]; before 0 it has not moved, after the end it rests.
  const double t = std::min(std::max(t_s, 0.0), run_end_s_);
  const bool moving = t_s < run_end_s_;
  const double dt = t - t0_s_;
  const double dw = to_.omega - from_.omega;
  dpsi = 0;
  ddpsi = 0;
  if (dt <= 0 || ramp_s_ <= 0) {
    // Before the change (or no change): the old parameters, extrapolated linearly (the
    // previous blend was over by t0).
    const double w = dt <= 0 ? from_.omega : to_.omega;
    psi = psi0_ + w * dt;
    if (moving) dpsi = w;
    return;
  }
  const double u = dt / ramp_s_;
  if (u >= 1) {
    psi = psi0_ + 0.5 * (from_.omega + to_.omega) * ramp_s_ + to_.omega * (dt - ramp_s_);
    if (moving) dpsi = to_.omega;
    return;
  }
  const Smoothstep b = smoothstep5(u);
  psi = psi0_ + from_.omega * dt + dw * ramp_s_ * smoothstep5_integral(u);
  if (moving) {
    dpsi = from_.omega + dw * b.v;
    ddpsi = dw * b.dv / ramp_s_;
  }
}

void LiveGait::sample(double t_s, JointSample& out) const {
  out.t_s = t_s;
  out.joints = joints_;
  out.envelope = base_.envelope(t_s, base_.stop_time_s(), base_.stop_ramp_s());
  double psi = 0, dpsi = 0, ddpsi = 0;
  phase(t_s, psi, dpsi, ddpsi);
  // alpha(t) and c(t) blended with b(u); their rates from b's derivatives.
  double alpha = to_.alpha, dalpha = 0, ddalpha = 0;
  double c = to_.c, dc = 0, ddc = 0;
  if (ramp_s_ > 0 && t_s < t0_s_ + ramp_s_) {
    const double u = (t_s - t0_s_) / ramp_s_;
    const Smoothstep b = smoothstep5(u);
    const double r = ramp_s_;
    alpha = from_.alpha + (to_.alpha - from_.alpha) * b.v;
    dalpha = (to_.alpha - from_.alpha) * b.dv / r;
    ddalpha = (to_.alpha - from_.alpha) * b.ddv / (r * r);
    c = from_.c + (to_.c - from_.c) * b.v;
    dc = (to_.c - from_.c) * b.dv / r;
    ddc = (to_.c - from_.c) * b.ddv / (r * r);
  } else if (ramp_s_ <= 0 || t_s < t0_s_) {
    alpha = t_s < t0_s_ ? from_.alpha : to_.alpha;
    c = t_s < t0_s_ ? from_.c : to_.c;
  }
  out.wave.s_m = c > 0 ? psi / c : 0.0;
  out.wave.sdot_mps = c > 0 ? dpsi / c : 0.0;
  out.wave.sddot_mps2 = c > 0 ? ddpsi / c : 0.0;
  const auto [A, dA, ddA] = out.envelope;
  // m = alpha A and its derivatives; g_i = cos(th_i) - cos(th_{i-1}), th_k = psi + c sigma_k,
  // th-dot = psi-dot + c-dot sigma, th-ddot = psi-ddot + c-ddot sigma;
  // d cos(th)/dt = -sin(th) th-dot, d2 cos(th)/dt2 = -cos(th) th-dot^2 - sin(th) th-ddot.
  const double m = alpha * A;
  const double dm = dalpha * A + alpha * dA;
  const double ddm = ddalpha * A + 2 * dalpha * dA + alpha * ddA;
  const auto point = [&](std::size_t k, double& f, double& df, double& ddf) {
    const double sg = sigma_m_[k];
    const double th = psi + c * sg;
    const double dth = dpsi + dc * sg;
    const double ddth = ddpsi + ddc * sg;
    const double co = std::cos(th);
    const double si = std::sin(th);
    f = co;
    df = -si * dth;
    ddf = -co * dth * dth - si * ddth;
  };
  double f0 = 0, df0 = 0, ddf0 = 0;
  point(0, f0, df0, ddf0);
  for (int i = 0; i < joints_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    double f1 = 0, df1 = 0, ddf1 = 0;
    point(k + 1, f1, df1, ddf1);
    const double g = f1 - f0;
    const double dg = df1 - df0;
    const double ddg = ddf1 - ddf0;
    out.phi_rad[k] = m * g;
    out.dphi_radps[k] = dm * g + m * dg;
    out.ddphi_radps2[k] = ddm * g + 2 * dm * dg + m * ddg;
    f0 = f1;
    df0 = df1;
    ddf0 = ddf1;
  }
  if (lift_from_ != 0 || lift_to_ != 0) apply_lift(t_s, out);
  if (!crossing_.empty()) crossing_.apply(out);
}

void LiveGait::apply_lift(double t_s, JointSample& out) const {
  // The head lift: phi = (1 - w) g + w p for the pose p (constant), so
  // phi' = (1 - w) g' + w' (p - g), phi'' = (1 - w) g'' - 2 w' g' + w'' (p - g).
  double w = lift_to_, dw = 0, ddw = 0;
  if (t_s < lift_t0_s_) {
    w = lift_from_;
  } else if (lift_ramp_s_ > 0 && t_s < lift_t0_s_ + lift_ramp_s_) {
    const Smoothstep b = smoothstep5((t_s - lift_t0_s_) / lift_ramp_s_);
    const double d = lift_to_ - lift_from_;
    w = lift_from_ + d * b.v;
    dw = d * b.dv / lift_ramp_s_;
    ddw = d * b.ddv / (lift_ramp_s_ * lift_ramp_s_);
  }
  for (int i = 0; i < joints_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double g = out.phi_rad[k], dg = out.dphi_radps[k], ddg = out.ddphi_radps2[k];
    const double e = lift_pose_[k] - g;
    out.phi_rad[k] = g + w * e;
    out.dphi_radps[k] = (1 - w) * dg + dw * e;
    out.ddphi_radps2[k] = (1 - w) * ddg - 2 * dw * dg + ddw * e;
  }
}

double LiveGait::lift_weight(double t_s) const {
  if (t_s < lift_t0_s_) return lift_from_;
  if (!(lift_ramp_s_ > 0) || t_s >= lift_t0_s_ + lift_ramp_s_) return lift_to_;
  return lift_from_ + (lift_to_ - lift_from_) * smoothstep5((t_s - lift_t0_s_) / lift_ramp_s_).v;
}

RetargetRefusal LiveGait::can_lift_head(double t0_s, int links, double angle_rad,
                                        double ramp_s) const {
  if (!std::isfinite(t0_s) || !std::isfinite(angle_rad) || !std::isfinite(ramp_s) ||
      !(ramp_s > 0) || !(angle_rad > 0) || links < 1 || links > joints_) {
    return RetargetRefusal::kBadParams;
  }
  if (base_.stop_time_s() < Trajectory::kNever) return RetargetRefusal::kStopping;
  if (t0_s < lift_t0_s_) return RetargetRefusal::kInPast;
  if (t0_s < lift_end_s()) return RetargetRefusal::kLiftBlending;
  if (head_lifted()) return RetargetRefusal::kLifted;
  if (!crossing_.empty() && t0_s < crossing_.end_s()) return RetargetRefusal::kCrossing;
  return RetargetRefusal::kNone;
}

RetargetRefusal LiveGait::lift_head(double t0_s, int links, double angle_rad, double ramp_s) {
  const RetargetRefusal r = can_lift_head(t0_s, links, angle_rad, ramp_s);
  if (r != RetargetRefusal::kNone) return r;
  lift_pose_ = head_lift_pose(joints_, links, angle_rad);
  lift_links_ = links;
  lift_angle_rad_ = angle_rad;
  lift_t0_s_ = t0_s;
  lift_ramp_s_ = ramp_s;
  lift_from_ = 0;
  lift_to_ = 1;
  ++lifts_;
  return r;
}

RetargetRefusal LiveGait::can_lower_head(double t0_s, double ramp_s) const {
  if (!std::isfinite(t0_s) || !std::isfinite(ramp_s) || !(ramp_s > 0)) {
    return RetargetRefusal::kBadParams;
  }
  if (t0_s < lift_t0_s_) return RetargetRefusal::kInPast;
  if (t0_s < lift_end_s()) return RetargetRefusal::kLiftBlending;
  if (!head_lifted()) return RetargetRefusal::kNotLifted;
  return RetargetRefusal::kNone;  // lowering is allowed while stopping: it returns to rest
}

RetargetRefusal LiveGait::lower_head(double t0_s, double ramp_s) {
  const RetargetRefusal r = can_lower_head(t0_s, ramp_s);
  if (r != RetargetRefusal::kNone) return r;
  lift_t0_s_ = t0_s;
  lift_ramp_s_ = ramp_s;
  lift_from_ = 1;
  lift_to_ = 0;
  return r;
}

RetargetRefusal LiveGait::can_cross(const CrossingSchedule& s) const {
  if (s.empty() || s.joints != joints_) return RetargetRefusal::kBadParams;
  const double t0 = s.begin_s();
  if (!std::isfinite(t0)) return RetargetRefusal::kBadParams;
  if (base_.stop_time_s() < Trajectory::kNever) return RetargetRefusal::kStopping;
  if (t0 < lift_end_s()) return RetargetRefusal::kLiftBlending;
  if (head_lifted()) return RetargetRefusal::kLifted;
  if (t0 < blend_end_s()) return RetargetRefusal::kBlending;
  if (!crossing_.empty() && t0 < crossing_.end_s()) return RetargetRefusal::kCrossing;
  return RetargetRefusal::kNone;
}

RetargetRefusal LiveGait::cross(const CrossingSchedule& s) {
  const RetargetRefusal r = can_cross(s);
  if (r != RetargetRefusal::kNone) return r;
  crossing_ = s;
  ++crossings_;
  return r;
}

double LiveGait::wave_phase_rad(double t_s) const {
  double psi = 0, dpsi = 0, ddpsi = 0;
  phase(t_s, psi, dpsi, ddpsi);
  return psi;
}

std::optional<Violation> check_window(const LiveGait& gait, const Limits& limits, double t0,
                                      double t1, BlendCheck* stats) {
  const double range = 0.5 * limits.joint_range_deg * std::numbers::pi / 180.0;
  const double speed = limits.max_joint_speed_dps * std::numbers::pi / 180.0;
  // The step of the planner's rule (plan.hpp): at least kMinCheckRateHz, kSamplesPerRamp over
  // the blend and kSamplesPerWave a period at the faster of the two wave speeds.
  const LiveParams a = gait.params_at(t0);
  const LiveParams b = gait.target();
  double h = 1.0 / kMinCheckRateHz;
  if (t1 > t0) h = std::min(h, (t1 - t0) / kSamplesPerRamp);
  for (const LiveParams& p : {a, b}) {
    const double v = std::abs(p.wave_speed_mps);
    if (v > 0 && p.kn > 0) h = std::min(h, (gait.body_length_m() / p.kn) / v / kSamplesPerWave);
  }
  // The count in floating point first: a blend the bound cannot cover is not verified, so it is
  // refused (never a pass, never an endless loop).
  const double nd = t1 > t0 ? std::ceil((t1 - t0) / h - 1e-9) : 0.0;
  if (!(nd + 1 <= static_cast<double>(kMaxCheckSamples))) {
    Violation v;
    v.kind = Violation::Kind::kUnchecked;
    v.unchecked = Violation::Unchecked::kTooManySamples;
    v.t_s = t0;
    v.value = nd + 1;
    v.limit = static_cast<double>(kMaxCheckSamples);
    if (stats != nullptr) *stats = BlendCheck{};
    return v;
  }
  const auto n = static_cast<long>(nd);
  std::optional<Violation> worst;
  const auto consider = [&](Violation::Kind kind, int joint, double t, double value, double lim) {
    if (!worst || static_cast<int>(kind) < static_cast<int>(worst->kind) ||
        (kind == worst->kind && value - lim > worst->value - worst->limit)) {
      worst = Violation{};
      worst->kind = kind;
      worst->joint = joint;
      worst->t_s = t;
      worst->value = value;
      worst->limit = lim;
    }
  };
  JointSample js;
  BlendCheck st;
  for (long k = 0; k <= n; ++k) {
    const double t = k == n ? t1 : t0 + static_cast<double>(k) * (t1 - t0) / static_cast<double>(n);
    gait.sample(t, js);
    for (int j = 0; j < js.joints; ++j) {
      const auto i = static_cast<std::size_t>(j);
      const double an = std::abs(js.phi_rad[i]);
      const double w = std::abs(js.dphi_radps[i]);
      st.peak_angle_rad = std::max(st.peak_angle_rad, an);
      st.peak_speed_radps = std::max(st.peak_speed_radps, w);
      // A NaN breaks the limit, never passes.
      if (!(an <= range)) consider(Violation::Kind::kJointRange, j + 1, t, an, range);
      if (!(w <= speed)) consider(Violation::Kind::kJointSpeed, j + 1, t, w, speed);
    }
    ++st.samples;
    if (n == 0) break;
  }
  if (stats != nullptr) *stats = st;
  return worst;
}

std::optional<Violation> check_blend(const LiveGait& gait, const Limits& limits,
                                     BlendCheck* stats) {
  return check_window(gait, limits, gait.change_start_s(), gait.blend_end_s(), stats);
}

std::optional<Violation> check_lift_blend(const LiveGait& gait, const Limits& limits,
                                          BlendCheck* stats) {
  // The blend and a wave period after it (the pose held with the wave running underneath it:
  // a lowering's end is the wave again, which check() covers).
  const LiveParams p = gait.params_at(gait.lift_end_s());
  const double v = std::abs(p.wave_speed_mps);
  const double period = v > 0 && p.kn > 0 ? (gait.body_length_m() / p.kn) / v : 0.0;
  return check_window(gait, limits, gait.lift_start_s(), gait.lift_end_s() + period, stats);
}

}  // namespace snake3::gait
