#include "snake3/gait/locomotion.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace snake3::gait {

namespace {
using std::size_t;
size_t us(int i) {
  return static_cast<size_t>(i);
}

double wrap_pi(double a) {
  constexpr double kTwoPi = 2 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, kTwoPi);
  if (a < 0) a += kTwoPi;
  return a - std::numbers::pi;
}

double cross3(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x - o.x) * (b.z - o.z) - (a.z - o.z) * (b.x - o.x);
}

// Parameter of the CoM's projection on segment a-b (0 at a, 1 at b).
double projection(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double dx = b.x - a.x;
  const double dz = b.z - a.z;
  return ((c.x - a.x) * dx + (c.z - a.z) * dz) / (dx * dx + dz * dz);
}

double sgn(double v) {
  return v > 1e-9 ? 1.0 : (v < -1e-9 ? -1.0 : 0.0);
}
}  // namespace

Locomotion::Locomotion(const RobotParams& robot, const ContactParams& contact)
    : model_(robot, contact.gravity_mps2), contact_(contact), n_(robot.links) {
  terms_.M.setZero(n_ + 2, n_ + 2);
  iq_.setZero(n_ + 2);
  reset();
}

void Locomotion::reset(double x_b0_m, double theta1_hint_rad) {
  started_ = false;
  x0_ = x_b0_m;
  hint_ = theta1_hint_rad;
  xb_ = x_b0_m;
  dxb_ = ddxb_ = 0;
  anchor_ = -1;
  prev_left_ = prev_right_ = -1;
}

Locomotion::Solve Locomotion::solve_forces(int stick, const std::array<double, kMaxPoints>& sigma,
                                           double ddxb) {
  // Rigid-body rows of eq. 40 (x_b, z_b, sum of theta rows = moment about the head tip), with
  // the inertial side Iq = M q'' + H + G and the ground's generalized force on the other:
  //   sum_p A_rp N_p + A_rw w = Iq_r.
  // N_p: normal force at load point p, friction sigma_p N_p when p slides. w: the sticking
  // friction (stick >= 0) or x_b'' (every support slides).
  const int n = n_;
  const double mtot = model_.total_mass_kg();
  double iq_x = iq_(n), iq_z = iq_(n + 1), iq_m = 0;
  double mx_m = 0;  // M(sum theta, x_b)
  for (int j = 0; j < n; ++j) {
    iq_m += iq_(j);
    mx_m += terms_.M(j, n);
  }
  if (stick >= 0) {  // x_b'' is known: move it to the inertial side
    iq_x += mtot * ddxb;
    iq_m += mx_m * ddxb;
  }
  std::array<double, kMaxPoints> ax{}, az{}, am{};
  for (int e = 0; e < load_count_; ++e) {
    const int p = load_[us(e)];
    const double s = p == stick ? 0.0 : sigma[us(p)];
    ax[us(e)] = s;
    az[us(e)] = 1;
    am[us(e)] = arm_x_[us(p)] - arm_z_[us(p)] * s;  // (x_p - x_b) N - (z_p - z_b) f
  }
  double wx = 0, wz = 0, wm = 0;
  if (stick >= 0) {
    wx = 1;
    wm = -arm_z_[us(stick)];
  } else {
    wx = -mtot;
    wm = -mx_m;
  }
  // Eliminate w with the x row (wx != 0), leaving two rows in the normal forces.
  std::array<double, kMaxPoints> bz{}, bm{};
  for (int e = 0; e < load_count_; ++e) {
    bz[us(e)] = az[us(e)] - wz * ax[us(e)] / wx;
    bm[us(e)] = am[us(e)] - wm * ax[us(e)] / wx;
  }
  const double rz = iq_z - wz * iq_x / wx;
  const double rm = iq_m - wm * iq_x / wx;
  // Minimum-norm solution N = B^T (B B^T)^-1 r (exact for two supports).
  double g11 = 0, g12 = 0, g22 = 0;
  for (int e = 0; e < load_count_; ++e) {
    g11 += bz[us(e)] * bz[us(e)];
    g12 += bz[us(e)] * bm[us(e)];
    g22 += bm[us(e)] * bm[us(e)];
  }
  const double det = g11 * g22 - g12 * g12;
  Solve out;
  if (!(std::abs(det) > 1e-18 * (g11 * g22 + 1e-300))) return out;
  const double y1 = (g22 * rz - g12 * rm) / det;
  const double y2 = (g11 * rm - g12 * rz) / det;
  double sx = 0;
  for (int e = 0; e < load_count_; ++e) {
    out.n[us(e)] = bz[us(e)] * y1 + bm[us(e)] * y2;
    sx += ax[us(e)] * out.n[us(e)];
  }
  out.w = (iq_x - sx) / wx;
  out.ok = true;
  return out;
}

void Locomotion::step(const JointSample& shape, double dt_s, BodySample& out) {
  const int n = n_;
  const ContactParams& cp = contact_;
  // Shape: Phi_j = theta_j - theta_1 = phi_1 + ... + phi_{j-1} (eq. 6 / eq. 42), and rates.
  std::array<double, kMaxLinks> Ph{}, dPh{}, ddPh{};
  for (int j = 1; j < n; ++j) {
    Ph[us(j)] = Ph[us(j) - 1] + shape.phi_rad[us(j) - 1];
    dPh[us(j)] = dPh[us(j) - 1] + shape.dphi_radps[us(j) - 1];
    ddPh[us(j)] = ddPh[us(j) - 1] + shape.ddphi_radps2[us(j) - 1];
  }
  // Points and CoM in the shape frame (theta_1 = 0, head tip at the origin).
  std::array<Vec2, kMaxPoints> Q{};
  Vec2 C{0, 0};
  {
    BodyState s;
    s.links = n;
    for (int j = 0; j < n; ++j) s.theta_rad[us(j)] = Ph[us(j)];
    BodyKinematics k;
    model_.kinematics(s, k);
    for (int p = 0; p <= n; ++p) Q[us(p)] = k.p[us(p)];
    C = k.com;
  }
  // Convex hull (Andrew's monotone chain, counter-clockwise, collinear points dropped).
  std::array<int, kMaxPoints> order{};
  for (int p = 0; p <= n; ++p) order[us(p)] = p;
  std::sort(order.begin(), order.begin() + n + 1, [&](int a, int b) {
    return Q[us(a)].x < Q[us(b)].x || (Q[us(a)].x == Q[us(b)].x && Q[us(a)].z < Q[us(b)].z);
  });
  std::array<int, 2 * kMaxPoints> hull{};
  int h = 0;
  for (int i = 0; i <= n; ++i) {
    const int p = order[us(i)];
    while (h >= 2 && cross3(Q[us(hull[us(h) - 2])], Q[us(hull[us(h) - 1])], Q[us(p)]) <= 1e-14) --h;
    hull[us(h++)] = p;
  }
  for (int i = n - 1, lower = h + 1; i >= 0; --i) {
    const int p = order[us(i)];
    while (h >= lower &&
           cross3(Q[us(hull[us(h) - 2])], Q[us(hull[us(h) - 1])], Q[us(p)]) <= 1e-14) {
      --h;
    }
    hull[us(h++)] = p;
  }
  --h;  // the last point repeats the first
  // The resting edge: keep the previous supports while they are a hull edge under the CoM;
  // otherwise the stable edge (CoM projects inside it) whose angle is nearest the last theta_1.
  int left = -1, right = -1;
  double best = 1e300;
  bool prev_is_edge = false;
  for (int e = 0; e < h; ++e) {
    const int a = hull[us(e)];
    const int b = hull[us((e + 1) % h)];
    const double t = projection(Q[us(a)], Q[us(b)], C);
    if (t < 0 || t > 1) continue;
    if (a == prev_left_ && b == prev_right_) prev_is_edge = true;
    const double ang = -std::atan2(Q[us(b)].z - Q[us(a)].z, Q[us(b)].x - Q[us(a)].x);
    const double dist = std::abs(wrap_pi(ang - hint_));
    if (dist < best) {
      best = dist;
      left = a;
      right = b;
    }
  }
  out.tipped = false;
  if (started_ && prev_left_ >= 0) {
    const double t = projection(Q[us(prev_left_)], Q[us(prev_right_)], C);
    out.tipped = t < 0 || t > 1;
  }
  if (prev_is_edge) {
    left = prev_left_;
    right = prev_right_;
  }
  const double theta1 = -std::atan2(Q[us(right)].z - Q[us(left)].z, Q[us(right)].x - Q[us(left)].x);

  // Pose, velocity and acceleration from the two supports' zero vertical motion:
  //   z_p'  = z_b'  + theta_1'  C_p + K_p  = 0,   C_p = sum_{j<p} l_j cos theta_j,
  //   z_p'' = z_b'' + theta_1'' C_p + K2_p = 0,   for p = left, right.
  BodyState& q = q_;
  q.links = n;
  std::array<double, kMaxPoints> Cp{}, Sp{}, Kp{};
  for (int j = 0; j < n; ++j) q.theta_rad[us(j)] = theta1 + Ph[us(j)];
  for (int j = 0; j < n; ++j) {
    const double l = model_.length_m(j);
    Cp[us(j) + 1] = Cp[us(j)] + l * std::cos(q.theta_rad[us(j)]);
    Sp[us(j) + 1] = Sp[us(j)] + l * std::sin(q.theta_rad[us(j)]);
    Kp[us(j) + 1] = Kp[us(j)] + l * std::cos(q.theta_rad[us(j)]) * dPh[us(j)];
  }
  const double span = Cp[us(right)] - Cp[us(left)];
  const double dth1 = -(Kp[us(right)] - Kp[us(left)]) / span;
  for (int j = 0; j < n; ++j) q.dtheta_radps[us(j)] = dth1 + dPh[us(j)];
  std::array<double, kMaxPoints> K2{};
  for (int j = 0; j < n; ++j) {
    const double l = model_.length_m(j);
    const double w = q.dtheta_radps[us(j)];
    K2[us(j) + 1] = K2[us(j)] + l * (std::cos(q.theta_rad[us(j)]) * ddPh[us(j)] -
                                     std::sin(q.theta_rad[us(j)]) * w * w);
  }
  const double ddth1 = -(K2[us(right)] - K2[us(left)]) / span;
  for (int j = 0; j < n; ++j) q.ddtheta_radps2[us(j)] = ddth1 + ddPh[us(j)];
  q.rb_m.z = -Sp[us(left)];
  q.drb_mps.z = -Kp[us(left)] - dth1 * Cp[us(left)];
  q.ddrb_mps2.z = -K2[us(left)] - ddth1 * Cp[us(left)];

  // Horizontal rates of each point relative to the head tip:
  //   x_p' = x_b' - S1_p,  x_p'' = x_b'' - S2_p.
  std::array<double, kMaxPoints> S1{}, S2{};
  for (int j = 0; j < n; ++j) {
    const double l = model_.length_m(j);
    const double c = std::cos(q.theta_rad[us(j)]);
    const double s = std::sin(q.theta_rad[us(j)]);
    const double w = q.dtheta_radps[us(j)];
    S1[us(j) + 1] = S1[us(j)] + l * s * w;
    S2[us(j) + 1] = S2[us(j)] + l * (s * q.ddtheta_radps2[us(j)] + c * w * w);
  }
  for (int p = 0; p <= n; ++p) {
    arm_x_[us(p)] = Cp[us(p)];
    arm_z_[us(p)] = Sp[us(p)];
  }
  // Touching points and the load-carrying set (the support rule).
  out.touching = 0;
  load_count_ = 0;
  for (int p = 0; p <= n; ++p) {
    const double z = q.rb_m.z + Sp[us(p)];
    const bool touch = z < cp.touch_tolerance_m || p == left || p == right;
    if (!touch) continue;
    ++out.touching;
    if (cp.rule == SupportRule::kMinimumNorm || p == left || p == right) {
      load_[us(load_count_++)] = p;
    }
  }

  // Inertial side of eq. 40 without x_b'' (it enters linearly).
  q.ddrb_mps2.x = 0;
  model_.lagrange_terms(q, ContactForces{}, terms_);
  {
    VecQ qdd(n + 2);
    for (int j = 0; j < n; ++j) qdd(j) = q.ddtheta_radps2[us(j)];
    qdd(n) = 0;
    qdd(n + 1) = q.ddrb_mps2.z;
    iq_.noalias() = terms_.M * qdd;
    iq_ += terms_.H + terms_.G;
  }

  // Try each load point as the sticking one (the current anchor first); keep a feasible one.
  const double mu = cp.mu;
  std::array<double, kMaxPoints> sigma{};
  int chosen = -1;
  Solve sol;
  double best_n = -1;
  for (int pass = 0; pass < 2 && chosen < 0; ++pass) {
    for (int e = 0; e < load_count_; ++e) {
      const int c = load_[us(e)];
      if ((pass == 0) != (c == anchor_)) continue;
      const double dxb = S1[us(c)];  // x_c' = 0
      for (int f = 0; f < load_count_; ++f) {
        const int p = load_[us(f)];
        sigma[us(p)] = -mu * sgn(dxb - S1[us(p)]);
      }
      const Solve s = solve_forces(c, sigma, S2[us(c)]);
      if (!s.ok) continue;
      const double nc = s.n[us(e)];
      const bool feasible = nc >= 0 && std::abs(s.w) <= mu * nc * (1 + 1e-9) + 1e-12;
      if (feasible && (pass == 0 || nc > best_n)) {
        chosen = c;
        sol = s;
        best_n = nc;
        if (pass == 0) break;
      }
    }
  }
  double dxb = 0, ddxb = 0;
  if (chosen >= 0) {
    dxb = S1[us(chosen)];
    ddxb = S2[us(chosen)];
    for (int f = 0; f < load_count_; ++f) {
      const int p = load_[us(f)];
      sigma[us(p)] = -mu * sgn(dxb - S1[us(p)]);
    }
  } else {
    dxb = started_ ? dxb_ + ddxb_ * dt_s : 0.0;  // every support slides: integrate x_b''
    for (int f = 0; f < load_count_; ++f) {
      const int p = load_[us(f)];
      sigma[us(p)] = -mu * sgn(dxb - S1[us(p)]);
    }
    sol = solve_forces(-1, sigma, 0);
    ddxb = sol.w;
  }
  // x_b: from the anchor while a support sticks, integrated while all slide.
  double xb = x0_;
  if (started_) xb = xb_ + 0.5 * (dxb_ + dxb) * dt_s;
  if (chosen >= 0) {
    if (chosen != anchor_ || !started_) anchor_x_ = xb + Cp[us(chosen)];
    xb = anchor_x_ - Cp[us(chosen)];
  }
  q.rb_m.x = xb;
  q.drb_mps.x = dxb;
  q.ddrb_mps2.x = ddxb;

  // Ground forces at the load points.
  out.contact.count = load_count_;
  out.min_normal_n = 1e300;
  out.friction_power_w = 0;
  for (int e = 0; e < load_count_; ++e) {
    const int p = load_[us(e)];
    const double N = sol.n[us(e)];
    out.contact.point[us(e)] = p;
    out.contact.nz_n[us(e)] = N;
    out.contact.fx_n[us(e)] = p == chosen ? sol.w : sigma[us(p)] * N;
    out.min_normal_n = std::min(out.min_normal_n, N);
    out.friction_power_w += out.contact.fx_n[us(e)] * (dxb - S1[us(p)]);
  }
  // Joint torques from the theta rows of eq. 40: D tau = Iq - Q (rows j = 0..n-1), inverted by a
  // running sum from the head: tau_k = -sum_{j<=k} rhs_j; the last row is the check.
  double run = 0;
  for (int j = 0; j < n; ++j) {
    double rhs = iq_(j) + terms_.M(j, n) * ddxb;
    const double l = model_.length_m(j);
    const double c = std::cos(q.theta_rad[us(j)]);
    const double s = std::sin(q.theta_rad[us(j)]);
    for (int e = 0; e < load_count_; ++e) {
      if (out.contact.point[us(e)] > j) {
        rhs -= l * (-s * out.contact.fx_n[us(e)] + c * out.contact.nz_n[us(e)]);
      }
    }
    run += rhs;
    if (j < n - 1) out.tau_nm[us(j)] = -run;
  }
  out.balance_residual_nm = run;
  out.joints = n - 1;
  out.t_s = shape.t_s;
  out.q = q;
  model_.kinematics(q, out.kin);
  out.support_left = left;
  out.support_right = right;
  out.stick_point = chosen;
  out.stability_margin_m =
      std::min(out.kin.com.x - out.kin.p[us(left)].x, out.kin.p[us(right)].x - out.kin.com.x);

  started_ = true;
  xb_ = xb;
  dxb_ = dxb;
  ddxb_ = ddxb;
  anchor_ = chosen;
  prev_left_ = left;
  prev_right_ = right;
  hint_ = theta1;
}

}  // namespace snake3::gait
