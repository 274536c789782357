#include "snake3/gait/plan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "snake3/gait/locomotion.hpp"
#include "snake3/gait/trajectory.hpp"

namespace snake3::gait {

namespace {
using std::size_t;
size_t us(int i) {
  return static_cast<size_t>(i);
}
constexpr double kDeg = 180.0 / std::numbers::pi;

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Kinds in the order they are reported: geometry first (it does not depend on speed), then speed,
// then load, then the body's balance.
int rank(Violation::Kind k) {
  return static_cast<int>(k);
}
}  // namespace

double plan_horizon_s(const RobotParams& robot, const GaitParams& gait) {
  const Trajectory tr(robot, gait);
  if (gait.profile == Profile::kPaper || gait.duration_s > 0) return gait.duration_s;
  return 2 * gait.ramp_s + 2 * tr.wave_period_s();
}

// The planner's loop: sample, inverse dynamics, limit checks. Stores into `out` when given; with
// `stop_early` returns at the first sample that breaks a limit.
class Planner {
 public:
  static std::optional<Violation> run(const RobotParams& robot, const GaitParams& gait,
                                      const ContactParams& contact, const Limits& limits,
                                      double rate_hz, Plan* out, bool stop_early) {
    Trajectory tr(robot, gait);
    const double horizon = plan_horizon_s(robot, gait);
    if (gait.profile == Profile::kContinuous && gait.duration_s <= 0) {
      tr.stop_at(horizon - gait.ramp_s, gait.ramp_s);
    }
    const auto samples = static_cast<size_t>(std::floor(horizon * rate_hz + 1e-9)) + 1;
    const int J = robot.links - 1;
    if (out != nullptr) {
      Plan& p = *out;
      p.links_ = robot.links;
      p.rate_hz_ = rate_hz;
      for (auto* v :
           {&p.t_, &p.s_, &p.theta1_, &p.xb_, &p.zb_, &p.comx_, &p.comz_, &p.min_normal_}) {
        v->assign(samples, 0.0);
      }
      p.supports_.assign(samples, 0);
      p.tipped_.assign(samples, 0);
      for (auto* v : {&p.phi_, &p.dphi_, &p.ddphi_, &p.tau_}) v->assign(samples * us(J), 0.0);
      p.peaks_.assign(us(J), JointPeak{});
      p.com_z_min_ = 1e300;
      p.com_z_max_ = -1e300;
      p.tips_ = 0;
      p.min_margin_ = 1e300;
    }
    Locomotion loco(robot, contact);
    JointSample js;
    BodySample b;
    const double range_rad = 0.5 * limits.joint_range_deg / kDeg;
    const double speed_radps = limits.max_joint_speed_dps / kDeg;
    const double torque_nm = limits.usable_torque_nm();
    std::optional<Violation> worst;
    const auto consider = [&](Violation::Kind kind, int joint, double t, double value,
                              double limit) {
      const double excess = value - limit;
      if (!worst || rank(kind) < rank(worst->kind) ||
          (kind == worst->kind && excess > worst->value - worst->limit)) {
        worst = Violation{};
        worst->kind = kind;
        worst->joint = joint;
        worst->t_s = t;
        worst->value = value;
        worst->limit = limit;
      }
    };
    const double dt = 1.0 / rate_hz;
    for (size_t k = 0; k < samples; ++k) {
      const double t = static_cast<double>(k) * dt;
      tr.sample(t, js);
      loco.step(js, dt, b);
      for (int j = 0; j < J; ++j) {
        const double a = std::abs(js.phi_rad[us(j)]);
        const double w = std::abs(js.dphi_radps[us(j)]);
        const double tq = std::abs(b.tau_nm[us(j)]);
        if (a > range_rad) consider(Violation::Kind::kJointRange, j + 1, t, a, range_rad);
        if (w > speed_radps) consider(Violation::Kind::kJointSpeed, j + 1, t, w, speed_radps);
        if (tq > torque_nm) consider(Violation::Kind::kJointTorque, j + 1, t, tq, torque_nm);
      }
      if (limits.check_stability && b.tipped) {
        consider(Violation::Kind::kStability, 0, t, 1.0, 0.0);
      }
      if (stop_early && worst) return worst;
      if (out == nullptr) continue;
      Plan& p = *out;
      p.t_[k] = t;
      p.s_[k] = js.wave.s_m;
      p.theta1_[k] = b.q.theta_rad[0];
      p.xb_[k] = b.q.rb_m.x;
      p.zb_[k] = b.q.rb_m.z;
      p.comx_[k] = b.kin.com.x;
      p.comz_[k] = b.kin.com.z;
      p.min_normal_[k] = b.min_normal_n;
      p.supports_[k] = b.contact.count;
      p.tipped_[k] = b.tipped ? 1 : 0;
      p.tips_ += b.tipped ? 1 : 0;
      p.min_margin_ = std::min(p.min_margin_, b.stability_margin_m);
      p.com_z_min_ = std::min(p.com_z_min_, b.kin.com.z);
      p.com_z_max_ = std::max(p.com_z_max_, b.kin.com.z);
      for (int j = 0; j < J; ++j) {
        const size_t i = p.at(k, j);
        p.phi_[i] = js.phi_rad[us(j)];
        p.dphi_[i] = js.dphi_radps[us(j)];
        p.ddphi_[i] = js.ddphi_radps2[us(j)];
        p.tau_[i] = b.tau_nm[us(j)];
        JointPeak& pk = p.peaks_[us(j)];
        const auto peak = [t](double v, double& best, double& when) {
          if (std::abs(v) > best) {
            best = std::abs(v);
            when = t;
          }
        };
        peak(p.phi_[i], pk.angle_rad, pk.angle_t_s);
        peak(p.dphi_[i], pk.speed_radps, pk.speed_t_s);
        peak(p.tau_[i], pk.torque_nm, pk.torque_t_s);
      }
    }
    if (out != nullptr) {
      for (JointPeak& pk : out->peaks_) {
        pk.angle_margin_rad = range_rad - pk.angle_rad;
        pk.speed_margin_radps = speed_radps - pk.speed_radps;
        pk.torque_margin_nm = torque_nm - pk.torque_nm;
      }
    }
    return worst;
  }
};

namespace {

// Largest value of a scaled parameter in (lo, hi] for which the gait passes every limit, by
// bisection (assumes that shrinking the parameter only helps, true of alpha and of the wave
// speed for the limits here). Empty if even `lo` fails.
template <class Apply>
std::optional<double> bisect(const RobotParams& r, const GaitParams& g, const ContactParams& c,
                             const Limits& l, double rate_hz, double lo, double hi, Apply apply) {
  const auto ok = [&](double v) {
    GaitParams t = g;
    apply(t, v);
    return !first_violation(r, t, c, l, rate_hz).has_value();
  };
  if (!ok(lo)) return std::nullopt;
  for (int i = 0; i < 14; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ok(mid) ? lo : hi) = mid;
  }
  return lo;
}

void find_fix(Violation& v, const RobotParams& r, const GaitParams& g, const ContactParams& c,
              const Limits& l, double rate_hz) {
  const Violation::Kind kind = v.kind;
  const auto alpha = bisect(r, g, c, l, rate_hz, 1e-3 * g.alpha_rad, g.alpha_rad,
                            [](GaitParams& t, double x) { t.alpha_rad = x; });
  if (alpha) v.fix_alpha_rad = std::floor(*alpha * 1000) / 1000;
  const std::string a_fix =
      alpha ? "reduce gait.alpha below " + fmt("%.3f", v.fix_alpha_rad) + " rad" : std::string{};
  std::string s_fix;
  if (kind != Violation::Kind::kJointRange) {
    const bool paper = g.profile == Profile::kPaper;
    const double base = paper ? g.accel_mps2 : g.wave_speed_mps;
    const auto slow = bisect(r, g, c, l, rate_hz, 1e-2, 1.0, [&](GaitParams& t, double x) {
      (paper ? t.accel_mps2 : t.wave_speed_mps) = base * x;
    });
    if (slow) {
      v.fix_wave = std::stod(fmt("%.4g", base * *slow * 0.999));
      v.fix_wave_key = paper ? "gait.accel" : "gait.wave_speed";
      s_fix = "slow the wave (" + v.fix_wave_key + " below " + fmt("%.4g", v.fix_wave) +
              (paper ? " m/s^2)" : " m/s)");
    }
  }
  // Continuous profile: a joint-speed or torque peak during a ramp is driven by the envelope's
  // rate (alpha A' g), which a slower wave does not reduce but a longer ramp does.
  std::string r_fix;
  if (g.profile == Profile::kContinuous && kind != Violation::Kind::kJointRange &&
      kind != Violation::Kind::kStability) {
    const double max_ramp = g.duration_s > 0 ? 0.5 * g.duration_s : 20 * g.ramp_s;
    // Bisect on 1 / ramp so that "smaller is better" holds as for the other parameters.
    const auto inv = bisect(r, g, c, l, rate_hz, 1.0 / max_ramp, 1.0 / g.ramp_s,
                            [](GaitParams& t, double x) { t.ramp_s = 1.0 / x; });
    if (inv && 1.0 / *inv > g.ramp_s * 1.0001) {
      v.fix_ramp_s = std::ceil(1000.0 / *inv) / 1000;
      r_fix = "lengthen gait.ramp above " + fmt("%.3f", v.fix_ramp_s) + " s";
    }
  }
  std::string fix;
  if (kind == Violation::Kind::kStability && g.kn < 2) {
    fix = "raise gait.kn to 2 (at least two supports under the CoM, section 6.2)";
  }
  for (const std::string* part : std::array<const std::string*, 3>{&a_fix, &s_fix, &r_fix}) {
    if (part->empty()) continue;
    fix += fix.empty() ? *part : " or " + *part;
  }
  if (fix.empty()) {
    fix = kind == Violation::Kind::kJointTorque
              ? "no smaller gait.alpha or slower wave fixes it: raise limits.max_torque_nm or "
                "lighten the links"
              : "no smaller gait.alpha or slower wave fixes it";
  } else if (kind == Violation::Kind::kJointTorque && s_fix.empty() && r_fix.empty()) {
    fix += " (slowing the wave does not help: the load is mostly gravity)";
  }
  v.fix = fix;
}

}  // namespace

std::string Violation::describe() const {
  const std::string at = " at t = " + fmt("%.2f", t_s) + " s";
  switch (kind) {
    case Kind::kJointRange:
      return "joint " + std::to_string(joint) + " bends " + fmt("%.1f", value * kDeg) + "°" + at +
             " > " + fmt("%.1f", limit * kDeg) + "° (half of limits.joint_range_deg); " + fix;
    case Kind::kJointSpeed:
      return "joint " + std::to_string(joint) + " turns at " + fmt("%.1f", value * kDeg) + "°/s" +
             at + " > " + fmt("%.1f", limit * kDeg) + "°/s; " + fix;
    case Kind::kJointTorque:
      return "joint " + std::to_string(joint) + " needs " + fmt("%.2f", value) + " N·m" + at +
             " > " + fmt("%.2f", limit) + " N·m; " + fix;
    case Kind::kStability:
      return "static stability lost" + at +
             ": the CoM left the span of its outermost supports and the body tips; " + fix;
  }
  return fix;
}

std::optional<Violation> first_violation(const RobotParams& robot, const GaitParams& gait,
                                         const ContactParams& contact, const Limits& limits,
                                         double rate_hz) {
  return Planner::run(robot, gait, contact, limits, rate_hz, nullptr, true);
}

PlanResult plan(const RobotParams& robot, const GaitParams& gait, const ContactParams& contact,
                const Limits& limits, double rate_hz) {
  PlanResult r;
  r.violation = Planner::run(robot, gait, contact, limits, rate_hz, &r.plan, false);
  if (r.violation) {
    find_fix(*r.violation, robot, gait, contact, limits, rate_hz);
  }
  return r;
}

}  // namespace snake3::gait
