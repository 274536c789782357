// The body model (paper sections 3-4, Appendix): kinematics against finite differences, the
// Appendix's M, H, G, F, S against an independent Newton-Euler recursion on random states and
// ground forces, M symmetric positive definite and equal to the Hessian of the kinetic energy,
// eq. 48 against the full eq. 40, and the corrected eqs. 22 and 29-30.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstddef>
#include <random>

#include "snake3/gait/model.hpp"

namespace snake3::gait {
namespace {

using std::size_t;
size_t us(int i) {
  return static_cast<size_t>(i);
}

// A chain with unequal links, offsets and inertias, so that no printed typo hides behind
// symmetry (e.g. ^pM's l_j vs l_i is invisible for equal lengths).
RobotParams irregular(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.5, 1.5);
  RobotParams r = RobotParams::uniform_rods(n, 0.1, 0.1);
  for (int j = 0; j < n; ++j) {
    r.link_length_m[us(j)] = 0.1 * u(rng);
    r.link_mass_kg[us(j)] = 0.1 * u(rng);
    r.com_offset_m[us(j)] = r.link_length_m[us(j)] * 0.4 * u(rng);
    r.inertia_kgm2[us(j)] = r.link_mass_kg[us(j)] * 1e-3 * u(rng);
  }
  return r;
}

BodyState random_state(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  BodyState q;
  q.links = n;
  for (int j = 0; j < n; ++j) {
    q.theta_rad[us(j)] = 1.2 * u(rng);
    q.dtheta_radps[us(j)] = 2 * u(rng);
    q.ddtheta_radps2[us(j)] = 5 * u(rng);
  }
  q.rb_m = {u(rng), u(rng)};
  q.drb_mps = {u(rng), u(rng)};
  q.ddrb_mps2 = {u(rng), u(rng)};
  return q;
}

ContactForces random_forces(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  ContactForces f;
  f.count = 3;
  f.point = {0, n / 2, n};  // head tip, a joint, the tail tip
  for (int e = 0; e < 3; ++e) {
    f.fx_n[us(e)] = u(rng);
    f.nz_n[us(e)] = 2 + u(rng);
  }
  return f;
}

// Eqs. 11-14, 17-20 (19-20 corrected) are the time derivatives of eqs. 9-10, 15-16: propagate a
// state along its own velocities and accelerations and difference the positions.
TEST(Kinematics, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(1);
  const BodyModel model(irregular(7, rng), 9.81);
  const BodyState q = random_state(7, rng);
  const auto at = [&](double h) {
    BodyState s = q;
    for (int j = 0; j < 7; ++j) {
      s.theta_rad[us(j)] += q.dtheta_radps[us(j)] * h + 0.5 * q.ddtheta_radps2[us(j)] * h * h;
      s.dtheta_radps[us(j)] += q.ddtheta_radps2[us(j)] * h;
    }
    s.rb_m.x += q.drb_mps.x * h + 0.5 * q.ddrb_mps2.x * h * h;
    s.rb_m.z += q.drb_mps.z * h + 0.5 * q.ddrb_mps2.z * h * h;
    s.drb_mps.x += q.ddrb_mps2.x * h;
    s.drb_mps.z += q.ddrb_mps2.z * h;
    BodyKinematics k;
    model.kinematics(s, k);
    return k;
  };
  const double h = 1e-5;
  const BodyKinematics a = at(-h), b = at(0), c = at(h);
  for (int j = 0; j < 7; ++j) {
    const auto J = us(j);
    EXPECT_NEAR(b.dc[J].x, (c.c[J].x - a.c[J].x) / (2 * h), 1e-7);
    EXPECT_NEAR(b.dc[J].z, (c.c[J].z - a.c[J].z) / (2 * h), 1e-7);
    EXPECT_NEAR(b.ddc[J].x, (c.c[J].x - 2 * b.c[J].x + a.c[J].x) / (h * h), 1e-3);
    EXPECT_NEAR(b.ddc[J].z, (c.c[J].z - 2 * b.c[J].z + a.c[J].z) / (h * h), 1e-3);
    EXPECT_NEAR(b.ddc[J].x, (c.dc[J].x - a.dc[J].x) / (2 * h), 1e-7);
    EXPECT_NEAR(b.ddc[J].z, (c.dc[J].z - a.dc[J].z) / (2 * h), 1e-7);
  }
  for (int p = 0; p <= 7; ++p) {
    const auto P = us(p);
    EXPECT_NEAR(b.dp[P].x, (c.p[P].x - a.p[P].x) / (2 * h), 1e-7);
    EXPECT_NEAR(b.ddp[P].z, (c.dp[P].z - a.dp[P].z) / (2 * h), 1e-7);
  }
  EXPECT_NEAR(b.ddcom.z, (c.dcom.z - a.dcom.z) / (2 * h), 1e-7);
  EXPECT_NEAR(b.dcom.x, (c.com.x - a.com.x) / (2 * h), 1e-7);
}

// Eq. 22 corrected: for equal uniform links the CoM is the mean of the link midpoints, i.e. the
// joint points with the two end points at half weight, not the plain mean of eq. 9's points.
TEST(Kinematics, BodyComIsMassWeightedNotMeanOfJoints) {
  std::mt19937 rng(2);
  const BodyModel model(RobotParams::uniform_rods(16, 0.1, 0.1), 9.81);
  const BodyState q = random_state(16, rng);
  BodyKinematics k;
  model.kinematics(q, k);
  double mid = 0, joints = 0;
  for (int p = 0; p <= 16; ++p) mid += (p == 0 || p == 16 ? 0.5 : 1.0) * k.p[us(p)].z;
  for (int p = 0; p < 16; ++p) joints += k.p[us(p)].z;  // eq. 22 as printed: (1/n) sum x_i
  EXPECT_NEAR(k.com.z, mid / 16, 1e-12);
  EXPECT_GT(std::abs(k.com.z - joints / 16), 1e-3);
}

TEST(Lagrange, MassMatrixSymmetricPositiveDefinite) {
  std::mt19937 rng(3);
  for (int n : {2, 5, 9, 16, 32}) {
    const BodyModel model(irregular(n, rng), 9.81);
    const BodyState q = random_state(n, rng);
    LagrangeTerms t;
    model.lagrange_terms(q, ContactForces{}, t);
    ASSERT_EQ(t.M.rows(), n + 2);
    EXPECT_LT((t.M - t.M.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    Eigen::LLT<MatQ> llt(t.M);
    EXPECT_EQ(llt.info(), Eigen::Success) << "n " << n;
    EXPECT_GT(t.M.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff(), 0.0);
  }
}

// M is the Hessian of the kinetic energy in q-dot: K(q-dot) = q-dot' M q-dot / 2, checked by
// polarization on the energy computed from the CoM velocities (eqs. 17-18, 36).
TEST(Lagrange, MassMatrixIsTheKineticEnergyHessian) {
  std::mt19937 rng(4);
  const int n = 6;
  const BodyModel model(irregular(n, rng), 9.81);
  BodyState q = random_state(n, rng);
  LagrangeTerms t;
  model.lagrange_terms(q, ContactForces{}, t);
  const auto K = [&](const VecQ& v) {
    BodyState s = q;
    for (int j = 0; j < n; ++j) s.dtheta_radps[us(j)] = v(j);
    s.drb_mps = {v(n), v(n + 1)};
    return model.kinetic_energy(s);
  };
  for (int a = 0; a < n + 2; ++a) {
    for (int b = 0; b < n + 2; ++b) {
      VecQ ea = VecQ::Zero(n + 2), eb = VecQ::Zero(n + 2);
      ea(a) = 1;
      eb(b) = 1;
      const double mab = K(ea + eb) - K(ea) - K(eb);
      EXPECT_NEAR(t.M(a, b), a == b ? 2 * K(ea) : mab, 1e-13) << a << "," << b;
    }
  }
}

// The second formulation: Newton-Euler from the tail leaves a head force and torque; the
// Appendix's residual M q'' + H + F + G + S - B tau must equal exactly that wrench's generalized
// force (rows x_b, z_b: the head force; row theta_1: the head torque; other rows zero) for any
// state, acceleration and ground forces. This fails for the printed ^pG and ^pS and for ^pM's
// l_j (unequal links).
TEST(Lagrange, AgreesWithNewtonEulerOnRandomStates) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 2 + trial % 15;
    const BodyModel model(irregular(n, rng), 9.81);
    const BodyState q = random_state(n, rng);
    const ContactForces f = random_forces(n, rng);
    NewtonEulerResult ne;
    model.newton_euler(q, f, ne);
    VecQ r;
    model.residual(q, f, ne.tau_nm.data(), r);
    double scale = 1;
    for (int j = 0; j < n - 1; ++j) scale = std::max(scale, std::abs(ne.tau_nm[us(j)]));
    EXPECT_NEAR(r(0), ne.head_torque_nm, 1e-12 * scale) << "n " << n;
    for (int j = 1; j < n; ++j) EXPECT_NEAR(r(j), 0.0, 1e-12 * scale) << "n " << n << " j " << j;
    EXPECT_NEAR(r(n), ne.head_force_n.x, 1e-12 * scale);
    EXPECT_NEAR(r(n + 1), ne.head_force_n.z, 1e-12 * scale);
  }
}

// Power balance of eq. 40 on an arbitrary motion: the generalized forces' power equals
// d(K + V)/dt (checked by central differences along the motion).
TEST(Lagrange, PowerBalance) {
  std::mt19937 rng(6);
  const int n = 8;
  const BodyModel model(irregular(n, rng), 9.81);
  const BodyState q0 = random_state(n, rng);
  const auto at = [&](double t) {
    BodyState s = q0;
    for (int j = 0; j < n; ++j) {
      const double w = 1.0 + j;
      s.theta_rad[us(j)] = q0.theta_rad[us(j)] + 0.3 * std::sin(w * t);
      s.dtheta_radps[us(j)] = 0.3 * w * std::cos(w * t);
      s.ddtheta_radps2[us(j)] = -0.3 * w * w * std::sin(w * t);
    }
    s.rb_m = {0.2 * std::sin(t), 0.1 * std::cos(2 * t)};
    s.drb_mps = {0.2 * std::cos(t), -0.2 * std::sin(2 * t)};
    s.ddrb_mps2 = {-0.2 * std::sin(t), -0.4 * std::cos(2 * t)};
    return s;
  };
  const double t = 0.37, h = 1e-5;
  const BodyState q = at(t);
  LagrangeTerms terms;
  model.lagrange_terms(q, ContactForces{}, terms);
  VecQ qd(n + 2), qdd(n + 2);
  for (int j = 0; j < n; ++j) {
    qd(j) = q.dtheta_radps[us(j)];
    qdd(j) = q.ddtheta_radps2[us(j)];
  }
  qd(n) = q.drb_mps.x;
  qd(n + 1) = q.drb_mps.z;
  qdd(n) = q.ddrb_mps2.x;
  qdd(n + 1) = q.ddrb_mps2.z;
  const double power = qd.dot(terms.M * qdd + terms.H + terms.G);
  const auto E = [&](double tt) {
    const BodyState s = at(tt);
    return model.kinetic_energy(s) + model.potential_energy(s);
  };
  EXPECT_NEAR(power, (E(t + h) - E(t - h)) / (2 * h), 1e-6);
}

// Eq. 48 (with its companions 44-47 corrected) solves the same eq. 40: its torques and head
// accelerations make the full residual vanish.
TEST(Eq48, SolvesEq40) {
  std::mt19937 rng(7);
  const int n = 9;
  const BodyModel model(irregular(n, rng), 9.81);
  BodyState q = random_state(n, rng);
  const ContactForces f = random_forces(n, rng);
  std::array<double, kMaxJoints> ddphi{};
  for (int k = 0; k + 1 < n; ++k)
    ddphi[us(k)] = q.ddtheta_radps2[us(k) + 1] - q.ddtheta_radps2[us(k)];
  Eq48Result r;
  solve_eq48(model, q, ddphi.data(), f, r);
  BodyState s = q;
  s.ddtheta_radps2[0] = r.ddtheta1_radps2;
  for (int k = 0; k + 1 < n; ++k)
    s.ddtheta_radps2[us(k) + 1] = s.ddtheta_radps2[us(k)] + ddphi[us(k)];
  s.ddrb_mps2 = r.ddrb_mps2;
  VecQ res;
  model.residual(s, f, r.tau_nm.data(), res);
  EXPECT_LT(res.cwiseAbs().maxCoeff(), 1e-11);
  NewtonEulerResult ne;
  model.newton_euler(s, f, ne);
  for (int k = 0; k + 1 < n; ++k) EXPECT_NEAR(ne.tau_nm[us(k)], r.tau_nm[us(k)], 1e-11);
  EXPECT_NEAR(ne.head_torque_nm, 0, 1e-11);
  EXPECT_NEAR(ne.head_force_n.x, 0, 1e-11);
}

// Eqs. 29-30 for a body at rest: the weight splits by the lever rule.
TEST(PaperNormalForces, LeverRuleAtRest) {
  const NormalPair p = paper_normal_forces(2.0, 10.0, {0.3, 0.1}, {0, 0}, 0.0, 1.0);
  EXPECT_NEAR(p.n1, 14.0, 1e-12);
  EXPECT_NEAR(p.n2, 6.0, 1e-12);
}

}  // namespace
}  // namespace snake3::gait
