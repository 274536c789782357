// The crossing the loop runs: the head's odometry estimate, each joint's schedule against it
// (held straight over a gap with the margin and the tolerance on both sides, the head lifted
// before it and placed beyond it), the blends continuous in angle, speed and acceleration (the
// speeds and accelerations the derivatives of the angles), no allocation per sample, a feature
// too near refused naming the nearest feasible, and the check of what the loop will command.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <numbers>

#include "../support/counting_new.hpp"
#include "gait_fixtures.hpp"
#include "snake3/gait/crossing_run.hpp"

namespace snake3::gait {
namespace {

using namespace testing;

constexpr double kPi = std::numbers::pi;
constexpr double kStride = 0.09;  // m per wave cycle

GaitParams gait() {
  GaitParams g = fum_gait(0.6);
  g.duration_s = 200;
  return g;
}
double period_s() {
  const GaitParams g = gait();
  return RobotParams::uniform_rods(9, 0.670 / 9, 1.4 / 9).total_length_m() / g.kn /
         g.wave_speed_mps;
}
CrossingRunOptions options() {
  CrossingRunOptions o;
  o.stride_m = kStride;
  o.tolerance = 0.05;
  o.margin_m = 0.03;
  o.ramp_s = 1.0;
  return o;
}
Terrain gap(double at, double width) {
  Terrain t;
  t.features.push_back({TerrainFeature::Kind::kGap, at, width});
  return t;
}

TEST(CrossingRun, TheOdometryIsAStridePerWaveCycleAtFullAmplitude) {
  const LiveGait g(fum_robot(), gait());
  const HeadOdometry odo(g, kStride, 100);
  EXPECT_EQ(odo.at(0), 0.0);
  // After the 2 s start ramp: exactly a stride per period.
  const double T = period_s();
  EXPECT_NEAR(odo.at(10 + T) - odo.at(10), kStride, 1e-6);
  EXPECT_NEAR(odo.at(10 + 3 * T) - odo.at(10), 3 * kStride, 1e-6);
  // Over the ramp less than at full amplitude (A^2 from 0 to 1), more than nothing.
  const double ramp = odo.at(2);
  EXPECT_GT(ramp, 0.2 * kStride * 2 / T);
  EXPECT_LT(ramp, 0.8 * kStride * 2 / T);
  // time_to inverts at().
  for (const double d : {0.01, 0.1, 0.3}) EXPECT_NEAR(odo.at(odo.time_to(d)), d, 1e-6);
  EXPECT_TRUE(std::isinf(odo.time_to(10.0)));  // not within the horizon
}

TEST(CrossingRun, EachJointIsHeldStraightOverTheGapWithTheMarginAndTheTolerance) {
  const RobotParams r = fum_robot();
  LiveGait g(r, gait());
  const CrossingRunOptions o = options();
  const double a = 0.3, w = 0.15, l = r.link_length_m[0];
  const ScheduleResult s = schedule_crossing(r, g, gap(a, w), o);
  ASSERT_EQ(s.error, ScheduleError::kNone) << to_string(s.error);
  const HeadOdometry odo(g, kStride, 200);
  for (int j = 0; j < 8; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    const double sigma = (j + 1) * l;
    // Held from when the fastest estimate puts its front link at a - m ...
    const double t_in = odo.time_to((a - o.margin_m - l + sigma) / (1 + o.tolerance));
    // ... until the slowest puts its rear link past b + m.
    const double t_out = odo.time_to((a + w + o.margin_m + l + sigma) / (1 - o.tolerance));
    ASSERT_TRUE(std::isfinite(t_out));
    EXPECT_NEAR(s.schedule.weight(j, t_in), 1.0, 1e-9);
    EXPECT_NEAR(s.schedule.weight(j, t_out), 1.0, 1e-9);
    EXPECT_NEAR(s.schedule.weight(j, 0.5 * (t_in + t_out)), 1.0, 1e-9);
    // The wave before the blend in and after the blend out.
    EXPECT_EQ(s.schedule.weight(j, t_in - o.ramp_s - 0.01), 0.0);
    EXPECT_EQ(s.schedule.weight(j, t_out + o.ramp_s + 0.01), 0.0);
    // The nominal estimate puts the joint over the gap only while it is held.
    const double over_from = odo.time_to(a + sigma), over_to = odo.time_to(a + w + sigma);
    for (double t = over_from; t <= over_to; t += 0.25) {
      EXPECT_NEAR(s.schedule.weight(j, t), 1.0, 1e-9) << "t " << t;
    }
  }
  // Over the gap the commanded angle is the hold's: straight (joints 2..7), the head's lift at
  // joint 1 while it reaches across, the tail's at joint 8 while it leaves.
  ASSERT_EQ(g.cross(s.schedule), RetargetRefusal::kNone);
  JointSample js;
  const double t_mid = odo.time_to(a + w / 2 + 4.5 * l);  // the body's middle over the gap
  g.sample(t_mid, js);
  EXPECT_NEAR(js.phi_rad[3], 0.0, 1e-9);
  EXPECT_NEAR(js.phi_rad[4], 0.0, 1e-9);
  const double t_reach = odo.time_to(a + w / 2);  // the head tip over the gap
  g.sample(t_reach, js);
  EXPECT_NEAR(js.phi_rad[0], o.gap_lift_deg * kPi / 180, 1e-9);
  const double t_tail = odo.time_to(a + w / 2 + 9 * l);  // the tail tip over the gap
  g.sample(t_tail, js);
  EXPECT_NEAR(js.phi_rad[7], o.gap_lift_deg * kPi / 180, 1e-9);
}

TEST(CrossingRun, OnAStepUpEachLinkIsInclinedOntoItAsItStraddlesTheFace) {
  const RobotParams r = fum_robot();
  LiveGait g(r, gait());
  const CrossingRunOptions o = options();
  const double at = 0.3, h = 0.03, l = r.link_length_m[0];
  Terrain t;
  t.features.push_back({TerrainFeature::Kind::kStep, at, h});
  const ScheduleResult s = schedule_crossing(r, g, t, o);
  ASSERT_EQ(s.error, ScheduleError::kNone) << to_string(s.error);
  ASSERT_EQ(g.cross(s.schedule), RetargetRefusal::kNone);
  const HeadOdometry odo(g, kStride, 200);
  const double theta = std::asin(h / l);  // the straddling link's incline: 23.7 deg
  EXPECT_NEAR(theta * 180 / kPi, 23.76, 0.01);
  JointSample js;
  for (int j = 2; j <= 7; ++j) {  // our joint j, between links j and j+1
    SCOPED_TRACE("joint " + std::to_string(j));
    // Link j straddles the face (the nominal estimate puts its middle over it): joint j raises
    // it, joint j-1 lays the link ahead of it level on the step (joint 1 still holds the head's
    // lift while link 2 straddles: the lift has the priority until the head is placed).
    const double t_j = odo.time_to(at + (j - 0.5) * l);
    g.sample(t_j, js);
    EXPECT_NEAR(js.phi_rad[static_cast<std::size_t>(j - 1)], theta, 1e-9);
    EXPECT_NEAR(js.phi_rad[static_cast<std::size_t>(j - 2)],
                j == 2 ? o.lift_deg * kPi / 180 : -theta, 1e-9);
    // Before the fastest estimate's margin the wave; the body behind the straddling link too.
    EXPECT_EQ(
        s.schedule.weight(j - 1, odo.time_to((at - o.margin_m + (j - 1) * l) / (1 + o.tolerance)) -
                                     o.ramp_s - 0.01),
        0.0);
    EXPECT_EQ(s.schedule.weight(j + 1, t_j), 0.0);
  }
  // A step down keeps the wave behind the head.
  Terrain down;
  down.features.push_back({TerrainFeature::Kind::kStep, at, -h});
  const ScheduleResult d = schedule_crossing(r, LiveGait(r, gait()), down, o);
  ASSERT_EQ(d.error, ScheduleError::kNone);
  for (int j = 2; j < 8; ++j) EXPECT_EQ(d.schedule.joint[static_cast<std::size_t>(j)].knots, 0);
}

TEST(CrossingRun, TheBlendsAreContinuousInAngleSpeedAndAcceleration) {
  const RobotParams r = fum_robot();
  LiveGait g(r, gait());
  Terrain t = gap(0.2, 0.15);
  t.features.push_back({TerrainFeature::Kind::kStep, 1.5, 0.03});
  const ScheduleResult s = schedule_crossing(r, g, t, options());
  ASSERT_EQ(s.error, ScheduleError::kNone) << to_string(s.error);
  ASSERT_EQ(g.cross(s.schedule), RetargetRefusal::kNone);
  const double h = 1e-4;
  JointSample a, b, c;
  double worst_dphi = 0, worst_ddphi = 0, worst_jump = 0;
  for (double tt = s.schedule.begin_s() - 0.5; tt < s.schedule.end_s() + 0.5; tt += 0.0037) {
    g.sample(tt - h, a);
    g.sample(tt, b);
    g.sample(tt + h, c);
    for (int j = 0; j < 8; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const double fd = (c.phi_rad[k] - a.phi_rad[k]) / (2 * h);
      const double fdd = (c.dphi_radps[k] - a.dphi_radps[k]) / (2 * h);
      worst_dphi = std::max(worst_dphi, std::abs(fd - b.dphi_radps[k]));
      worst_ddphi = std::max(worst_ddphi, std::abs(fdd - b.ddphi_radps2[k]));
      // The angle moves by its speed over the step, never by a step of its own.
      worst_jump = std::max(
          worst_jump, std::abs(c.phi_rad[k] - a.phi_rad[k]) - 2 * h * std::abs(b.dphi_radps[k]));
    }
  }
  EXPECT_LT(worst_dphi, 1e-5);   // the speed is the angle's derivative: no kink
  EXPECT_LT(worst_ddphi, 1e-3);  // the acceleration the speed's: no speed kink
  EXPECT_LT(worst_jump, 1e-6);   // no angle step
  // Every joint is back on the wave after the last knot.
  for (int j = 0; j < 8; ++j) EXPECT_EQ(s.schedule.weight(j, s.schedule.end_s() + 0.01), 0.0);
}

TEST(CrossingRun, SamplingAScheduledGaitAllocatesNothing) {
  const RobotParams r = fum_robot();
  LiveGait g(r, gait());
  const ScheduleResult s = schedule_crossing(r, g, gap(0.2, 0.15), options());
  ASSERT_EQ(g.cross(s.schedule), RetargetRefusal::kNone);
  JointSample js;
  const test::AllocationCount counting;
  for (double t = 0; t < 100; t += 0.01) g.sample(t, js);
  EXPECT_EQ(counting.count(), 0);
}

TEST(CrossingRun, AFeatureTooNearIsRefusedNamingTheNearestFeasible) {
  const RobotParams r = fum_robot();
  const LiveGait g(r, gait());
  CrossingRunOptions o = options();
  o.earliest_s = 20;  // the head is some 0.2 m on by then
  const ScheduleResult s = schedule_crossing(r, g, gap(0.2, 0.15), o);
  ASSERT_EQ(s.error, ScheduleError::kTooNear);
  EXPECT_EQ(s.feature, 0);
  EXPECT_GT(s.value, 0.2);
  // The nearest it names is feasible.
  const ScheduleResult ok = schedule_crossing(r, g, gap(s.value, 0.15), o);
  EXPECT_EQ(ok.error, ScheduleError::kNone) << to_string(ok.error);
  EXPECT_GE(ok.schedule.begin_s(), o.earliest_s);
  // Bad options are refused, never scheduled.
  CrossingRunOptions bad = options();
  bad.stride_m = 0;
  EXPECT_EQ(schedule_crossing(r, g, gap(0.2, 0.15), bad).error, ScheduleError::kBadOptions);
}

TEST(CrossingRun, AGaitChangeOrALiftWaitsForTheCrossingToEnd) {
  const RobotParams r = fum_robot();
  LiveGait g(r, gait());
  const ScheduleResult s = schedule_crossing(r, g, gap(0.2, 0.15), options());
  ASSERT_EQ(g.cross(s.schedule), RetargetRefusal::kNone);
  const double mid = 0.5 * (s.schedule.begin_s() + s.schedule.end_s());
  EXPECT_EQ(g.can_retarget(mid, {0.5, 2, 0.05}, 1.0), RetargetRefusal::kCrossing);
  EXPECT_EQ(g.can_lift_head(mid, 2, 0.5, 1.0), RetargetRefusal::kCrossing);
  EXPECT_EQ(g.can_cross(s.schedule), RetargetRefusal::kCrossing);
  EXPECT_EQ(g.can_retarget(s.schedule.end_s() + 1, {0.5, 2, 0.05}, 1.0), RetargetRefusal::kNone);
}

TEST(CrossingRun, TheCheckPassesTheLoopsCrossingOfA015GapAndRefusesOneTooWide) {
  const RobotParams r = fum_robot();
  ContactParams c;
  c.gravity_mps2 = 9.81;
  Limits lim;
  lim.torque_margin = 0.2;
  for (const double w : {0.15, 0.45}) {
    SCOPED_TRACE("width " + std::to_string(w));
    LiveGait g(r, gait());
    const ScheduleResult s = schedule_crossing(r, g, gap(0.1, w), options());
    ASSERT_EQ(s.error, ScheduleError::kNone);
    ASSERT_EQ(g.cross(s.schedule), RetargetRefusal::kNone);
    const CrossingRunCheck k = check_crossing_run(r, c, lim, gap(0.1, w), g, options());
    EXPECT_GT(k.samples, 100u);
    ASSERT_EQ(k.features.size(), 1u);
    if (w < 0.2) {
      EXPECT_FALSE(k.violation.has_value()) << k.violation->head_d_m;
      EXPECT_GT(k.features[0].peak_torque_nm, 0.3);
      EXPECT_LT(k.features[0].peak_torque_nm, lim.usable_torque_nm());
    } else {
      ASSERT_TRUE(k.violation.has_value());
      EXPECT_EQ(k.violation->kind, Violation::Kind::kStability);
    }
  }
}

}  // namespace
}  // namespace snake3::gait
