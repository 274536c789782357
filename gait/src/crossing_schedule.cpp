#include "snake3/gait/crossing_schedule.hpp"

#include <algorithm>
#include <cstddef>

namespace snake3::gait {

namespace {
std::size_t us(int i) {
  return static_cast<std::size_t>(i);
}
}  // namespace

double CrossingSchedule::begin_s() const {
  double t = 0;
  bool any = false;
  for (int j = 0; j < joints; ++j) {
    const JointCrossing& jc = joint[us(j)];
    if (jc.knots == 0) continue;
    t = any ? std::min(t, jc.k[0].t_s) : jc.k[0].t_s;
    any = true;
  }
  return t;
}

double CrossingSchedule::end_s() const {
  double t = 0;
  for (int j = 0; j < joints; ++j) {
    const JointCrossing& jc = joint[us(j)];
    if (jc.knots > 0) t = std::max(t, jc.k[us(jc.knots - 1)].t_s);
  }
  return t;
}

bool CrossingSchedule::add(int j, double t_s, double w, double pose_rad) {
  if (j < 0 || j >= joints) return false;
  JointCrossing& jc = joint[us(j)];
  if (jc.knots >= kMaxCrossingKnots) return false;
  if (jc.knots > 0 && !(t_s > jc.k[us(jc.knots - 1)].t_s)) return false;
  jc.k[us(jc.knots++)] = CrossingKnot{t_s, w, pose_rad};
  return true;
}

namespace {

// w(t), pose(t) of one joint and their first two time derivatives.
struct Blend {
  double w = 0, dw = 0, ddw = 0;
  double p = 0, dp = 0, ddp = 0;
};

Blend blend_at(const JointCrossing& jc, double t) {
  Blend b;
  if (jc.knots == 0 || t < jc.k[0].t_s) return b;  // before: the wave (w = 0)
  const auto last = us(jc.knots - 1);
  if (t >= jc.k[last].t_s) {
    b.w = jc.k[last].w;
    b.p = jc.k[last].pose_rad;
    return b;
  }
  // The segment [k_i, k_{i+1}) holding t (few knots: a linear scan).
  std::size_t i = 0;
  while (i + 1 < last + 1 && jc.k[i + 1].t_s <= t) ++i;
  const CrossingKnot& a = jc.k[i];
  const CrossingKnot& c = jc.k[i + 1];
  const double h = c.t_s - a.t_s;
  const Smoothstep s = smoothstep5((t - a.t_s) / h);
  const double dw = c.w - a.w, dp = c.pose_rad - a.pose_rad;
  b.w = a.w + dw * s.v;
  b.dw = dw * s.dv / h;
  b.ddw = dw * s.ddv / (h * h);
  b.p = a.pose_rad + dp * s.v;
  b.dp = dp * s.dv / h;
  b.ddp = dp * s.ddv / (h * h);
  return b;
}

}  // namespace

double CrossingSchedule::weight(int j, double t_s) const {
  if (j < 0 || j >= joints) return 0;
  return blend_at(joint[us(j)], t_s).w;
}

void CrossingSchedule::apply(JointSample& out) const {
  const int n = std::min(joints, out.joints);
  for (int j = 0; j < n; ++j) {
    const JointCrossing& jc = joint[us(j)];
    if (jc.knots == 0) continue;
    const Blend b = blend_at(jc, out.t_s);
    if (b.w == 0 && b.dw == 0 && b.ddw == 0) continue;
    const auto k = us(j);
    // phi = g + w (p - g): phi' = g' + w' (p - g) + w (p' - g'),
    // phi'' = g'' + w'' (p - g) + 2 w' (p' - g') + w (p'' - g'').
    const double g = out.phi_rad[k], dg = out.dphi_radps[k], ddg = out.ddphi_radps2[k];
    const double e = b.p - g, de = b.dp - dg, dde = b.ddp - ddg;
    out.phi_rad[k] = g + b.w * e;
    out.dphi_radps[k] = dg + b.dw * e + b.w * de;
    out.ddphi_radps2[k] = ddg + b.ddw * e + 2 * b.dw * de + b.w * dde;
  }
}

}  // namespace snake3::gait
