// The serpenoid trajectory (paper eqs. 1-5, 49): closed form against the integral it comes from,
// analytic derivatives against finite differences, the envelope ramps and stop request, and the
// paper profile's s(t).
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <numbers>

#include "gait_fixtures.hpp"
#include "snake3/gait/trajectory.hpp"

namespace snake3::gait {
namespace {

using namespace testing;

constexpr double kPi = std::numbers::pi;

// Eq. 3 with its typo corrected (sin(K_n pi / n), not sin(K_n pi / L)) is the closed form of
// eq. 2 for equal links.
TEST(Trajectory, MatchesCorrectedEq3ForEqualLinks) {
  const RobotParams r = RobotParams::uniform_rods(16, 0.1, 0.1);
  const GaitParams g = table1_gait();
  const Trajectory tr(r, g);
  JointSample js;
  for (double t : {0.0, 1.3, 7.7, 19.2}) {
    tr.sample(t, js);
    const double s = js.wave.s_m;
    for (int i = 1; i <= 15; ++i) {
      const double n = 16;
      const double expect =
          -2 * g.alpha_rad * std::sin(g.kn * kPi / n) *
          std::sin(2 * g.kn * kPi * s / 1.6 + 2 * g.kn * kPi * i / n - g.kn * kPi / n);
      EXPECT_NEAR(js.phi_rad[static_cast<std::size_t>(i - 1)], expect, 1e-12) << "t " << t;
    }
  }
}

// Eq. 2 integrated numerically (Simpson) over each link's arc, for unequal links too.
TEST(Trajectory, IsTheIntegralOfTheCurvatureEq2) {
  RobotParams r = RobotParams::uniform_rods(5, 0.1, 0.1);
  r.link_length_m = {0.08, 0.12, 0.1, 0.15, 0.05};
  GaitParams g = table1_gait();
  g.body_length_m = 0;  // = 0.5 m
  const Trajectory tr(r, g);
  JointSample js;
  tr.sample(5.0, js);
  const double L = 0.5;
  const double s = js.wave.s_m;
  double lo = 0;
  for (int i = 0; i < 4; ++i) {
    const double hi = lo + r.link_length_m[static_cast<std::size_t>(i)];
    const int m = 2000;
    double acc = 0;
    for (int k = 0; k <= m; ++k) {
      const double u = s + lo + (hi - lo) * k / m;
      const double rho = -2 * g.kn * kPi * g.alpha_rad / L * std::sin(2 * g.kn * kPi * u / L);
      acc += rho * ((k == 0 || k == m) ? 1 : (k % 2 ? 4 : 2));
    }
    acc *= (hi - lo) / (3.0 * m);
    EXPECT_NEAR(js.phi_rad[static_cast<std::size_t>(i)], acc, 1e-10);
    lo = hi;
  }
}

// phi-dot and phi-ddot are the derivatives of phi (central differences), in every phase of
// eq. 49, during the continuous profile's ramps and through a stop ramp. Eqs. 4-5 as printed
// fail this test (sin where cos belongs).
void expect_derivatives(const Trajectory& tr, double t, double stop_t, double ramp) {
  const double h = 1e-4;
  JointSample a, b, c;
  tr.sample_stopping(t - h, stop_t, ramp, a);
  tr.sample_stopping(t, stop_t, ramp, b);
  tr.sample_stopping(t + h, stop_t, ramp, c);
  for (int i = 0; i < b.joints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double fd1 = (c.phi_rad[k] - a.phi_rad[k]) / (2 * h);
    const double fd2 = (c.phi_rad[k] - 2 * b.phi_rad[k] + a.phi_rad[k]) / (h * h);
    const double fdd = (c.dphi_radps[k] - a.dphi_radps[k]) / (2 * h);
    EXPECT_NEAR(b.dphi_radps[k], fd1, 1e-6) << "t " << t << " joint " << i + 1;
    EXPECT_NEAR(b.ddphi_radps2[k], fd2, 1e-4) << "t " << t << " joint " << i + 1;
    EXPECT_NEAR(b.ddphi_radps2[k], fdd, 1e-6) << "t " << t << " joint " << i + 1;
  }
}

TEST(Trajectory, DerivativesMatchFiniteDifferencesPaperProfile) {
  const Trajectory tr(RobotParams::uniform_rods(16, 0.1, 0.1), table1_gait());
  for (double t : {0.7, 1.5, 3.3, 10.0, 18.4, 19.6})
    expect_derivatives(tr, t, Trajectory::kNever, 1);
}

TEST(Trajectory, DerivativesMatchFiniteDifferencesContinuousAndStop) {
  const Trajectory tr(RobotParams::uniform_rods(9, 0.0744, 0.1556), fum_gait(0.5));
  for (double t : {0.3, 1.0, 1.9, 5.0, 10.5, 11.7})
    expect_derivatives(tr, t, Trajectory::kNever, 1);
  for (double t : {6.2, 6.9, 7.4}) expect_derivatives(tr, t, 6.0, 1.5);
}

// The paper's profile: s-dot rises to a T / 10, s travels a T^2 (0.09) = 2.25 m for Table 1,
// and s-ddot is a, 0, -a in the three phases.
TEST(Trajectory, PaperProfileEq49) {
  const WaveState mid = paper_wave(10, 20, 0.0625);
  EXPECT_DOUBLE_EQ(mid.sdot_mps, 0.125);
  EXPECT_DOUBLE_EQ(mid.sddot_mps2, 0.0);
  EXPECT_DOUBLE_EQ(paper_wave(1, 20, 0.0625).sddot_mps2, 0.0625);
  EXPECT_DOUBLE_EQ(paper_wave(19, 20, 0.0625).sddot_mps2, -0.0625);
  EXPECT_NEAR(paper_wave(20, 20, 0.0625).s_m, 2.25, 1e-12);
  EXPECT_NEAR(paper_wave(25, 20, 0.0625).s_m, 2.25, 1e-12);
  EXPECT_NEAR(paper_wave(19.999999, 20, 0.0625).sdot_mps, 0.0, 1e-6);
  // s is continuous at the phase boundaries.
  EXPECT_NEAR(paper_wave(2 - 1e-9, 20, 0.0625).s_m, paper_wave(2 + 1e-9, 20, 0.0625).s_m, 1e-9);
  EXPECT_NEAR(paper_wave(18 - 1e-9, 20, 0.0625).s_m, paper_wave(18 + 1e-9, 20, 0.0625).s_m, 1e-9);
}

// Continuous profile: the body starts and ends straight and at rest, with no step in angle,
// speed or acceleration (the smoothstep's first two derivatives vanish at the ends).
TEST(Trajectory, ContinuousStartsAndStopsWithoutJerk) {
  const GaitParams g = fum_gait(0.5);
  const Trajectory tr(RobotParams::uniform_rods(9, 0.0744, 0.1556), g);
  JointSample js;
  for (double t : {0.0, g.duration_s, g.duration_s + 3}) {
    tr.sample(t, js);
    for (int i = 0; i < js.joints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      EXPECT_NEAR(js.phi_rad[k], 0, 1e-12);
      EXPECT_NEAR(js.dphi_radps[k], 0, 1e-12);
      EXPECT_NEAR(js.ddphi_radps2[k], 0, 1e-12);
    }
  }
  tr.sample(6.0, js);  // cruise: full amplitude, constant wave speed
  EXPECT_DOUBLE_EQ(js.envelope.a, 1.0);
  EXPECT_DOUBLE_EQ(js.wave.sdot_mps, 0.05);
  EXPECT_NEAR(tr.wave_period_s(), (0.0744 * 9 / 2) / 0.05, 1e-12);
  EXPECT_EQ(tr.end_time_s(), g.duration_s);
}

// A stop request ramps the amplitude to zero; after the ramp every joint is straight and still,
// and before the request the motion is unchanged.
TEST(Trajectory, StopRequestBringsTheBodyToRest) {
  GaitParams g = fum_gait(0.5);
  g.duration_s = 0;  // forever
  Trajectory tr(RobotParams::uniform_rods(9, 0.0744, 0.1556), g);
  EXPECT_EQ(tr.end_time_s(), Trajectory::kNever);
  JointSample before, pure, after;
  tr.sample(4.0, before);
  tr.stop_at(5.0, 1.5);
  EXPECT_DOUBLE_EQ(tr.end_time_s(), 6.5);
  tr.sample(4.0, after);
  tr.sample_stopping(4.0, 5.0, 1.5, pure);
  for (int i = 0; i < before.joints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_EQ(before.phi_rad[k], after.phi_rad[k]);
    EXPECT_EQ(pure.phi_rad[k], after.phi_rad[k]);
  }
  tr.sample(6.5, after);
  for (int i = 0; i < after.joints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_NEAR(after.phi_rad[k], 0, 1e-12);
    EXPECT_NEAR(after.dphi_radps[k], 0, 1e-12);
    EXPECT_NEAR(after.ddphi_radps2[k], 0, 1e-12);
  }
}

// Direction: with s-dot > 0 the pattern moves from joint i+1 to joint i, i.e. from the tail to
// the head (the head-first direct wave; see docs/paper-corrections.md, "Direction").
TEST(Trajectory, WaveTravelsTailToHeadForPositiveWaveSpeed) {
  const RobotParams r = RobotParams::uniform_rods(16, 0.1, 0.1);
  GaitParams g = fum_gait(0.5);
  g.duration_s = 0;
  const Trajectory tr(r, g);
  JointSample a, b;
  const double dt = 0.1 / g.wave_speed_mps;  // s advances by one link length
  tr.sample(5.0, a);
  tr.sample(5.0 + dt, b);
  for (int i = 0; i + 1 < a.joints; ++i) {
    EXPECT_NEAR(b.phi_rad[static_cast<std::size_t>(i)], a.phi_rad[static_cast<std::size_t>(i) + 1],
                1e-12);
  }
}

TEST(Numbering, PaperJointIsOursPlusOne) {
  static_assert(to_paper_joint(8) == 9);
  static_assert(from_paper_joint(7) == 6);
  EXPECT_EQ(from_paper_joint(13), 12);
}

TEST(Params, ValidationNamesTheField) {
  RobotParams r = RobotParams::uniform_rods(9, 0.07444, 0.15556);
  EXPECT_FALSE(validate(r).has_value());
  r.link_mass_kg[3] = -1;
  ASSERT_TRUE(validate(r).has_value());
  EXPECT_NE(validate(r)->find("robot.link_mass[4]"), std::string::npos);
  GaitParams g = fum_gait(0.5);
  g.kn = 0;
  EXPECT_NE(validate(RobotParams::uniform_rods(9, 0.07, 0.1), g)->find("gait.kn"),
            std::string::npos);
}

}  // namespace
}  // namespace snake3::gait
