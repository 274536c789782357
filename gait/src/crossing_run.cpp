#include "snake3/gait/crossing_run.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>

#include "snake3/gait/head_lift.hpp"
#include "snake3/gait/model.hpp"

namespace snake3::gait {

namespace {
using std::size_t;
size_t us(int i) {
  return static_cast<size_t>(i);
}
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

const char* to_string(ScheduleError e) {
  switch (e) {
    case ScheduleError::kNone:
      return "none";
    case ScheduleError::kBadOptions:
      return "bad options";
    case ScheduleError::kTooNear:
      return "too near";
    case ScheduleError::kTooMany:
      return "too many knots";
    case ScheduleError::kOverlap:
      return "features too close together";
  }
  return "?";
}

HeadOdometry::HeadOdometry(const LiveGait& gait, double stride_m, double horizon_s, double dt_s)
    : dt_s_(dt_s), horizon_s_(std::max(0.0, horizon_s)) {
  const auto n = static_cast<size_t>(std::ceil(horizon_s_ / dt_s_)) + 1;
  d_.resize(n + 1);
  d_[0] = 0;
  double psi0 = gait.wave_phase_rad(0);
  double a0 = gait.envelope_at(0);
  const double per_rad = stride_m / (2 * std::numbers::pi);
  for (size_t i = 1; i <= n; ++i) {
    const double t = static_cast<double>(i) * dt_s_;
    const double psi = gait.wave_phase_rad(t);
    const double a = gait.envelope_at(t);
    // The trapezoid of A^2 over the step's phase advance (a wave running backwards, psi falling,
    // carries the head back).
    d_[i] = d_[i - 1] + per_rad * 0.5 * (a0 * a0 + a * a) * (psi - psi0);
    psi0 = psi;
    a0 = a;
  }
}

double HeadOdometry::at(double t_s) const {
  if (!(t_s > 0)) return 0;
  const double x = t_s / dt_s_;
  const auto i = static_cast<size_t>(x);
  if (i + 1 >= d_.size()) return d_.back();
  const double u = x - static_cast<double>(i);
  return d_[i] + u * (d_[i + 1] - d_[i]);
}

double HeadOdometry::time_to(double d_m) const {
  if (d_m <= 0) return 0;
  // d_ rises with a head-first wave: the first sample at or past d_m.
  const auto it = std::lower_bound(d_.begin(), d_.end(), d_m);
  if (it == d_.end()) return kInf;
  const auto i = static_cast<size_t>(it - d_.begin());
  if (i == 0) return 0;
  const double lo = d_[i - 1], hi = d_[i];
  const double u = hi > lo ? (d_m - lo) / (hi - lo) : 1.0;
  return (static_cast<double>(i - 1) + u) * dt_s_;
}

namespace {

// A joint fully held at `pose` over [from, to] (to = +infinity: until the run ends); where holds
// overlap, the one of the higher priority (a lift over a straight hold) sets the pose.
struct Hold {
  double from = 0, to = 0, pose = 0;
  int priority = 0;
};

// One joint's holds as knots. The holds become segments of one pose each (the highest priority
// at every instant); a segment blends in over R before it starts and out over R after it ends;
// two segments closer than 2 R stay held (w = 1) and blend from one pose to the next over R after
// the first ends.
bool holds_to_knots(const std::vector<Hold>& holds, double R, CrossingSchedule& s, int j) {
  std::vector<double> cuts;
  for (const Hold& h : holds) {
    cuts.push_back(h.from);
    cuts.push_back(h.to);
  }
  std::sort(cuts.begin(), cuts.end());
  struct Seg {
    double from, to, pose;
  };
  std::vector<Seg> segs;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double a = cuts[i], b = cuts[i + 1];
    if (!(b > a)) continue;
    const double mid = std::isfinite(b) ? 0.5 * (a + b) : a + 1.0;
    const Hold* best = nullptr;
    for (const Hold& h : holds) {
      if (h.from <= mid && mid <= h.to && (best == nullptr || h.priority > best->priority)) {
        best = &h;
      }
    }
    if (best == nullptr) continue;
    if (!segs.empty() && segs.back().to == a && segs.back().pose == best->pose) {
      segs.back().to = b;
    } else {
      segs.push_back({a, b, best->pose});
    }
  }
  bool ok = true;
  auto add = [&](double t, double w, double pose) {
    const JointCrossing& jc = s.joint[us(j)];
    if (jc.knots > 0) t = std::max(t, jc.k[us(jc.knots - 1)].t_s + 1e-6);
    ok = ok && s.add(j, t, w, pose);
  };
  for (size_t i = 0; i < segs.size() && ok; ++i) {
    const Seg& g = segs[i];
    if (i == 0) {
      add(g.from - R, 0, g.pose);
      add(g.from, 1, g.pose);
    }
    if (!std::isfinite(g.to)) break;  // held until the run ends
    add(g.to, 1, g.pose);
    if (i + 1 < segs.size() && segs[i + 1].from - g.to < 2 * R) {
      add(std::max(g.to + R, segs[i + 1].from), 1, segs[i + 1].pose);
    } else {
      add(g.to + R, 0, g.pose);
      if (i + 1 < segs.size()) {
        add(segs[i + 1].from - R, 0, segs[i + 1].pose);
        add(segs[i + 1].from, 1, segs[i + 1].pose);
      }
    }
  }
  return ok;
}

}  // namespace

ScheduleResult schedule_crossing(const RobotParams& robot, const LiveGait& gait,
                                 const Terrain& terrain, const CrossingRunOptions& o) {
  ScheduleResult r;
  const int joints = robot.links - 1;
  const double step_lift = o.lift_deg * std::numbers::pi / 180.0;
  const double gap_lift = o.gap_lift_deg * std::numbers::pi / 180.0;
  if (!(o.stride_m > 0) || !std::isfinite(o.stride_m) || !(o.tolerance >= 0) ||
      !(o.tolerance <= 0.9) || !(o.margin_m >= 0) || !std::isfinite(o.margin_m) ||
      !(o.ramp_s > 0) || !std::isfinite(o.ramp_s) || !(step_lift > 0) || !(step_lift < 1.5) ||
      !(gap_lift >= 0) || !(gap_lift < 1.5) || o.lift_links < 1 || o.lift_links > joints ||
      !std::isfinite(o.earliest_s)) {
    r.error = ScheduleError::kBadOptions;
    return r;
  }
  r.schedule.joints = joints;
  r.schedule.features = static_cast<int>(terrain.features.size());
  if (terrain.flat()) return r;
  // The horizon: the slowest estimate brings the tail past the last feature, or the run ends.
  const double body = robot.total_length_m();
  const double last = terrain.features.back().end_m() + body + 2 * o.margin_m + 0.2;
  double horizon = std::min(gait.end_time_s(), 1e5);
  {
    // Long enough for the slowest estimate (bounded: a wave that barely moves is cut at 1e5 s).
    const double period_travel = o.stride_m * (1 - o.tolerance);
    const LiveParams p = gait.params_at(o.earliest_s);
    const double v = std::abs(p.wave_speed_mps);
    const double period = v > 0 && p.kn > 0 ? gait.body_length_m() / p.kn / v : 1.0;
    if (period_travel > 0) {
      horizon = std::min(horizon, o.earliest_s + (last / period_travel + 2) * period + 10);
    }
  }
  const HeadOdometry odo(gait, o.stride_m, horizon);
  const double fast = 1 + o.tolerance, slow = 1 - o.tolerance;
  // The time the fast / slow estimate puts a body point sigma behind the head at terrain d.
  auto t_fast = [&](double d, double sigma) { return odo.time_to((d + sigma) / fast); };
  auto t_slow = [&](double d, double sigma) {
    return slow > 0 ? odo.time_to((d + sigma) / slow) : kInf;
  };
  std::array<double, kMaxPoints> sigma{};
  for (int i = 0; i < robot.links; ++i)
    sigma[us(i) + 1] = sigma[us(i)] + robot.link_length_m[us(i)];
  const double R = o.ramp_s, m = o.margin_m;
  std::vector<std::vector<Hold>> holds(us(joints));
  double first_blend = kInf;
  for (size_t fi = 0; fi < terrain.features.size(); ++fi) {
    const TerrainFeature& f = terrain.features[fi];
    // The head lifted at joint L from margin before the feature's near edge (the fastest
    // estimate) until the point ahead of joint L... is surely beyond (the slowest estimate puts the
    // head tip `m` past the far edge), then lowered onto the far side.
    int L = 0;
    double lift = 0;
    // The front `lift_links` links raised at joint L = lift_links: over a gap the straight
    // section behind them sags under its own weight (the servos' compliance) and the raised
    // head meets the far rim from above; before a step it clears the step's face.
    L = o.lift_links;
    lift = f.kind == TerrainFeature::Kind::kGap ? gap_lift : step_lift;
    const double lift_d = f.at_m - m;
    const double place_d = f.end_m() + m;
    const double t_up = t_fast(lift_d, 0);
    if (!std::isfinite(t_up)) continue;  // the run ends before the head gets there
    // Placed once the slowest estimate has the lifted links beyond the far edge (their rearmost
    // point, joint L's, past it).
    const double t_down = std::max(t_slow(place_d, sigma[us(L)]), t_up);
    if (lift > 0) {
      const std::array<double, kMaxJoints> pose = head_lift_pose(joints, L, lift);
      for (int j = 0; j < L; ++j) holds[us(j)].push_back({t_up, t_down, pose[us(j)], 1});
      first_blend = std::min(first_blend, t_up - R);
    }
    if (f.kind == TerrainFeature::Kind::kGap && lift > 0) {
      // The tail link raised at the last joint (the same bend as the head's lift: a valley) from
      // the tail tip `m` before the near edge until it is surely beyond the far edge: the tail,
      // held out from the far side, meets the far rim from above.
      const int jl = joints - L;  // the joint L links ahead of the tail tip
      const double tail = sigma[us(joints) + 1];
      const double t0 = t_fast(f.at_m - m, tail);
      if (std::isfinite(t0)) {
        const double t1 = std::max(t_slow(f.end_m() + m, tail), t0);
        holds[us(jl)].push_back({t0, t1, lift, 1});
      }
    }
    if (f.kind == TerrainFeature::Kind::kStep && f.size_m > 0) {
      // Climbing: the link that straddles the face inclined onto the step, the links ahead of
      // it level on the step and those behind it level on the floor: joint J (between links J
      // and J+1) raised by theta while link J straddles the face, lowered by theta while link
      // J+1 does, theta = asin(height / link). Each from the fastest estimate's margin before
      // until the nominal estimate's hand-over to the next link (or the slowest estimate's
      // margin beyond for the last one).
      for (int j = 0; j < joints; ++j) {
        const double s_front = sigma[us(j)], s_joint = sigma[us(j) + 1];
        const double s_back = sigma[us(j) + 2];
        const double lf = robot.link_length_m[us(j)], lb = robot.link_length_m[us(j) + 1];
        if (!(f.size_m < lf) || !(f.size_m < lb)) continue;  // a link cannot span it
        const double up = std::asin(f.size_m / lf), down = -std::asin(f.size_m / lb);
        const double t_up0 = t_fast(f.at_m - m, s_front);
        if (!std::isfinite(t_up0)) continue;
        const double t_swap = std::max(odo.time_to(f.at_m + s_joint), t_up0);
        const double t_down1 = std::max(t_slow(f.at_m + m, s_back), t_swap);
        holds[us(j)].push_back({t_up0, t_swap, up, 0});
        holds[us(j)].push_back({t_swap, t_down1, down, 0});
        first_blend = std::min(first_blend, t_up0 - R);
      }
    }
    if (f.kind == TerrainFeature::Kind::kGap) {
      // Bridging: every joint whose links reach over [a - m, b + m] straight.
      for (int j = 0; j < joints; ++j) {
        const double s = sigma[us(j) + 1];
        const double l_front = robot.link_length_m[us(j)], l_back = robot.link_length_m[us(j) + 1];
        const double in_d = f.at_m - m - l_front, out_d = f.end_m() + m + l_back;
        const double t_in = t_fast(in_d, s);
        if (!std::isfinite(t_in)) continue;  // the run ends before this joint gets there
        const double t_out = std::max(t_slow(out_d, s), t_in);
        holds[us(j)].push_back({t_in, t_out, 0.0, 0});
        first_blend = std::min(first_blend, t_in - R);
      }
    }
    if (first_blend < o.earliest_s) {
      // The nearest `at` whose blends start in time: the feature moved by the fastest estimate's
      // travel over the time missing.
      r.error = ScheduleError::kTooNear;
      r.feature = static_cast<int>(fi);
      r.value = f.at_m + fast * (odo.at(o.earliest_s + R) - odo.at(first_blend + R)) + 1e-3;
      return r;
    }
  }
  for (int j = 0; j < joints; ++j) {
    if (holds[us(j)].empty()) continue;
    if (!holds_to_knots(holds[us(j)], R, r.schedule, j)) {
      r.error = ScheduleError::kTooMany;
      r.joint = j + 1;
      return r;
    }
  }
  return r;
}

CrossingRunCheck check_crossing_run(const RobotParams& robot, const ContactParams& contact,
                                    const Limits& limits, const Terrain& terrain,
                                    const LiveGait& gait, const CrossingRunOptions& o) {
  CrossingRunCheck out;
  const CrossingSchedule& s = gait.crossing();
  if (terrain.flat() || s.empty()) return out;
  const int n = robot.links;
  const double body = robot.total_length_m();
  const double usable = limits.usable_torque_nm();
  const size_t nf = terrain.features.size();
  out.features.resize(nf);
  for (size_t i = 0; i < nf; ++i) {
    FeatureCrossing& fc = out.features[i];
    fc.feature = static_cast<int>(i);
    fc.lowest_z_m = 1e300;
    fc.min_stability_margin_m = 1e300;
    fc.head_begin_m = 1e300;
    fc.head_end_m = -1e300;
  }
  out.begin_s = s.begin_s();
  out.end_s = std::min(s.end_s(), gait.end_time_s());
  // The commanded angles and speeds over the span (the joint range and speed), and over every
  // blend between two knots of a joint on its own (sampled by the blend's length: a short ramp's
  // speed is not missed between the span's samples).
  BlendCheck bc;
  auto take = [&](const std::optional<Violation>& v) {
    if (!v) return;
    const bool worse = !out.violation ||
                       static_cast<int>(v->kind) < static_cast<int>(out.violation->kind) ||
                       (v->kind == out.violation->kind &&
                        v->value - v->limit > out.violation->value - out.violation->limit);
    if (!worse) return;
    CrossingLimit cl;
    cl.kind = v->kind;
    cl.joint = v->joint;
    cl.value = v->value;
    cl.limit = v->limit;
    cl.feature = 0;
    out.violation = cl;
  };
  take(check_window(gait, limits, out.begin_s, out.end_s, &bc));
  for (int j = 0; j < s.joints; ++j) {
    const JointCrossing& jc = s.joint[us(j)];
    for (int k = 0; k + 1 < jc.knots; ++k) {
      const double a = jc.k[us(k)].t_s, b = std::min(jc.k[us(k) + 1].t_s, out.end_s);
      if (!(b > a) || (jc.k[us(k)].w == jc.k[us(k) + 1].w &&
                       jc.k[us(k)].pose_rad == jc.k[us(k) + 1].pose_rad)) {
        continue;  // a hold: the span's sampling covers it
      }
      BlendCheck seg;
      take(check_window(gait, limits, a, b, &seg));
      bc.peak_speed_radps = std::max(bc.peak_speed_radps, seg.peak_speed_radps);
      bc.samples += seg.samples;
    }
  }
  out.peak_speed_radps = bc.peak_speed_radps;
  // The statics: every sample's shape at the three estimates of where the head is.
  const HeadOdometry odo(gait, o.stride_m, out.end_s + 1);
  const BodyModel model(robot, contact.gravity_mps2);
  const LiveParams p = gait.params_at(out.begin_s);
  const double v = std::abs(p.wave_speed_mps);
  const double period = v > 0 && p.kn > 0 ? gait.body_length_m() / p.kn / v : 1.0;
  const double h = std::min(0.1, period / 40);
  auto excess = [](const CrossingLimit& c) {
    if (c.kind == Violation::Kind::kStability) return 1e6 + c.value;
    return c.limit > 0 ? c.value / c.limit : c.value;
  };
  auto consider = [&](const CrossingLimit& c) {
    if (!out.violation || excess(c) > excess(*out.violation)) out.violation = c;
  };
  JointSample js;
  std::array<double, 3> hint{};
  const std::array<double, 3> scale = {1 - o.tolerance, 1.0, 1 + o.tolerance};
  for (double t = out.begin_s; t <= out.end_s + 1e-9; t += h) {
    gait.sample(t, js);
    const double d_nom = odo.at(t);
    for (size_t e = 0; e < scale.size(); ++e) {
      const double head_d = d_nom * scale[e];
      const RestPose rp =
          rest_on_terrain(model, contact, terrain, js.phi_rad.data(), head_d, hint[e]);
      ++out.samples;
      if (!rp.ok) continue;
      hint[e] = rp.theta1_rad;
      const double tail_d = -rp.kin.p[us(n)].x;
      // The feature the body is at: the first whose far end the tail has not passed.
      size_t fi = nf - 1;
      for (size_t i = 0; i < nf; ++i) {
        if (tail_d <= terrain.features[i].end_m() + 0.05) {
          fi = i;
          break;
        }
      }
      const TerrainFeature& f = terrain.features[fi];
      FeatureCrossing& fc = out.features[fi];
      fc.head_begin_m = std::min(fc.head_begin_m, head_d);
      fc.head_end_m = std::max(fc.head_end_m, head_d);
      const CrossPhase ph = crossing_phase(robot, terrain, static_cast<int>(fi), head_d, tail_d);
      record_rest(f, rp, n, body, fc);
      CrossingLimit base;
      base.feature = static_cast<int>(fi);
      base.phase = ph;
      base.head_d_m = head_d;
      // A point over a gap more than max_sag_m below its rim has dropped (the rest pose is
      // rigid; the servos' compliance lets the physics body sag a little more).
      double sag = 0;
      for (int q = 0; q <= n; ++q) {
        const double d = -rp.kin.p[us(q)].x;
        for (const auto& g : terrain.features) {
          if (g.kind != TerrainFeature::Kind::kGap || d <= g.at_m || d >= g.end_m()) continue;
          const double rim = std::min(*terrain.floor_at(g.at_m), *terrain.floor_at(g.end_m()));
          sag = std::max(sag, rim - rp.kin.p[us(q)].z);
        }
      }
      fc.max_sag_m = std::max(fc.max_sag_m, sag);
      const bool dropped = sag > o.max_sag_m;
      // Tipped: the CoM outside its outermost supports (a pose whose rest did not settle on two
      // supports is the wave's own business, checked by plan.hpp on the floor).
      const bool tipped = rp.stability_margin_m < 0;
      if ((limits.check_stability && tipped) || dropped) {
        CrossingLimit c = base;
        c.kind = Violation::Kind::kStability;
        c.dropped = dropped;
        c.value = dropped ? sag : -rp.stability_margin_m;
        consider(c);
        continue;
      }
      for (int k = 0; k < n - 1; ++k) {
        const double tq = std::abs(rp.tau_nm[us(k)]);
        if (tq > fc.peak_torque_nm) {
          fc.peak_torque_nm = tq;
          fc.peak_joint = k + 1;
          fc.peak_phase = ph;
          fc.peak_head_d_m = head_d;
        }
        if (tq > usable) {
          CrossingLimit c = base;
          c.kind = Violation::Kind::kJointTorque;
          c.joint = k + 1;
          c.value = tq;
          c.limit = usable;
          consider(c);
        }
      }
    }
  }
  return out;
}

}  // namespace snake3::gait
