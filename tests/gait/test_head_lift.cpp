// The head lift: the held pose checked against hand statics, the joint range, the torque and the
// balance (with the most links feasible); LiveGait blends it in and out without a jump in angle,
// speed or acceleration, its speeds are its angles' derivatives, and lowering returns to the
// wave where it is then.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <numbers>

#include "gait_fixtures.hpp"
#include "snake3/gait/head_lift.hpp"
#include "snake3/gait/live_gait.hpp"

namespace snake3::gait {
namespace {

using namespace testing;

constexpr double kPi = std::numbers::pi;
constexpr double kG = 9.81;

ContactParams contact() {
  ContactParams c;
  c.gravity_mps2 = kG;
  return c;
}
Limits limits(double margin) {
  Limits l;
  l.torque_margin = margin;
  return l;
}

TEST(HeadLift, TheHeldPoseIsTheCantileverAtTheCosineOfItsAngle) {
  const RobotParams r = fum_robot();
  const double l = r.link_length_m[0];
  const double m = r.link_mass_kg[0];
  const double beta = 30.0 * kPi / 180.0;
  for (int k = 1; k <= 4; ++k) {
    SCOPED_TRACE("links " + std::to_string(k));
    const HeadLiftCheck c = check_head_lift(r, contact(), limits(0.2), k, beta);
    EXPECT_TRUE(c.ok()) << to_string(c.limit);
    EXPECT_NEAR(c.holding_torque_nm, m * kG * l * k * k / 2.0 * std::cos(beta), 1e-6);
    EXPECT_NEAR(c.head_clear_m, k * l * std::sin(beta), 1e-6);
    EXPECT_GT(c.lowest_lifted_m, kLiftClearanceM);
    EXPECT_GT(c.stability_margin_m, 0.0);
    EXPECT_EQ(c.most_links, 4);
  }
  // Two links at 30 deg: 0.197 N m, the head tip 74 mm clear.
  const HeadLiftCheck two = check_head_lift(r, contact(), limits(0.2), 2, beta);
  EXPECT_NEAR(two.holding_torque_nm, 0.197, 0.001);
  EXPECT_NEAR(two.head_clear_m, 0.0744, 0.0005);
}

TEST(HeadLift, ALiftBeyondALimitIsRefusedNamingItAndTheMostLinksFeasible) {
  const RobotParams r = fum_robot();
  const double beta = 30.0 * kPi / 180.0;
  // Five links: their CoM lies ahead of joint 5 with the rest of the body, so the body tips
  // forward onto its head: the lifted links cannot be held clear.
  const HeadLiftCheck five = check_head_lift(r, contact(), limits(0.2), 5, beta);
  EXPECT_FALSE(five.ok());
  EXPECT_EQ(five.limit, HeadLiftCheck::Limit::kClearance) << to_string(five.limit);
  EXPECT_NEAR(five.value, 0.0, 1e-6);
  EXPECT_EQ(five.most_links, 4);
  // A weaker servo (0.7 N m usable): four links need 0.787 N m at joint 4.
  const HeadLiftCheck weak = check_head_lift(r, contact(), limits(1.0 - 0.7 / 1.5), 4, beta);
  EXPECT_EQ(weak.limit, HeadLiftCheck::Limit::kJointTorque) << to_string(weak.limit);
  EXPECT_EQ(weak.joint, 4);
  EXPECT_NEAR(weak.value, 0.909 * std::cos(beta), 0.002);
  EXPECT_NEAR(weak.limit_value, 0.7, 1e-9);
  EXPECT_EQ(weak.most_links, 3);
  // 70 deg is beyond half the 125 deg range.
  const HeadLiftCheck steep = check_head_lift(r, contact(), limits(0.2), 2, 70.0 * kPi / 180.0);
  EXPECT_EQ(steep.limit, HeadLiftCheck::Limit::kJointRange);
  EXPECT_NEAR(steep.limit_value, 62.5 * kPi / 180.0, 1e-12);
  EXPECT_EQ(steep.most_links, 0);
  EXPECT_EQ(check_head_lift(r, contact(), limits(0.2), 0, beta).limit,
            HeadLiftCheck::Limit::kLinks);
  EXPECT_EQ(check_head_lift(r, contact(), limits(0.2), 9, beta).limit,
            HeadLiftCheck::Limit::kLinks);
  EXPECT_EQ(check_head_lift(r, contact(), limits(0.2), 2, std::nan("")).limit,
            HeadLiftCheck::Limit::kAngle);
}

TEST(HeadLift, BlendsInAndOutWithoutAJumpAndLowersBackIntoTheWave) {
  const RobotParams r = fum_robot();
  GaitParams g = fum_gait();
  g.duration_s = 0;  // until stopped
  const LiveGait wave(r, g);
  LiveGait lg(r, g);
  const double beta = kDefaultLiftAngleRad;
  ASSERT_EQ(lg.lift_head(5.0, 2, beta, 1.5), RetargetRefusal::kNone);
  EXPECT_EQ(lg.can_lift_head(5.5, 2, beta, 1.5), RetargetRefusal::kLiftBlending);
  EXPECT_EQ(lg.can_lower_head(6.0, 1.5), RetargetRefusal::kLiftBlending);
  EXPECT_EQ(lg.can_lift_head(7.0, 3, beta, 1.5), RetargetRefusal::kLifted);
  EXPECT_EQ(lg.can_lift_head(7.0, 9, beta, 1.5), RetargetRefusal::kBadParams);
  const auto pose = head_lift_pose(8, 2, beta);

  JointSample a, b, w;
  const double h = 1e-5;
  bool lowered = false;
  for (double t = 4.0; t < 13.0; t += 0.0173) {
    if (!lowered && t > 9.9) {  // as the loop does: the lowering planned a little ahead
      EXPECT_EQ(lg.can_lower_head(10.0, 0.0), RetargetRefusal::kBadParams);
      ASSERT_EQ(lg.lower_head(10.0, 1.5), RetargetRefusal::kNone);
      EXPECT_EQ(lg.can_lower_head(12.0, 1.5), RetargetRefusal::kNotLifted);
      EXPECT_EQ(lg.can_lift_head(11.0, 2, beta, 1.5), RetargetRefusal::kLiftBlending);
      lowered = true;
    }
    lg.sample(t, a);
    wave.sample(t, w);
    // Speed and acceleration are the angle's derivatives (central differences).
    JointSample p, q;
    lg.sample(t - h, p);
    lg.sample(t + h, q);
    for (std::size_t k = 0; k < 8; ++k) {
      EXPECT_NEAR(a.dphi_radps[k], (q.phi_rad[k] - p.phi_rad[k]) / (2 * h), 1e-5) << t;
      EXPECT_NEAR(a.ddphi_radps2[k], (q.dphi_radps[k] - p.dphi_radps[k]) / (2 * h), 1e-4) << t;
      if (t < 5.0 || t > 11.5) {
        EXPECT_NEAR(a.phi_rad[k], w.phi_rad[k], 1e-12) << t;
      }
      if (t > 6.5 && t < 10.0) {
        EXPECT_NEAR(a.phi_rad[k], pose[k], 1e-12) << t;
        EXPECT_NEAR(a.dphi_radps[k], 0.0, 1e-12) << t;
      }
    }
  }
  // No jump at the ends of the lowering's blend (the lift's: LiftBlendsInWithoutAJump).
  for (const double t : {10.0, 11.5}) {
    lg.sample(t - 1e-7, a);
    lg.sample(t + 1e-7, b);
    for (std::size_t k = 0; k < 8; ++k) {
      EXPECT_NEAR(a.phi_rad[k], b.phi_rad[k], 1e-6);
      EXPECT_NEAR(a.dphi_radps[k], b.dphi_radps[k], 1e-5);
      EXPECT_NEAR(a.ddphi_radps2[k], b.ddphi_radps2[k], 1e-3);
    }
  }
  EXPECT_DOUBLE_EQ(lg.lift_weight(12.0), 0.0);
  EXPECT_EQ(lg.lifts(), 1);
  EXPECT_EQ(lg.can_lift_head(12.0, 3, beta, 1.5), RetargetRefusal::kNone);
}

TEST(HeadLift, LiftBlendsInWithoutAJump) {
  GaitParams g = fum_gait();
  g.duration_s = 0;
  LiveGait lg(fum_robot(), g);
  ASSERT_EQ(lg.lift_head(5.0, 2, kDefaultLiftAngleRad, 1.5), RetargetRefusal::kNone);
  JointSample a, b;
  for (const double t : {5.0, 6.5}) {
    lg.sample(t - 1e-7, a);
    lg.sample(t + 1e-7, b);
    for (std::size_t k = 0; k < 8; ++k) {
      EXPECT_NEAR(a.phi_rad[k], b.phi_rad[k], 1e-6);
      EXPECT_NEAR(a.dphi_radps[k], b.dphi_radps[k], 1e-5);
      EXPECT_NEAR(a.ddphi_radps2[k], b.ddphi_radps2[k], 1e-3);
    }
  }
  EXPECT_DOUBLE_EQ(lg.lift_weight(4.9), 0.0);
  EXPECT_DOUBLE_EQ(lg.lift_weight(8.0), 1.0);
  EXPECT_TRUE(lg.head_lifted());
}

TEST(HeadLift, TheBlendCheckFindsTheSpeedOfATooShortRamp) {
  const RobotParams r = fum_robot();
  GaitParams g = fum_gait();
  g.duration_s = 0;
  LiveGait calm(r, g);
  ASSERT_EQ(calm.lift_head(5.0, 2, kDefaultLiftAngleRad, 1.5), RetargetRefusal::kNone);
  BlendCheck st;
  EXPECT_FALSE(check_lift_blend(calm, limits(0.2), &st).has_value());
  EXPECT_GT(st.samples, 20U);
  LiveGait jerky(r, g);
  ASSERT_EQ(jerky.lift_head(5.0, 2, kDefaultLiftAngleRad, 0.05), RetargetRefusal::kNone);
  const auto v = check_lift_blend(jerky, limits(0.2));
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->kind, Violation::Kind::kJointSpeed);
}

}  // namespace
}  // namespace snake3::gait
