#include "snake3/gait/crossing.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace snake3::gait {

namespace {
using std::size_t;
size_t us(int i) {
  return static_cast<size_t>(i);
}
constexpr double kFar = 1e3;         // the path's ends (m): far beyond any body
constexpr double kOffPathM = 0.005;  // the head this far off its path: the pose tipped
}  // namespace

std::string_view to_string(CrossPhase p) {
  switch (p) {
    case CrossPhase::kWave:
      return "wave";
    case CrossPhase::kLiftHead:
      return "lift_head";
    case CrossPhase::kReach:
      return "reach";
    case CrossPhase::kPlace:
      return "place";
    case CrossPhase::kBridge:
      return "bridge";
    case CrossPhase::kClimb:
      return "climb";
  }
  return "?";
}

CrossingPath::CrossingPath(const Terrain& terrain, const CrossingOptions& o) {
  const double slope = std::tan(o.ramp_angle_deg * std::numbers::pi / 180.0);
  double level = 0;
  d_.push_back(-kFar);
  z_.push_back(0);
  for (const auto& f : terrain.features) {
    if (f.kind == TerrainFeature::Kind::kGap) {
      // Straight across at the rim's height (the path needs no vertex).
      begin_.push_back(f.at_m);
      end_.push_back(f.end_m());
      continue;
    }
    const double a = f.at_m;
    const double h = f.size_m;
    const double rise = std::abs(h) + o.clearance_m;
    const double run = rise / slope;
    // Up: ramp from the floor to clearance above the corner, then down onto the new level over
    // run_c; down: the mirror image (a bump of `clearance` over the corner, then the ramp down).
    const double run_c = std::max(o.clearance_m / slope, 1e-3);
    if (h > 0) {
      d_.insert(d_.end(), {a - run, a, a + run_c});
      z_.insert(z_.end(), {level, level + h + o.clearance_m, level + h});
      begin_.push_back(a - run);
      end_.push_back(a + run_c);
    } else {
      d_.insert(d_.end(), {a - run_c, a, a + run});
      z_.insert(z_.end(), {level, level + o.clearance_m, level + h});
      begin_.push_back(a - run_c);
      end_.push_back(a + run);
    }
    level += h;
  }
  d_.push_back(kFar);
  z_.push_back(level);
}

double CrossingPath::z(double d) const {
  if (d_.empty()) return 0;
  if (d <= d_.front()) return z_.front();
  const auto it = std::upper_bound(d_.begin(), d_.end(), d);
  if (it == d_.end()) return z_.back();
  const auto i = static_cast<size_t>(it - d_.begin());
  const double u = (d - d_[i - 1]) / (d_[i] - d_[i - 1]);
  return z_[i - 1] + u * (z_[i] - z_[i - 1]);
}

void path_shape(const RobotParams& robot, const CrossingPath& path, double head_d,
                double* phi_rad) {
  const int n = robot.links;
  double pd = head_d, pz = path.z(head_d);
  double prev_theta = 0;
  for (int j = 0; j < n; ++j) {
    const double l = robot.link_length_m[us(j)];
    // The point on the path behind (pd, pz) one chord l away: the distance grows as d falls.
    double lo = pd - l, hi = pd;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      const double dd = pd - mid, dz = path.z(mid) - pz;
      if (dd * dd + dz * dz > l * l) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    const double nd = 0.5 * (lo + hi), nz = path.z(nd);
    // Paper frame x = -d: link j points from P_j to P_{j+1}.
    const double theta = std::atan2(nz - pz, pd - nd);
    if (j > 0) phi_rad[j - 1] = theta - prev_theta;
    prev_theta = theta;
    pd = nd;
    pz = nz;
  }
}

namespace {

// The phase of feature i with the head at head_d and the tail tip at tail_d.
CrossPhase phase_of(const TerrainFeature& f, const CrossingPath& path, size_t i, double head_d,
                    double tail_d, double first_link_m) {
  const double b = path.begin_m(i), e = path.end_m(i);
  if (f.kind == TerrainFeature::Kind::kGap) {
    if (head_d <= f.at_m) return CrossPhase::kWave;
    if (head_d < f.end_m()) return CrossPhase::kReach;
    if (head_d < f.end_m() + first_link_m) return CrossPhase::kPlace;
    return tail_d < f.end_m() ? CrossPhase::kBridge : CrossPhase::kWave;
  }
  if (head_d < b) return CrossPhase::kWave;
  if (head_d < f.at_m) return f.size_m > 0 ? CrossPhase::kLiftHead : CrossPhase::kReach;
  if (head_d < e) return CrossPhase::kReach;
  if (head_d < e + first_link_m) return CrossPhase::kPlace;
  return tail_d < e ? CrossPhase::kClimb : CrossPhase::kWave;
}

double excess(const CrossingLimit& v) {
  if (v.kind == Violation::Kind::kStability) return 1e6 + v.value;  // the body falls: worst
  return v.limit > 0 ? v.value / v.limit : v.value;
}

}  // namespace

CrossingCheck check_crossing(const RobotParams& robot, const ContactParams& contact,
                             const Limits& limits, const Terrain& terrain,
                             const CrossingOptions& o) {
  CrossingCheck out;
  if (terrain.flat()) return out;
  const CrossingPath path(terrain, o);
  const BodyModel model(robot, contact.gravity_mps2);
  const int n = robot.links;
  const double body = robot.total_length_m();
  const double half_range = 0.5 * limits.joint_range_deg * std::numbers::pi / 180.0;
  const double usable = limits.usable_torque_nm();
  const size_t nf = terrain.features.size();
  out.features.resize(nf);
  for (size_t i = 0; i < nf; ++i) {
    FeatureCrossing& fc = out.features[i];
    fc.feature = static_cast<int>(i);
    fc.head_begin_m = path.begin_m(i);
    fc.head_end_m = path.end_m(i) + body;
    fc.lowest_z_m = 1e300;
    fc.min_stability_margin_m = 1e300;
  }
  // From just before the first manoeuvre until the tail is clear of the last one.
  // (before the head's start if the feature is that near: the statics do not depend on it).
  const double from = path.begin_m(0) - robot.link_length_m[0];
  const double to = path.end_m(nf - 1) + body + robot.link_length_m[0];
  const auto steps = static_cast<long>(std::ceil((to - from) / o.step_m));
  std::array<double, kMaxJoints> phi{};
  double hint = 0;
  auto consider = [&](const CrossingLimit& v) {
    if (!out.violation || excess(v) > excess(*out.violation)) out.violation = v;
  };
  for (long s = 0; s <= steps; ++s) {
    const double head_d = std::min(to, from + static_cast<double>(s) * o.step_m);
    path_shape(robot, path, head_d, phi.data());
    const RestPose rp = rest_on_terrain(model, contact, terrain, phi.data(), head_d, hint);
    ++out.poses;
    if (!rp.ok) continue;  // cannot happen on a validated terrain: the tail is on floor
    hint = rp.theta1_rad;
    const double tail_d = -rp.kin.p[us(n)].x;
    // Which feature this pose belongs to: the one the body overlaps (the nearest ahead otherwise).
    size_t fi = 0;
    for (size_t i = 0; i < nf; ++i) {
      if (tail_d <= path.end_m(i)) {
        fi = i;
        break;
      }
      fi = i;
    }
    const TerrainFeature& f = terrain.features[fi];
    const CrossPhase ph = phase_of(f, path, fi, head_d, tail_d, robot.link_length_m[0]);
    FeatureCrossing& fc = out.features[fi];
    record_rest(f, rp, n, body, fc);
    CrossingLimit base;
    base.feature = static_cast<int>(fi);
    base.phase = ph;
    base.head_d_m = head_d;
    // A shape that does not rest where the path puts it (its front in the air over nothing but a
    // ramp it cannot hold) has tipped off the manoeuvre, as a body whose CoM left its supports.
    const bool off_path = std::abs(rp.kin.p[0].z - path.z(head_d)) > kOffPathM;
    if ((limits.check_stability && (!rp.stable || off_path)) || rp.dropped) {
      CrossingLimit v = base;
      v.kind = Violation::Kind::kStability;
      v.dropped = rp.dropped;
      v.value = !rp.stable ? -rp.stability_margin_m : std::abs(rp.kin.p[0].z - path.z(head_d));
      consider(v);
    }
    for (int k = 0; k < n - 1; ++k) {
      if (std::abs(phi[us(k)]) > half_range) {
        CrossingLimit v = base;
        v.kind = Violation::Kind::kJointRange;
        v.joint = k + 1;
        v.value = std::abs(phi[us(k)]);
        v.limit = half_range;
        consider(v);
      }
      if (!rp.stable) continue;  // a tipping body's torques are not a pose's
      const double t = std::abs(rp.tau_nm[us(k)]);
      if (t > fc.peak_torque_nm) {
        fc.peak_torque_nm = t;
        fc.peak_joint = k + 1;
        fc.peak_phase = ph;
        fc.peak_head_d_m = head_d;
      }
      if (o.check_torque && t > usable) {
        CrossingLimit v = base;
        v.kind = Violation::Kind::kJointTorque;
        v.joint = k + 1;
        v.value = t;
        v.limit = usable;
        consider(v);
      }
    }
  }
  return out;
}

std::vector<CrossingSample> crossing_samples(const RobotParams& robot, const ContactParams& contact,
                                             const Terrain& terrain, double step_m,
                                             const CrossingOptions& o) {
  std::vector<CrossingSample> out;
  if (terrain.flat() || !(step_m > 0)) return out;
  const CrossingPath path(terrain, o);
  const BodyModel model(robot, contact.gravity_mps2);
  const int n = robot.links;
  const double body = robot.total_length_m();
  const size_t nf = terrain.features.size();
  const double from = path.begin_m(0) - robot.link_length_m[0];
  const double to = path.end_m(nf - 1) + body + robot.link_length_m[0];
  std::array<double, kMaxJoints> phi{};
  double hint = 0;
  for (double head_d = from; head_d <= to + 1e-9; head_d += step_m) {
    path_shape(robot, path, head_d, phi.data());
    const RestPose rp = rest_on_terrain(model, contact, terrain, phi.data(), head_d, hint);
    if (!rp.ok) continue;
    hint = rp.theta1_rad;
    CrossingSample cs;
    cs.head_d_m = head_d;
    const double tail_d = -rp.kin.p[us(n)].x;
    size_t fi = nf - 1;
    for (size_t i = 0; i < nf; ++i) {
      if (tail_d <= path.end_m(i)) {
        fi = i;
        break;
      }
    }
    cs.feature = static_cast<int>(fi);
    cs.phase = phase_of(terrain.features[fi], path, fi, head_d, tail_d, robot.link_length_m[0]);
    cs.stable = rp.stable;
    for (int p = 0; p <= n; ++p) {
      cs.point_d_m.push_back(-rp.kin.p[us(p)].x);
      cs.point_z_m.push_back(rp.kin.p[us(p)].z);
    }
    for (int k = 0; k < n - 1; ++k) cs.tau_nm.push_back(rp.stable ? rp.tau_nm[us(k)] : 0.0);
    out.push_back(std::move(cs));
  }
  return out;
}

void record_rest(const TerrainFeature& f, const RestPose& rp, int points, double body_m,
                 FeatureCrossing& fc) {
  for (int p = 0; p <= points; ++p) {
    const double d = -rp.kin.p[us(p)].x;
    const bool over = f.kind == TerrainFeature::Kind::kGap ? d > f.at_m && d < f.end_m()
                                                           : std::abs(d - f.at_m) < 0.5 * body_m;
    if (over) fc.lowest_z_m = std::min(fc.lowest_z_m, rp.kin.p[us(p)].z);
  }
  fc.min_stability_margin_m = std::min(fc.min_stability_margin_m, rp.stability_margin_m);
}

namespace {
// The largest x in [0, hi] that passes, to within tol (passes() is monotone: what passes at x
// passes below it); 0 when even tol does not.
template <class Passes>
double largest_passing(double hi, double tol, const Passes& passes) {
  if (passes(hi)) return hi;
  if (!passes(tol)) return 0;
  double lo = tol;
  while (hi - lo > tol) {
    const double mid = 0.5 * (lo + hi);
    (passes(mid) ? lo : hi) = mid;
  }
  return lo;
}
}  // namespace

double widest_gap_m(const RobotParams& robot, const ContactParams& contact, const Limits& limits,
                    const CrossingOptions& o, double tol) {
  return largest_passing(robot.total_length_m(), tol, [&](double w) {
    Terrain t;
    t.features.push_back({TerrainFeature::Kind::kGap, 0.1, w});
    return !check_crossing(robot, contact, limits, t, o).violation.has_value();
  });
}

double tallest_step_m(const RobotParams& robot, const ContactParams& contact, const Limits& limits,
                      bool up, const CrossingOptions& o, double tol) {
  return largest_passing(robot.total_length_m(), tol, [&](double h) {
    Terrain t;
    // Far enough ahead that the ramp starts in front of the head.
    const double run = (h + o.clearance_m) / std::tan(o.ramp_angle_deg * std::numbers::pi / 180.0);
    t.features.push_back({TerrainFeature::Kind::kStep, run + 0.1, up ? h : -h});
    return !check_crossing(robot, contact, limits, t, o).violation.has_value();
  });
}

}  // namespace snake3::gait

namespace snake3::gait {

CrossPhase crossing_phase(const RobotParams& robot, const Terrain& terrain, int feature,
                          double head_d_m, double tail_d_m, const CrossingOptions& options) {
  if (feature < 0 || static_cast<size_t>(feature) >= terrain.features.size()) {
    return CrossPhase::kWave;
  }
  const CrossingPath path(terrain, options);
  const auto i = static_cast<size_t>(feature);
  return phase_of(terrain.features[i], path, i, head_d_m, tail_d_m, robot.link_length_m[0]);
}

}  // namespace snake3::gait
