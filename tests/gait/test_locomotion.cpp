// Inverse dynamics along the gait (Locomotion): the body rests on its supports, the torques
// satisfy eq. 40 and agree with the Newton-Euler recursion and eq. 48, energy balances (joint
// power = d(K + V)/dt - friction loss), friction obeys Coulomb with sticking, the three-support
// rule's effect on the torques, the paper's eqs. 29-30 in the quasi-static limit, and the
// qualitative results of section 5.1 (Fig. 5) and section 6.2 (Fig. 14).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <vector>

#include "gait_fixtures.hpp"
#include "snake3/gait/locomotion.hpp"

namespace snake3::gait {
namespace {

using namespace testing;

using std::size_t;
size_t us(int i) {
  return static_cast<size_t>(i);
}
constexpr double kPi = std::numbers::pi;

// Runs a gait at `rate_hz` and hands every sample to `visit`.
template <class Visit>
void run(const RobotParams& r, const GaitParams& g, const ContactParams& c, double rate_hz,
         double t_end, Visit visit) {
  const Trajectory tr(r, g);
  Locomotion loco(r, c);
  JointSample js;
  BodySample b;
  const double dt = 1.0 / rate_hz;
  const auto n = static_cast<long>(std::floor(t_end * rate_hz + 1e-9));
  for (long k = 0; k <= n; ++k) {
    tr.sample(static_cast<double>(k) * dt, js);
    loco.step(js, dt, b);
    visit(js, b, loco);
  }
}

// The supports are on the ground and stay there (zero vertical velocity and acceleration), no
// point is below it, and the normal forces push (K_n = 2, Table 1).
TEST(Locomotion, RestsOnItsSupports) {
  run(table1_robot(), table1_gait(), ContactParams{}, 100, 20,
      [](const JointSample&, const BodySample& b, const Locomotion&) {
        for (int p : {b.support_left, b.support_right}) {
          EXPECT_NEAR(b.kin.p[us(p)].z, 0, 1e-12);
          EXPECT_NEAR(b.kin.dp[us(p)].z, 0, 1e-12);
          EXPECT_NEAR(b.kin.ddp[us(p)].z, 0, 1e-10);
        }
        for (int p = 0; p <= 16; ++p) EXPECT_GT(b.kin.p[us(p)].z, -1e-12);
        EXPECT_GT(b.min_normal_n, 0.0) << "t " << b.t_s;
        EXPECT_FALSE(b.tipped);
        EXPECT_GE(b.stability_margin_m, 0.0);
        EXPECT_LT(std::abs(b.balance_residual_nm), 1e-10);
      });
}

// The torques from the Lagrange rows equal the Newton-Euler recursion's, which leaves no force
// or torque over at the head; eq. 48 with the same ground forces gives the same torques and the
// same head angular acceleration (so the contact constraints and eq. 48 agree).
TEST(Locomotion, AgreesWithNewtonEulerAndEq48) {
  for (SupportRule rule : {SupportRule::kOutermost, SupportRule::kMinimumNorm}) {
    ContactParams c;
    c.rule = rule;
    int checked = 0;
    run(table1_robot(), table1_gait(), c, 50, 20,
        [&](const JointSample& js, const BodySample& b, const Locomotion& loco) {
          NewtonEulerResult ne;
          loco.model().newton_euler(b.q, b.contact, ne);
          Eq48Result e48;
          solve_eq48(loco.model(), b.q, js.ddphi_radps2.data(), b.contact, e48);
          for (int k = 0; k < 15; ++k) {
            EXPECT_NEAR(ne.tau_nm[us(k)], b.tau_nm[us(k)], 1e-10);
            EXPECT_NEAR(e48.tau_nm[us(k)], b.tau_nm[us(k)], 1e-9);
          }
          EXPECT_NEAR(ne.head_torque_nm, 0, 1e-10);
          EXPECT_NEAR(ne.head_force_n.x, 0, 1e-10);
          EXPECT_NEAR(ne.head_force_n.z, 0, 1e-10);
          EXPECT_NEAR(e48.ddtheta1_radps2, b.q.ddtheta_radps2[0], 1e-9);
          EXPECT_NEAR(e48.ddrb_mps2.x, b.q.ddrb_mps2.x, 1e-9);
          EXPECT_NEAR(e48.ddrb_mps2.z, b.q.ddrb_mps2.z, 1e-9);
          ++checked;
        });
    EXPECT_EQ(checked, 1001);
  }
}

// Energy: joint power sum tau_k phi-dot_k = d(K + V)/dt - (friction power) - (normal power),
// checked by central differences between samples on the same supports.
TEST(Locomotion, EnergyBalance) {
  const RobotParams r = fum_robot();
  const double rate = 5000;
  std::vector<double> energy, power, t, ext;
  std::vector<long> key;
  run(r, fum_gait(), ContactParams{}, rate, 4,
      [&](const JointSample& js, const BodySample& b, const Locomotion& loco) {
        double p = 0;
        for (int k = 0; k < 8; ++k) p += b.tau_nm[us(k)] * js.dphi_radps[us(k)];
        double normal = 0;
        for (int e = 0; e < b.contact.count; ++e) {
          normal += b.contact.nz_n[us(e)] * b.kin.dp[us(b.contact.point[us(e)])].z;
        }
        energy.push_back(loco.model().kinetic_energy(b.q) + loco.model().potential_energy(b.q));
        power.push_back(p);
        ext.push_back(b.friction_power_w + normal);
        t.push_back(b.t_s);
        // Same supports, same sticking point and the same direction of sliding at each: between
        // such samples the motion is smooth (a change is an impact or a friction reversal).
        long mode = b.support_left * 100 + b.support_right;
        mode = mode * 64 + b.stick_point + 1;
        for (int e = 0; e < b.contact.count; ++e) {
          if (b.contact.point[us(e)] == b.stick_point) continue;
          mode = mode * 2 + (b.kin.dp[us(b.contact.point[us(e)])].x > 0 ? 1 : 0);
        }
        key.push_back(mode);
      });
  int checked = 0;
  double worst = 0, scale = 0;
  for (size_t k = 1; k + 1 < energy.size(); ++k) {
    if (key[k - 1] != key[k] || key[k + 1] != key[k]) continue;  // a support change: impact
    const double dE = (energy[k + 1] - energy[k - 1]) * rate / 2;
    worst = std::max(worst, std::abs(power[k] + ext[k] - dE));
    scale = std::max(scale, std::abs(power[k]));
    ++checked;
  }
  EXPECT_GT(checked, 15000);
  EXPECT_GT(scale, 0.01);
  EXPECT_LT(worst, 1e-5 * std::max(1.0, scale)) << "scale " << scale;
}

// Coulomb (eq. 28) with sticking: the sticking support stays within the cone and does not move;
// the sliding ones carry mu N against their velocity.
TEST(Locomotion, CoulombFrictionWithSticking) {
  ContactParams c;
  int sticking = 0;
  run(table1_robot(), table1_gait(), c, 100, 20,
      [&](const JointSample&, const BodySample& b, const Locomotion&) {
        for (int e = 0; e < b.contact.count; ++e) {
          const int p = b.contact.point[us(e)];
          const double N = b.contact.nz_n[us(e)];
          const double f = b.contact.fx_n[us(e)];
          const double v = b.kin.dp[us(p)].x;
          if (p == b.stick_point) {
            ++sticking;
            EXPECT_NEAR(v, 0, 1e-12);
            EXPECT_LE(std::abs(f), c.mu * N + 1e-9);
          } else if (std::abs(v) > 1e-6) {
            EXPECT_NEAR(f, -c.mu * N * (v > 0 ? 1 : -1), 1e-9);
          }
        }
        EXPECT_LE(b.friction_power_w, 1e-12);
      });
  EXPECT_GT(sticking, 1900);  // the paper's picture: one support sticks, the other slides
}

// s-dot > 0 crawls head first (toward -x in the paper's frame); reversing the wave reverses it.
TEST(Locomotion, PositiveWaveSpeedCrawlsHeadFirst) {
  for (double v : {0.05, -0.05}) {
    GaitParams g = fum_gait();
    g.wave_speed_mps = v;
    double x0 = 0, x1 = 0;
    run(fum_robot(), g, ContactParams{}, 100, 12,
        [&](const JointSample&, const BodySample& b, const Locomotion&) {
          if (b.t_s == 0) x0 = b.kin.com.x;
          x1 = b.kin.com.x;
        });
    if (v > 0) {
      EXPECT_LT(x1 - x0, -0.02);
    } else {
      EXPECT_GT(x1 - x0, 0.02);
    }
  }
}

// Three supports (Table 1 at the phases where head tip, middle and tail tip touch together):
// the load split is indeterminate. Both rules carry the same total load (the pose and hence the
// CoM acceleration are the same) but split it differently, and the torques differ: the paper's
// two outermost supports make the body a bridge over its whole length, the minimum-norm split
// (a rigid body on an elastic ground) lets the middle support carry its share.
TEST(Locomotion, ThreeSupportRuleChangesTheTorques) {
  ContactParams outer, spread;
  spread.rule = SupportRule::kMinimumNorm;
  std::vector<BodySample> a, b;
  run(table1_robot(), table1_gait(), outer, 10, 20,
      [&](const JointSample&, const BodySample& s, const Locomotion&) { a.push_back(s); });
  run(table1_robot(), table1_gait(), spread, 10, 20,
      [&](const JointSample&, const BodySample& s, const Locomotion&) { b.push_back(s); });
  ASSERT_EQ(a.size(), b.size());
  int three = 0;
  double worst_outer = 0, worst_spread = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    if (a[k].touching < 3) continue;
    ++three;
    EXPECT_EQ(a[k].contact.count, 2);
    EXPECT_GE(b[k].contact.count, 3);
    double na = 0, nb = 0;
    for (int e = 0; e < a[k].contact.count; ++e) na += a[k].contact.nz_n[us(e)];
    for (int e = 0; e < b[k].contact.count; ++e) nb += b[k].contact.nz_n[us(e)];
    EXPECT_NEAR(na, nb, 1e-9);
    worst_outer = std::max(worst_outer, std::abs(a[k].tau_nm[7]));
    worst_spread = std::max(worst_spread, std::abs(b[k].tau_nm[7]));
  }
  EXPECT_GT(three, 5);
  // Joint 8 (paper joint 9, the middle): a bridge of 1.6 m vs. two spans of 0.8 m.
  EXPECT_GT(worst_outer, 2.5);
  EXPECT_LT(worst_spread, 0.5 * worst_outer);
}

// Eqs. 29-30 lump every link's inertia force at the body's CoM; in the quasi-static limit (slow
// wave) they give the exact two-support normal forces, and they drift from them as the wave
// speeds up.
TEST(Locomotion, PaperNormalForcesInTheQuasiStaticLimit) {
  for (double accel : {0.0625 / 400, 0.0625 * 16}) {
    GaitParams g = table1_gait();
    g.accel_mps2 = accel;
    double worst = 0;
    run(table1_robot(), g, ContactParams{}, 20, 20,
        [&](const JointSample&, const BodySample& b, const Locomotion& loco) {
          if (b.contact.count != 2 || b.touching != 2) return;
          const int l = b.contact.point[0] == b.support_left ? 0 : 1;
          const NormalPair p =
              paper_normal_forces(loco.model().total_mass_kg(), 9.81, b.kin.com, b.kin.ddcom,
                                  b.kin.p[us(b.support_left)].x, b.kin.p[us(b.support_right)].x);
          worst = std::max(worst, std::abs(p.n1 - b.contact.nz_n[us(l)]));
          worst = std::max(worst, std::abs(p.n2 - b.contact.nz_n[us(1 - l)]));
        });
    if (accel < 0.001) {
      EXPECT_LT(worst, 1e-3);  // of about 16 N of weight
    } else {
      EXPECT_GT(worst, 1e-2);
    }
  }
}

// Section 5.1 / Fig. 5 (Table 1, the paper's two supports): the torques are periodic (one wave
// period at cruise, (L / K_n) / s-dot = 6.4 s, repeats them), the largest peak is at a joint near
// the body's middle (its CoM) and the peaks fall off toward both ends; paper joint 13 (our 12)
// peaks lower than paper joint 9 (our 8).
TEST(Locomotion, Section51TorquesPeriodicAndLargestNearTheCom) {
  const double rate = 100;
  std::vector<std::array<double, kMaxJoints>> tau;
  std::array<double, 15> peak{};
  run(table1_robot(), table1_gait(), ContactParams{}, rate, 20,
      [&](const JointSample&, const BodySample& b, const Locomotion&) {
        tau.push_back(b.tau_nm);
        for (size_t k = 0; k < 15; ++k) peak[k] = std::max(peak[k], std::abs(b.tau_nm[k]));
      });
  const auto P = static_cast<size_t>(6.4 * rate);
  double diff = 0;
  for (size_t k = 200; k + P < 1800; ++k) {  // cruise: t in [2, 18)
    for (size_t j = 0; j < 15; ++j) diff = std::max(diff, std::abs(tau[k][j] - tau[k + P][j]));
  }
  EXPECT_LT(diff, 1e-6);
  const auto top = static_cast<int>(std::max_element(peak.begin(), peak.end()) - peak.begin());
  EXPECT_GE(top + 1, 6);
  EXPECT_LE(top + 1, 10);
  for (int j = 0; j < top; ++j) EXPECT_LE(peak[us(j)], peak[us(j) + 1] + 1e-9) << j;
  for (int j = top; j + 1 < 15; ++j) EXPECT_GE(peak[us(j)] + 1e-9, peak[us(j) + 1]) << j;
  EXPECT_LT(peak[0], 0.3 * peak[us(top)]);
  EXPECT_LT(peak[14], 0.3 * peak[us(top)]);
  EXPECT_LT(peak[11], peak[7]);
}

// Section 6.2 / Fig. 14 (FUM Snake-3): with K_n < 2 the CoM height oscillates as the wave runs;
// with K_n = 2 it stays almost level. On the 16-link body K_n = 1 also tips (the CoM leaves its
// supports); K_n = 2 never does.
TEST(Locomotion, Fig14ComHeightOscillatesBelowTwoWaves) {
  const auto range = [](const RobotParams& robot, double kn, int* tips) {
    GaitParams g = table1_gait();
    g.body_length_m = 0;
    g.kn = kn;
    double lo = 1e9, hi = -1e9;
    *tips = 0;
    run(robot, g, ContactParams{}, 100, 20,
        [&](const JointSample&, const BodySample& b, const Locomotion&) {
          if (b.t_s < 2 || b.t_s > 18) return;
          lo = std::min(lo, b.kin.com.z);
          hi = std::max(hi, b.kin.com.z);
          *tips += b.tipped ? 1 : 0;
        });
    return hi - lo;
  };
  int t1 = 0, t15 = 0, t2 = 0;
  const double r1 = range(fum_robot(), 1.0, &t1), r15 = range(fum_robot(), 1.5, &t15);
  const double r2 = range(fum_robot(), 2.0, &t2);
  EXPECT_GT(r1, 2.5 * r2);
  EXPECT_GT(r15, 2.5 * r2);
  EXPECT_EQ(t2, 0);
  range(table1_robot(), 1.0, &t1);
  range(table1_robot(), 2.0, &t2);
  EXPECT_GT(t1, 0);
  EXPECT_EQ(t2, 0);
}

// Deterministic: the same inputs give bit-identical outputs.
TEST(Locomotion, Deterministic) {
  std::vector<double> a, b;
  for (auto* v : {&a, &b}) {
    run(fum_robot(), fum_gait(), ContactParams{}, 100, 12,
        [&](const JointSample&, const BodySample& s, const Locomotion&) {
          v->push_back(s.tau_nm[3]);
          v->push_back(s.q.rb_m.x);
        });
  }
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace snake3::gait
