// LiveGait: the serpenoid gait whose alpha, K_n and wave speed change at run time. Unchanged it
// is Trajectory; a change blends without a jump in angle, speed or acceleration; its derivatives
// are those of its angles; the phase is integrated (a wave-speed change does not jump it); the
// blend check finds the joint speed a change adds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <numbers>
#include <type_traits>

#include "gait_fixtures.hpp"
#include "snake3/gait/live_gait.hpp"

namespace snake3::gait {
namespace {

using namespace testing;

constexpr double kPi = std::numbers::pi;

GaitParams forever_gait() {
  GaitParams g = fum_gait();
  g.duration_s = 0;  // until stopped
  return g;
}

TEST(LiveGait, IsTriviallyCopyableSoThePlannerCanCheckACopy) {
  EXPECT_TRUE(std::is_trivially_copyable_v<LiveGait>);
}

TEST(LiveGait, WithoutAChangeIsTheTrajectory) {
  const RobotParams r = fum_robot();
  for (const GaitParams& g : {fum_gait(), forever_gait()}) {
    const Trajectory tr(r, g);
    const LiveGait lg(r, g);
    JointSample a, b;
    for (double t = -0.5; t < 14; t += 0.137) {
      tr.sample(t, a);
      lg.sample(t, b);
      ASSERT_EQ(a.joints, b.joints);
      for (int j = 0; j < a.joints; ++j) {
        const auto k = static_cast<std::size_t>(j);
        EXPECT_NEAR(a.phi_rad[k], b.phi_rad[k], 1e-12) << "t " << t;
        EXPECT_NEAR(a.dphi_radps[k], b.dphi_radps[k], 1e-12) << "t " << t;
        EXPECT_NEAR(a.ddphi_radps2[k], b.ddphi_radps2[k], 1e-10) << "t " << t;
      }
    }
  }
}

// Each change of one parameter and of all three at once, including a reversal of direction.
struct Change {
  const char* name;
  LiveParams to;
};
const Change kChanges[] = {
    {"alpha", {0.4, 2.0, 0.05}},           {"kn", {kPi / 6, 1.5, 0.05}},
    {"wave speed", {kPi / 6, 2.0, 0.09}},  {"all three", {0.3, 2.5, 0.03}},
    {"tail first", {kPi / 6, 2.0, -0.05}},
};

TEST(LiveGait, AChangeIsContinuousInAngleSpeedAndAcceleration) {
  const RobotParams r = fum_robot();
  for (const Change& c : kChanges) {
    LiveGait lg(r, forever_gait());
    const double t0 = 5.0, ramp = 2.0;
    ASSERT_EQ(lg.retarget(t0, c.to, ramp), RetargetRefusal::kNone) << c.name;
    JointSample before, after;
    for (const double edge : {t0, t0 + ramp}) {
      lg.sample(edge - 1e-7, before);
      lg.sample(edge + 1e-7, after);
      for (int j = 0; j < before.joints; ++j) {
        const auto k = static_cast<std::size_t>(j);
        EXPECT_NEAR(before.phi_rad[k], after.phi_rad[k], 1e-6) << c.name << " at " << edge;
        EXPECT_NEAR(before.dphi_radps[k], after.dphi_radps[k], 1e-5) << c.name << " at " << edge;
        EXPECT_NEAR(before.ddphi_radps2[k], after.ddphi_radps2[k], 1e-3)
            << c.name << " at " << edge;
      }
    }
  }
}

// phi-dot and phi-ddot are the derivatives of phi (central differences), during the blend too.
TEST(LiveGait, DerivativesMatchFiniteDifferencesThroughTheBlend) {
  const RobotParams r = fum_robot();
  for (const Change& c : kChanges) {
    LiveGait lg(r, forever_gait());
    ASSERT_EQ(lg.retarget(4.0, c.to, 2.0), RetargetRefusal::kNone);
    const double h = 1e-5;
    JointSample m, p, z;
    for (double t = 3.5; t < 6.5; t += 0.0731) {
      lg.sample(t - h, m);
      lg.sample(t + h, p);
      lg.sample(t, z);
      for (int j = 0; j < z.joints; ++j) {
        const auto k = static_cast<std::size_t>(j);
        EXPECT_NEAR(z.dphi_radps[k], (p.phi_rad[k] - m.phi_rad[k]) / (2 * h), 1e-6)
            << c.name << " t " << t;
        EXPECT_NEAR(z.ddphi_radps2[k], (p.dphi_radps[k] - m.dphi_radps[k]) / (2 * h), 1e-4)
            << c.name << " t " << t;
      }
    }
  }
}

// At a 100 Hz loop the goal never moves more between two ticks than the speed it was planned
// with allows over the tick (the bound the firmware's telemetry test applies).
TEST(LiveGait, NoGoalStepLargerThanThePlannedSpeedAllows) {
  const RobotParams r = fum_robot();
  for (const Change& c : kChanges) {
    LiveGait lg(r, forever_gait());
    ASSERT_EQ(lg.retarget(3.0, c.to, 2.0), RetargetRefusal::kNone);
    const double dt = 0.01;
    JointSample a, b;
    lg.sample(2.5, a);
    for (double t = 2.5 + dt; t < 6; t += dt) {
      lg.sample(t, b);
      for (int j = 0; j < a.joints; ++j) {
        const auto k = static_cast<std::size_t>(j);
        const double bound = std::max(std::abs(a.dphi_radps[k]), std::abs(b.dphi_radps[k])) * dt;
        // The step is the speed's integral over the tick: within the larger end speed plus the
        // acceleration's second-order term.
        EXPECT_LE(std::abs(b.phi_rad[k] - a.phi_rad[k]), bound + 1e-4) << c.name << " t " << t;
      }
      a = b;
    }
  }
}

// The new parameters hold once the blend is over; halfway they are halfway (smoothstep(1/2)).
TEST(LiveGait, ParametersBlendFromOldToNew) {
  const RobotParams r = fum_robot();
  LiveGait lg(r, forever_gait());
  const LiveParams to{0.4, 2.5, 0.08};
  ASSERT_EQ(lg.retarget(4.0, to, 2.0), RetargetRefusal::kNone);
  const LiveParams p0 = lg.params_at(3.9);
  EXPECT_DOUBLE_EQ(p0.alpha_rad, kPi / 6);
  EXPECT_NEAR(p0.kn, 2.0, 1e-12);
  EXPECT_NEAR(p0.wave_speed_mps, 0.05, 1e-12);
  const LiveParams mid = lg.params_at(5.0);
  EXPECT_NEAR(mid.alpha_rad, 0.5 * (kPi / 6 + 0.4), 1e-12);
  EXPECT_NEAR(mid.kn, 2.25, 1e-12);
  const LiveParams p1 = lg.params_at(6.5);
  EXPECT_NEAR(p1.alpha_rad, 0.4, 1e-12);
  EXPECT_NEAR(p1.kn, 2.5, 1e-12);
  EXPECT_NEAR(p1.wave_speed_mps, 0.08, 1e-12);
  // After the blend the joints move as the steady gait at the new parameters does, shifted in
  // phase only: the amplitude of each joint over a wave period is that of a fresh Trajectory.
  const Trajectory fresh(r, lg.steady_gait(to));
  JointSample a, b;
  double peak_live = 0, peak_fresh = 0;
  for (double t = 8; t < 8 + fresh.wave_period_s(); t += 0.002) {
    lg.sample(t, a);
    fresh.sample(t, b);
    peak_live = std::max(peak_live, std::abs(a.phi_rad[3]));
    peak_fresh = std::max(peak_fresh, std::abs(b.phi_rad[3]));
  }
  EXPECT_NEAR(peak_live, peak_fresh, 1e-4);
}

// The phase is the integral of omega: after a wave-speed change the wave coordinate keeps
// growing from where it was (no jump), at the new speed.
TEST(LiveGait, WaveSpeedChangeDoesNotJumpThePhase) {
  const RobotParams r = fum_robot();
  LiveGait lg(r, forever_gait());
  ASSERT_EQ(lg.retarget(10.0, {kPi / 6, 2.0, 0.1}, 1.0), RetargetRefusal::kNone);
  JointSample a, b;
  lg.sample(10.0, a);
  EXPECT_NEAR(a.wave.s_m, 0.5, 1e-12);  // 10 s at 0.05 m/s
  lg.sample(11.0, b);
  // Over the blend s grows by the mean of the two speeds (the smoothstep's integral is 1/2).
  EXPECT_NEAR(b.wave.s_m - a.wave.s_m, 0.075, 1e-12);
  lg.sample(12.0, b);
  EXPECT_NEAR(b.wave.sdot_mps, 0.1, 1e-12);
  EXPECT_NEAR(b.wave.s_m, 0.5 + 0.075 + 0.1, 1e-12);
}

TEST(LiveGait, RefusesOverlappingChangesThePaperProfileAndAStop) {
  const RobotParams r = fum_robot();
  LiveGait lg(r, forever_gait());
  const LiveParams to{0.4, 2.0, 0.05};
  ASSERT_EQ(lg.retarget(4.0, to, 2.0), RetargetRefusal::kNone);
  EXPECT_EQ(lg.can_retarget(5.0, to, 2.0), RetargetRefusal::kBlending);
  EXPECT_EQ(lg.can_retarget(3.0, to, 2.0), RetargetRefusal::kInPast);
  EXPECT_EQ(lg.can_retarget(6.0, to, 2.0), RetargetRefusal::kNone);
  EXPECT_EQ(lg.can_retarget(6.0, {std::nan(""), 2.0, 0.05}, 2.0), RetargetRefusal::kBadParams);
  EXPECT_EQ(lg.can_retarget(6.0, {0.4, 2.0, 0.0}, 2.0), RetargetRefusal::kBadParams);
  EXPECT_EQ(lg.can_retarget(6.0, to, 0.0), RetargetRefusal::kBadParams);
  EXPECT_EQ(lg.changes(), 1);
  lg.stop_at(7.0, 1.0);
  EXPECT_EQ(lg.can_retarget(8.0, to, 2.0), RetargetRefusal::kStopping);
  LiveGait paper(table1_robot(), table1_gait());
  EXPECT_EQ(paper.can_retarget(1.0, to, 2.0), RetargetRefusal::kPaperProfile);
}

TEST(LiveGait, TheStopRampStillBringsTheJointsToRestAfterAChange) {
  const RobotParams r = fum_robot();
  LiveGait lg(r, forever_gait());
  ASSERT_EQ(lg.retarget(4.0, {0.3, 2.0, 0.08}, 2.0), RetargetRefusal::kNone);
  lg.stop_at(7.0, 1.0);
  EXPECT_DOUBLE_EQ(lg.end_time_s(), 8.0);
  JointSample js;
  lg.sample(8.0, js);
  for (int j = 0; j < js.joints; ++j) {
    EXPECT_NEAR(js.phi_rad[static_cast<std::size_t>(j)], 0.0, 1e-12);
    EXPECT_NEAR(js.dphi_radps[static_cast<std::size_t>(j)], 0.0, 1e-12);
  }
}

// A fast change of wave speed over a short ramp turns the joints faster than either steady
// gait; the blend check names the joint, the value and the limit.
TEST(LiveGait, BlendCheckFindsTheSpeedAChangeAdds) {
  const RobotParams r = fum_robot();
  Limits lim;
  LiveGait calm(r, forever_gait());
  ASSERT_EQ(calm.retarget(4.0, {0.4, 2.0, 0.05}, 2.0), RetargetRefusal::kNone);
  BlendCheck st;
  EXPECT_FALSE(check_blend(calm, lim, &st).has_value());
  EXPECT_GE(st.samples, static_cast<std::size_t>(kSamplesPerRamp));
  EXPECT_GT(st.peak_speed_radps, 0.0);

  LiveGait jerky(r, forever_gait());
  // K_n 2 -> 4 in 0.05 s: the c-dot sigma term alone turns the tail joints at tens of rad/s.
  ASSERT_EQ(jerky.retarget(4.0, {kPi / 6, 4.0, 0.05}, 0.05), RetargetRefusal::kNone);
  const auto v = check_blend(jerky, lim, &st);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->kind, Violation::Kind::kJointSpeed);
  EXPECT_GE(v->joint, 1);
  EXPECT_LE(v->joint, 8);
  EXPECT_GT(v->value, v->limit);
  EXPECT_NEAR(v->limit, 360 * kPi / 180, 1e-12);
  EXPECT_GE(v->t_s, 4.0);
  EXPECT_LE(v->t_s, 4.05);
  // Whereas both steady gaits are within the speed limit.
  JointSample js;
  for (const double kn : {2.0, 4.0}) {
    LiveGait steady(r, jerky.steady_gait({kPi / 6, kn, 0.05}));
    double peak = 0;
    for (double t = 3; t < 6; t += 0.001) {
      steady.sample(t, js);
      for (int j = 0; j < js.joints; ++j) {
        peak = std::max(peak, std::abs(js.dphi_radps[static_cast<std::size_t>(j)]));
      }
    }
    EXPECT_LT(peak, v->limit) << "K_n " << kn;
  }
}

}  // namespace
}  // namespace snake3::gait
