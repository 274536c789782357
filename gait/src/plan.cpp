#include "snake3/gait/plan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
// The stop ramp of the paper profile when the run is cut short and none is given.
constexpr double kPaperStopRampS = 1.0;

// Kinds in the order they are reported: geometry first (it does not depend on speed), then speed,
// then load, then the body's balance.
int rank(Violation::Kind k) {
  return static_cast<int>(k);
}

// The verdict of a check that could not verify the gait.
Violation unchecked(Violation::Unchecked why, double samples) {
  Violation v;
  v.kind = Violation::Kind::kUnchecked;
  v.unchecked = why;
  v.value = samples;
  v.limit = static_cast<double>(kMaxCheckSamples);
  return v;
}

// Limit checks and peaks over the samples it is shown, in any order of segments.
class Checker {
 public:
  Checker(int joints, const Limits& limits)
      : joints_(joints),
        range_rad_(0.5 * limits.joint_range_deg / kDeg),
        speed_radps_(limits.max_joint_speed_dps / kDeg),
        torque_nm_(limits.usable_torque_nm()),
        stability_(limits.check_stability),
        peaks_(us(joints)) {}

  void observe(const JointSample& js, const BodySample& b) {
    const double t = js.t_s;
    for (int j = 0; j < joints_; ++j) {
      const double a = std::abs(js.phi_rad[us(j)]);
      const double w = std::abs(js.dphi_radps[us(j)]);
      const double tq = std::abs(b.tau_nm[us(j)]);
      // Written so that a NaN (numbers the model cannot carry) breaks the limit, never passes.
      if (!(a <= range_rad_)) consider(Violation::Kind::kJointRange, j + 1, t, a, range_rad_);
      if (!(w <= speed_radps_)) consider(Violation::Kind::kJointSpeed, j + 1, t, w, speed_radps_);
      if (!(tq <= torque_nm_)) consider(Violation::Kind::kJointTorque, j + 1, t, tq, torque_nm_);
      JointPeak& pk = peaks_[us(j)];
      peak(a, t, pk.angle_rad, pk.angle_t_s);
      peak(w, t, pk.speed_radps, pk.speed_t_s);
      peak(tq, t, pk.torque_nm, pk.torque_t_s);
    }
    if (stability_ && b.tipped) consider(Violation::Kind::kStability, 0, t, 1.0, 0.0);
    tips_ += b.tipped ? 1 : 0;
    min_margin_ = std::min(min_margin_, b.stability_margin_m);
    ++samples_;
  }

  [[nodiscard]] bool violated() const { return worst_.has_value(); }
  [[nodiscard]] const std::optional<Violation>& worst() const { return worst_; }

  void finish(Check& out) {
    for (JointPeak& pk : peaks_) {
      pk.angle_margin_rad = range_rad_ - pk.angle_rad;
      pk.speed_margin_radps = speed_radps_ - pk.speed_radps;
      pk.torque_margin_nm = torque_nm_ - pk.torque_nm;
    }
    out.violation = worst_;
    if (!worst_ && samples_ == 0) {
      // Nothing verified is not a pass.
      out.violation = unchecked(Violation::Unchecked::kNoSamples, 0);
    }
    out.peaks = peaks_;
    out.samples = samples_;
    out.tip_count = tips_;
    out.min_stability_margin_m = samples_ > 0 ? min_margin_ : 0.0;
  }

 private:
  static void peak(double v, double t, double& best, double& when) {
    if (v > best) {
      best = v;
      when = t;
    }
  }
  void consider(Violation::Kind kind, int joint, double t, double value, double limit) {
    const double excess =
        std::isnan(value) ? std::numeric_limits<double>::infinity() : value - limit;
    if (!worst_ || rank(kind) < rank(worst_->kind) ||
        (kind == worst_->kind && excess > worst_->value - worst_->limit)) {
      worst_ = Violation{};
      worst_->kind = kind;
      worst_->joint = joint;
      worst_->t_s = t;
      worst_->value = value;
      worst_->limit = limit;
    }
  }

  int joints_;
  double range_rad_, speed_radps_, torque_nm_;
  bool stability_;
  std::vector<JointPeak> peaks_;
  std::optional<Violation> worst_;
  size_t samples_ = 0;
  int tips_ = 0;
  double min_margin_ = 1e300;
};

double wave_period(const RobotParams& robot, const GaitParams& gait) {
  return Trajectory(robot, gait).wave_period_s();
}

}  // namespace

double check_step_s(const RobotParams& robot, const GaitParams& gait, double ramp_s,
                    double span_s) {
  double h = 1.0 / kMinCheckRateHz;
  const double period = wave_period(robot, gait);
  if (std::isfinite(period) && period > 0) h = std::min(h, period / kSamplesPerWave);
  if (ramp_s > 0) h = std::min(h, ramp_s / kSamplesPerRamp);
  if (!(span_s > 0)) return h;
  return span_s / std::ceil(span_s / h - 1e-9);
}

namespace {

// One wave period's peaks per joint and the body's contact state at its end: two consecutive
// periods alike show the motion has become periodic.
struct PeriodPrint {
  std::array<double, kMaxJoints> angle{}, speed{}, torque{};
  int left = -1, right = -1, stick = -1;
  void add(const JointSample& js, const BodySample& b) {
    for (int j = 0; j < js.joints; ++j) {
      angle[us(j)] = std::max(angle[us(j)], std::abs(js.phi_rad[us(j)]));
      speed[us(j)] = std::max(speed[us(j)], std::abs(js.dphi_radps[us(j)]));
      torque[us(j)] = std::max(torque[us(j)], std::abs(b.tau_nm[us(j)]));
    }
    left = b.support_left;
    right = b.support_right;
    stick = b.stick_point;
  }
  [[nodiscard]] bool same(const PeriodPrint& o, int joints) const {
    const auto near = [](double a, double b) {
      return std::abs(a - b) <= 1e-9 * std::abs(b) + 1e-12;
    };
    for (int j = 0; j < joints; ++j) {
      if (!near(angle[us(j)], o.angle[us(j)]) || !near(speed[us(j)], o.speed[us(j)]) ||
          !near(torque[us(j)], o.torque[us(j)])) {
        return false;
      }
    }
    return left == o.left && right == o.right && stick == o.stick;
  }
};

// Runs the check over the stretches the rule gives (see plan.hpp); stop_early returns at the
// first sample that breaks a limit.
Check run_check(const RobotParams& robot, const GaitParams& gait, const ContactParams& contact,
                const Limits& limits, const RunSpan& span, bool stop_early, const Cancel& cancel) {
  Trajectory tr(robot, gait);
  Check out;
  const int joints = robot.links - 1;
  Checker checker(joints, limits);
  Locomotion loco(robot, contact);
  JointSample js;
  BodySample b;
  bool first = true;
  double finest = 1e300;
  PeriodPrint print;
  // Samples (t0, t1] every step (the first stretch also t0); false once a limit broke with
  // stop_early.
  // Stopped before the gait was verified: over the sample bound (with the samples asked for),
  // or cancelled.
  std::optional<Violation> stopped;
  std::size_t done_samples = 0;
  const auto run = [&](double t0, double t1, double ramp_s) {
    if (stopped) return false;
    if (!(t1 - t0 > 1e-12)) return true;
    const double step = check_step_s(robot, gait, ramp_s, t1 - t0);
    finest = std::min(finest, step);
    // The stretch's sample count in floating point first: an absurd gait asks for more than a
    // long holds (and a NaN step for none), and the bound is checked before the first sample.
    const double nd = std::round((t1 - t0) / step);
    const double room = static_cast<double>(kMaxCheckSamples - done_samples);
    if (!(nd + 1 <= room)) {
      stopped = unchecked(Violation::Unchecked::kTooManySamples,
                          static_cast<double>(done_samples) + nd + 1);
      return false;
    }
    const auto n = static_cast<long>(nd);
    for (long k = first ? 0 : 1; k <= n; ++k) {
      const double t = k == n ? t1 : t0 + static_cast<double>(k) * step;
      tr.sample(t, js);
      loco.step(js, step, b);
      checker.observe(js, b);
      print.add(js, b);
      if (stop_early && checker.violated()) return false;
      if (++done_samples % kCancelPollSamples == 0 && cancel && cancel()) {
        stopped = unchecked(Violation::Unchecked::kCancelled, static_cast<double>(done_samples));
        out.cancelled = true;
        return false;
      }
    }
    first = false;
    return true;
  };
  const auto done = [&] {
    checker.finish(out);
    out.finest_step_s = finest < 1e300 ? finest : 0.0;
    // A limit broken before the stop stands (it is a refusal with its remedies); a cancel
    // always wins (the caller is stopping); otherwise what was checked is not the gait.
    if (stopped && (out.cancelled || !checker.violated())) out.violation = stopped;
    return out;
  };
  if (gait.profile == Profile::kPaper) {
    const double sr = span.stop_ramp_s > 0 ? span.stop_ramp_s : kPaperStopRampS;
    double end = gait.duration_s;
    double sb = end;
    if (span.cut_s < end) {
      sb = std::max(0.0, span.cut_s - sr);
      tr.stop_at(sb, sr);
      end = span.cut_s;
    }
    out.end_s = end;
    if (run(0, sb, 0)) run(sb, end, sr);
    return done();
  }
  const double r = gait.ramp_s;
  const double sr = span.stop_ramp_s > 0 ? span.stop_ramp_s : r;
  const double period = tr.wave_period_s();
  double end = gait.duration_s > 0 ? gait.duration_s : Trajectory::kNever;
  double sb = end - r;  // the end ramp's start (or never)
  if (span.cut_s < end) {
    const double cut_start = std::max(0.0, span.cut_s - sr);
    tr.stop_at(cut_start, sr);
    sb = std::min(sb, cut_start);
    end = span.cut_s;
  }
  out.end_s = end;
  const bool forever = !std::isfinite(end);
  if (!run(0, std::min(r, sb), r)) return done();
  double t = std::min(r, sb);
  // Whole periods at full amplitude until two in a row are alike (the first may still carry
  // the ramp's contact state), at most kMaxSettlePeriods.
  PeriodPrint last;
  for (int k = 0; k < kMaxSettlePeriods && t + period <= sb; ++k) {
    print = PeriodPrint{};
    if (!run(t, t + period, 0)) return done();
    t += period;
    ++out.periods;
    if (k > 0 && print.same(last, joints)) {
      out.settled = true;
      break;
    }
    last = print;
  }
  if (forever) {
    // Runs until stopped: check a stop right after the checked periods.
    sb = t;
    tr.stop_at(sb, sr);
    end = sb + sr;
  } else if (out.settled && sb - t >= period) {
    // A whole number of periods later the shape and the body's state repeat.
    t += std::floor((sb - t) / period) * period;
    out.periodic = true;
  } else if (sb - t >= period) {
    // Not settled within kMaxSettlePeriods: the rest of the cruise is checked sample by sample.
    if (!run(t, sb, 0)) return done();
    t = sb;
  }
  if (forever) out.periodic = out.settled;
  if (run(t, sb, 0)) run(std::max(sb, 0.0), end, std::min(r, sr));
  return done();
}

// Largest value of a scaled parameter in (lo, hi] for which the gait passes every limit, by
// bisection (assumes that shrinking the parameter only helps, true of alpha and of the wave
// speed for the limits here). Empty if even `lo` fails.
// A cancel during it gives no value (and find_remedies' caller sees the hook's answer).
// `used` counts the samples of every try against kMaxRemedySamples: once spent, the bisection
// stops with the value it last proved (or none, if it proved none).
template <class Apply>
std::optional<double> bisect(const RobotParams& r, const GaitParams& g, const ContactParams& c,
                             const Limits& l, const RunSpan& span, double lo, double hi,
                             const Cancel& cancel, std::size_t& used, Apply apply) {
  bool cancelled = false;
  const auto ok = [&](double v) {
    if (cancelled || (cancel && cancel())) {
      cancelled = true;
      return false;
    }
    GaitParams t = g;
    apply(t, v);
    const Check tried = run_check(r, t, c, l, span, true, cancel);
    used += tried.samples;
    const auto& bad = tried.violation;
    if (bad && bad->unchecked == Violation::Unchecked::kCancelled) cancelled = true;
    return !bad.has_value();
  };
  if (used >= kMaxRemedySamples || !ok(lo)) return std::nullopt;
  for (int i = 0; i < 14 && !cancelled && used < kMaxRemedySamples; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ok(mid) ? lo : hi) = mid;
  }
  if (cancelled) return std::nullopt;
  return lo;
}

// Rounded to the 4 significant digits the advice prints, so the value given is the value
// checked.
double round4(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return std::strtod(buf, nullptr);
}

void find_remedies(Violation& v, const RobotParams& r, const GaitParams& g, const ContactParams& c,
                   const Limits& l, const RunSpan& span, const Cancel& cancel) {
  const Violation::Kind kind = v.kind;
  v.remedies.clear();
  // An unverified gait has no remedy the bisection could prove (each try would be as
  // unverifiable); its message names what to change.
  if (kind == Violation::Kind::kUnchecked) return;
  std::size_t used = 0;  // samples of all the tries, at most kMaxRemedySamples
  if (kind == Violation::Kind::kStability && g.kn < 2) {
    v.remedies.push_back({Param::kKn, Remedy::Bound::kTo, 2});
  }
  const auto alpha = bisect(r, g, c, l, span, 1e-3 * g.alpha_rad, g.alpha_rad, cancel, used,
                            [](GaitParams& t, double x) { t.alpha_rad = x; });
  if (alpha) {
    v.fix_alpha_rad = std::floor(*alpha * 1000) / 1000;
    v.remedies.push_back({Param::kAlpha, Remedy::Bound::kBelow, v.fix_alpha_rad});
  }
  bool slower = false;
  if (kind != Violation::Kind::kJointRange) {
    const bool paper = g.profile == Profile::kPaper;
    const double base = paper ? g.accel_mps2 : g.wave_speed_mps;
    const auto slow = bisect(
        r, g, c, l, span, 1e-2, 1.0, cancel, used,
        [&](GaitParams& t, double x) { (paper ? t.accel_mps2 : t.wave_speed_mps) = base * x; });
    if (slow) {
      v.fix_wave = round4(base * *slow * 0.999);
      v.fix_wave_param = paper ? Param::kAccel : Param::kWaveSpeed;
      v.remedies.push_back({v.fix_wave_param, Remedy::Bound::kBelow, v.fix_wave});
      slower = true;
    }
  }
  // Continuous profile: a joint-speed or torque peak during a ramp is driven by the envelope's
  // rate (alpha A' g), which a slower wave does not reduce but a longer ramp does.
  bool longer = false;
  if (g.profile == Profile::kContinuous && kind != Violation::Kind::kJointRange &&
      kind != Violation::Kind::kStability) {
    // The ramp fits twice in the run; and longer ramps than 20 times the given one are not
    // tried (each try checks the whole ramp).
    const double max_ramp =
        g.duration_s > 0 ? std::min(0.5 * g.duration_s, 20 * g.ramp_s) : 20 * g.ramp_s;
    // Bisect on 1 / ramp so that "smaller is better" holds as for the other parameters.
    const auto inv = bisect(r, g, c, l, span, 1.0 / max_ramp, 1.0 / g.ramp_s, cancel, used,
                            [](GaitParams& t, double x) { t.ramp_s = 1.0 / x; });
    if (inv && 1.0 / *inv > g.ramp_s * 1.0001) {
      v.fix_ramp_s = std::ceil(1000.0 / *inv) / 1000;
      v.remedies.push_back({Param::kRamp, Remedy::Bound::kAbove, v.fix_ramp_s});
      longer = true;
    }
  }
  v.gravity_bound = kind == Violation::Kind::kJointTorque && alpha && !slower && !longer;
}

}  // namespace

// plan()'s fixed-rate sampling with storage (a friend of Plan).
class Sampler {
 public:
  static void run(const RobotParams& robot, const GaitParams& gait, const ContactParams& contact,
                  const Limits& limits, double rate_hz, std::size_t samples, Plan& p) {
    Trajectory tr(robot, gait);
    const double horizon = plan_horizon_s(robot, gait);
    if (gait.profile == Profile::kContinuous && gait.duration_s <= 0) {
      tr.stop_at(horizon - gait.ramp_s, gait.ramp_s);
    }
    const int J = robot.links - 1;
    p.links_ = robot.links;
    p.rate_hz_ = rate_hz;
    for (auto* v : {&p.t_, &p.s_, &p.theta1_, &p.xb_, &p.zb_, &p.comx_, &p.comz_, &p.min_normal_}) {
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
    Locomotion loco(robot, contact);
    JointSample js;
    BodySample b;
    const double dt = 1.0 / rate_hz;
    for (size_t k = 0; k < samples; ++k) {
      const double t = static_cast<double>(k) * dt;
      tr.sample(t, js);
      loco.step(js, dt, b);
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
    const double range_rad = 0.5 * limits.joint_range_deg / kDeg;
    const double speed_radps = limits.max_joint_speed_dps / kDeg;
    const double torque_nm = limits.usable_torque_nm();
    for (JointPeak& pk : p.peaks_) {
      pk.angle_margin_rad = range_rad - pk.angle_rad;
      pk.speed_margin_radps = speed_radps - pk.speed_radps;
      pk.torque_margin_nm = torque_nm - pk.torque_nm;
    }
  }
};

namespace {

// A broken limit in plan()'s own samples, should the check have passed: the verdict printed
// beside a table never contradicts it (defence in depth; the check samples finer).
std::optional<Violation> stored_violation(const Plan& p, const Limits& limits) {
  const double range = 0.5 * limits.joint_range_deg / kDeg;
  const double speed = limits.max_joint_speed_dps / kDeg;
  const double torque = limits.usable_torque_nm();
  std::optional<Violation> worst;
  const auto consider = [&](Violation::Kind kind, int joint, double t, double value, double limit) {
    if (value <= limit) return;
    if (worst && rank(worst->kind) <= rank(kind)) return;
    worst = Violation{};
    worst->kind = kind;
    worst->joint = joint;
    worst->t_s = t;
    worst->value = value;
    worst->limit = limit;
  };
  const auto& peaks = p.peaks();
  for (std::size_t j = 0; j < peaks.size(); ++j) {
    const int joint = static_cast<int>(j) + 1;
    consider(Violation::Kind::kJointRange, joint, peaks[j].angle_t_s, peaks[j].angle_rad, range);
    consider(Violation::Kind::kJointSpeed, joint, peaks[j].speed_t_s, peaks[j].speed_radps, speed);
    consider(Violation::Kind::kJointTorque, joint, peaks[j].torque_t_s, peaks[j].torque_nm, torque);
  }
  if (limits.check_stability && p.tip_count() > 0 && !worst) {
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (p.tipped(k)) {
        consider(Violation::Kind::kStability, 0, p.t(k), 1.0, 0.0);
        break;
      }
    }
  }
  return worst;
}

}  // namespace

Check check(const RobotParams& robot, const GaitParams& gait, const ContactParams& contact,
            const Limits& limits, const RunSpan& span, const Cancel& cancel) {
  Check c = run_check(robot, gait, contact, limits, span, false, cancel);
  if (c.violation) find_remedies(*c.violation, robot, gait, contact, limits, span, cancel);
  if (!c.cancelled && cancel && cancel()) c.cancelled = true;
  if (c.cancelled) {
    // Stopped during the remedies: the verdict is not the caller's to use.
    c.violation = unchecked(Violation::Unchecked::kCancelled, static_cast<double>(c.samples));
  }
  return c;
}

std::optional<Violation> first_violation(const RobotParams& robot, const GaitParams& gait,
                                         const ContactParams& contact, const Limits& limits,
                                         const RunSpan& span, const Cancel& cancel) {
  return run_check(robot, gait, contact, limits, span, true, cancel).violation;
}

double plan_horizon_s(const RobotParams& robot, const GaitParams& gait) {
  if (gait.profile == Profile::kPaper || gait.duration_s > 0) return gait.duration_s;
  return 2 * gait.ramp_s + 2 * wave_period(robot, gait);
}

std::size_t plan_samples(const RobotParams& robot, const GaitParams& gait, double rate_hz) {
  const double n = std::floor(plan_horizon_s(robot, gait) * rate_hz + 1e-9) + 1;
  constexpr auto kMax = static_cast<double>(std::numeric_limits<std::size_t>::max() / 2);
  // !(n < kMax): also a NaN horizon (absurd numbers), never cast.
  return !(n < kMax) ? static_cast<std::size_t>(kMax) : static_cast<std::size_t>(n);
}

PlanResult plan(const RobotParams& robot, const GaitParams& gait, const ContactParams& contact,
                const Limits& limits, double rate_hz) {
  PlanResult r;
  Sampler::run(robot, gait, contact, limits, rate_hz, plan_samples(robot, gait, rate_hz), r.plan);
  r.violation = check(robot, gait, contact, limits).violation;
  if (!r.violation) r.violation = stored_violation(r.plan, limits);
  return r;
}

}  // namespace snake3::gait
