// The planner: a gait checked against every limit. Each limit refuses a gait just beyond it and
// accepts one just inside; a refusal names the joint, time, value, limit and the parameter
// changes (remedies) found by bisection, and each remedy, applied, passes. The message built
// from them is the config layer's (tests/firmware/test_plan_report.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <numbers>

#include "gait_fixtures.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::gait {
namespace {

using namespace testing;

using std::size_t;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = 180 / kPi;
constexpr double kRate = 100;

TEST(Plan, AcceptsTheRobotsDefaultGaitAndReportsPeaks) {
  const PlanResult r = plan(fum_robot(), fum_gait(), ContactParams{}, Limits{}, kRate);
  ASSERT_FALSE(r.violation.has_value()) << static_cast<int>(r.violation->kind);
  const Plan& p = r.plan;
  EXPECT_EQ(p.size(), 1201u);
  EXPECT_EQ(p.joints(), 8);
  EXPECT_DOUBLE_EQ(p.t(1200), 12.0);
  ASSERT_EQ(p.peaks().size(), 8u);
  const Limits lim;
  for (int j = 0; j < 8; ++j) {
    const JointPeak& pk = p.peaks()[static_cast<size_t>(j)];
    double a = 0, w = 0, tq = 0;
    for (size_t k = 0; k < p.size(); ++k) {
      a = std::max(a, std::abs(p.phi(k, j)));
      w = std::max(w, std::abs(p.dphi(k, j)));
      tq = std::max(tq, std::abs(p.tau(k, j)));
    }
    EXPECT_DOUBLE_EQ(pk.angle_rad, a);
    EXPECT_DOUBLE_EQ(pk.speed_radps, w);
    EXPECT_DOUBLE_EQ(pk.torque_nm, tq);
    EXPECT_NEAR(pk.angle_margin_rad, 62.5 / kDeg - a, 1e-12);
    EXPECT_NEAR(pk.speed_margin_radps, 360 / kDeg - w, 1e-12);
    EXPECT_NEAR(pk.torque_margin_nm, lim.max_torque_nm - tq, 1e-12);
    EXPECT_GT(pk.torque_margin_nm, 0);
  }
  // Starts and ends straight on the ground; crawls head first (toward -x).
  EXPECT_DOUBLE_EQ(p.phi(0, 3), 0.0);
  EXPECT_NEAR(p.phi(1200, 3), 0.0, 1e-12);
  EXPECT_LT(p.com_travel_x_m(), -0.02);
  EXPECT_EQ(p.tip_count(), 0);
}

// The limit set just below the gait's peak refuses it; just above accepts it.
struct Case {
  Violation::Kind kind;
  double JointPeak::*peak;
  void (*set)(Limits&, double peak_si, double factor);
};

double peak_of(const Check& c, double JointPeak::*field) {
  double m = 0;
  for (const JointPeak& j : c.peaks) m = std::max(m, j.*field);
  return m;
}

bool has_remedy(const Violation& v, Param p, Remedy::Bound b, double value) {
  for (const Remedy& r : v.remedies) {
    if (r.param == p && r.bound == b && r.value == value) return true;
  }
  return false;
}

TEST(Plan, EachLimitRefusesJustBeyondAndAcceptsJustInside) {
  const Check base = check(fum_robot(), fum_gait(), ContactParams{}, Limits{});
  ASSERT_FALSE(base.violation.has_value());
  const Case cases[] = {
      {Violation::Kind::kJointRange, &JointPeak::angle_rad,
       [](Limits& l, double v, double f) { l.joint_range_deg = 2 * v * kDeg * f; }},
      {Violation::Kind::kJointSpeed, &JointPeak::speed_radps,
       [](Limits& l, double v, double f) { l.max_joint_speed_dps = v * kDeg * f; }},
      {Violation::Kind::kJointTorque, &JointPeak::torque_nm,
       [](Limits& l, double v, double f) { l.max_torque_nm = v * f; }},
      {Violation::Kind::kJointTorque, &JointPeak::torque_nm,
       [](Limits& l, double v, double f) {
         l.max_torque_nm = 2 * v;
         l.torque_margin = 1 - f / 2;  // usable = 2 v (1 - margin) = v f
       }},
  };
  for (const Case& c : cases) {
    const double v = peak_of(base, c.peak);
    Limits inside, beyond;
    c.set(inside, v, 1.001);
    c.set(beyond, v, 0.999);
    const Check ok = check(fum_robot(), fum_gait(), ContactParams{}, inside);
    EXPECT_FALSE(ok.violation.has_value()) << static_cast<int>(ok.violation->kind);
    const Check no = check(fum_robot(), fum_gait(), ContactParams{}, beyond);
    ASSERT_TRUE(no.violation.has_value());
    EXPECT_EQ(no.violation->kind, c.kind);
    // plan() gives check()'s verdict.
    const PlanResult sampled = plan(fum_robot(), fum_gait(), ContactParams{}, beyond, kRate);
    ASSERT_TRUE(sampled.violation.has_value());
    EXPECT_EQ(sampled.violation->kind, c.kind);
    EXPECT_EQ(sampled.violation->value, no.violation->value);
    EXPECT_GE(no.violation->joint, 1);
    EXPECT_LE(no.violation->joint, 8);
    EXPECT_GT(no.violation->value, no.violation->limit);
    EXPECT_NEAR(no.violation->value, v, 1e-12);  // the worst excess is at the peak
  }
}

// A torque refusal: joint, value, time, limit, and the parameter that would fix it.
TEST(Plan, TorqueRefusalAndItsFixPasses) {
  Limits l;
  l.max_torque_nm = 0.9;
  GaitParams g = fum_gait();
  ContactParams c;
  c.rule = SupportRule::kMinimumNorm;
  const Check r = check(fum_robot(), g, c, l);
  ASSERT_TRUE(r.violation.has_value());
  const Violation& v = *r.violation;
  EXPECT_EQ(v.kind, Violation::Kind::kJointTorque);
  EXPECT_GE(v.joint, 1);
  EXPECT_LE(v.joint, 8);
  EXPECT_EQ(v.limit, 0.9);
  EXPECT_GT(v.value, 0.9);
  EXPECT_GE(v.t_s, 0);
  EXPECT_LE(v.t_s, g.duration_s);
  ASSERT_GT(v.fix_alpha_rad, 0);
  EXPECT_LT(v.fix_alpha_rad, g.alpha_rad);
  ASSERT_FALSE(v.remedies.empty());
  EXPECT_EQ(v.remedies.front().param, Param::kAlpha);
  EXPECT_EQ(v.remedies.front().bound, Remedy::Bound::kBelow);
  EXPECT_EQ(v.remedies.front().value, v.fix_alpha_rad);
  g.alpha_rad = v.fix_alpha_rad;
  EXPECT_FALSE(first_violation(fum_robot(), g, c, l).has_value());
}

TEST(Plan, SpeedRefusalSuggestsASlowerWaveThatPasses) {
  Limits l;
  GaitParams g = fum_gait();
  g.wave_speed_mps = 0.3;  // about 4.2 rad/s = 240 deg/s at the joints
  l.max_joint_speed_dps = 200;
  l.max_torque_nm = 10;
  const Check r = check(fum_robot(), g, ContactParams{}, l);
  ASSERT_TRUE(r.violation.has_value());
  const Violation& v = *r.violation;
  EXPECT_EQ(v.kind, Violation::Kind::kJointSpeed);
  EXPECT_EQ(v.fix_wave_param, Param::kWaveSpeed);
  ASSERT_GT(v.fix_wave, 0);
  EXPECT_LT(v.fix_wave, 0.3);
  EXPECT_TRUE(has_remedy(v, Param::kWaveSpeed, Remedy::Bound::kBelow, v.fix_wave));
  // Joint speed scales with the wave speed: 0.3 * 200 / peak.
  g.wave_speed_mps = v.fix_wave;
  EXPECT_FALSE(first_violation(fum_robot(), g, ContactParams{}, l).has_value());
  g.wave_speed_mps = v.fix_wave * 1.01;
  EXPECT_TRUE(first_violation(fum_robot(), g, ContactParams{}, l).has_value());
}

// A joint-speed peak in the start ramp (driven by the envelope's rate) is fixed by a longer
// ramp; the suggested ramp passes.
TEST(Plan, RampSpeedRefusalSuggestsALongerRamp) {
  Limits l;
  l.max_joint_speed_dps = 38;
  l.max_torque_nm = 10;
  GaitParams g = fum_gait();
  g.wave_speed_mps = 0.02;  // cruise: about 16.6 deg/s, well inside
  g.ramp_s = 0.5;           // the ramp alone drives the joints faster than 38 deg/s
  const Check r = check(fum_robot(), g, ContactParams{}, l);
  ASSERT_TRUE(r.violation.has_value());
  EXPECT_EQ(r.violation->kind, Violation::Kind::kJointSpeed);
  ASSERT_GT(r.violation->fix_ramp_s, 0.5);
  EXPECT_TRUE(
      has_remedy(*r.violation, Param::kRamp, Remedy::Bound::kAbove, r.violation->fix_ramp_s));
  g.ramp_s = r.violation->fix_ramp_s;
  EXPECT_FALSE(first_violation(fum_robot(), g, ContactParams{}, l).has_value());
}

TEST(Plan, RangeRefusalFixIsAlphaOnly) {
  Limits l;
  l.joint_range_deg = 60;  // +-30 deg; the gait bends 38.6 deg
  l.max_torque_nm = 10;
  const Check r = check(fum_robot(), fum_gait(), ContactParams{}, l);
  ASSERT_TRUE(r.violation.has_value());
  EXPECT_EQ(r.violation->kind, Violation::Kind::kJointRange);
  EXPECT_EQ(r.violation->fix_wave, 0);
  ASSERT_EQ(r.violation->remedies.size(), 1U);
  EXPECT_EQ(r.violation->remedies[0].param, Param::kAlpha);
  // phi_max = 2 alpha sin(K_n pi / n) A: the largest alpha is 30 deg / (2 sin(2 pi / 9)).
  const double exact = (30 / kDeg) / (2 * std::sin(2 * kPi / 9));
  EXPECT_NEAR(r.violation->fix_alpha_rad, exact, 2e-3);
  EXPECT_LE(r.violation->fix_alpha_rad, exact);
}

// Static stability (section 6.2): one wave on the 16-link body tips; the checker refuses it and
// points at K_n; with the check off the same gait is accepted.
TEST(Plan, StabilityRefusedForOneWave) {
  GaitParams g;
  g.alpha_rad = kPi / 6;
  g.kn = 1;
  g.profile = Profile::kPaper;
  g.duration_s = 20;
  g.accel_mps2 = 0.0625;
  Limits l;
  l.max_torque_nm = 100;
  const RobotParams r16 = RobotParams::uniform_rods(16, 0.1, 0.1);
  const PlanResult r = plan(r16, g, ContactParams{}, l, kRate);
  ASSERT_TRUE(r.violation.has_value());
  EXPECT_EQ(r.violation->kind, Violation::Kind::kStability);
  ASSERT_FALSE(r.violation->remedies.empty());
  EXPECT_EQ(r.violation->remedies[0].param, Param::kKn);
  EXPECT_EQ(r.violation->remedies[0].bound, Remedy::Bound::kTo);
  EXPECT_EQ(r.violation->remedies[0].value, 2);
  EXPECT_GT(r.plan.tip_count(), 0);
  l.check_stability = false;
  EXPECT_FALSE(plan(r16, g, ContactParams{}, l, kRate).violation.has_value());
  g.kn = 2;
  l.check_stability = true;
  EXPECT_FALSE(plan(r16, g, ContactParams{}, l, kRate).violation.has_value());
}

// A continuous gait that runs forever is planned over start ramp, two periods, stop ramp.
TEST(Plan, ForeverGaitHorizon) {
  GaitParams g = fum_gait();
  g.duration_s = 0;
  const double period = (0.670 / 2) / 0.05;
  EXPECT_NEAR(plan_horizon_s(fum_robot(), g), 4 + 2 * period, 1e-12);
  const PlanResult r = plan(fum_robot(), g, ContactParams{}, Limits{}, kRate);
  ASSERT_FALSE(r.violation.has_value());
  const size_t last = r.plan.size() - 1;
  for (int j = 0; j < 8; ++j) {
    EXPECT_NEAR(r.plan.phi(last, j), 0, 1e-9);
    EXPECT_NEAR(r.plan.dphi(last, j), 0, 1e-9);
  }
}

}  // namespace
}  // namespace snake3::gait
