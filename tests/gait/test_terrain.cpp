// The terrain and the crossing planner (terrain.hpp, crossing.hpp): the floor under a point, the
// terrain's validation, the body at rest with supports only on floor, cantilever torques against
// hand-computed statics, a step's contact heights, and the widest gap / tallest step by bisection.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "snake3/gait/crossing.hpp"
#include "snake3/gait/terrain.hpp"

namespace snake3::gait {
namespace {

constexpr int kLinks = 9;
constexpr double kL = 0.0744444444;
constexpr double kM = 0.155555556;
constexpr double kG = 9.81;

RobotParams fum() {
  return RobotParams::uniform_rods(kLinks, kL, kM);
}
ContactParams contact() {
  ContactParams c;
  c.rule = SupportRule::kMinimumNorm;
  return c;
}
Limits limits(double margin) {
  Limits l;
  l.torque_margin = margin;
  return l;
}
Terrain gap(double at, double w) {
  Terrain t;
  t.features.push_back({TerrainFeature::Kind::kGap, at, w});
  return t;
}
Terrain step(double at, double h) {
  Terrain t;
  t.features.push_back({TerrainFeature::Kind::kStep, at, h});
  return t;
}

TEST(Terrain, TheFloorUnderAPoint) {
  Terrain t;
  t.features = {{TerrainFeature::Kind::kGap, 0.3, 0.15},
                {TerrainFeature::Kind::kStep, 0.8, 0.03},
                {TerrainFeature::Kind::kStep, 1.2, -0.05}};
  EXPECT_EQ(t.floor_at(-1.0), 0.0);
  EXPECT_EQ(t.floor_at(0.3), 0.0);  // the near rim
  EXPECT_FALSE(t.floor_at(0.31).has_value());
  EXPECT_FALSE(t.floor_at(0.449).has_value());
  EXPECT_EQ(t.floor_at(0.45), 0.0);  // the far rim
  EXPECT_DOUBLE_EQ(*t.floor_at(0.8), 0.03);
  EXPECT_DOUBLE_EQ(*t.floor_at(1.3), -0.02);
  EXPECT_DOUBLE_EQ(t.level_before(0.8), 0.0);
  EXPECT_TRUE(Terrain{}.flat());
}

TEST(Terrain, BadTerrainIsNamed) {
  int idx = 0;
  EXPECT_FALSE(validate(gap(0.3, 0.15), &idx).has_value());
  EXPECT_EQ(idx, -1);
  auto why = validate(gap(0.3, -0.1), &idx);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("terrain[0].gap.width must be > 0"), std::string::npos) << *why;
  EXPECT_EQ(idx, 0);
  why = validate(gap(std::numeric_limits<double>::quiet_NaN(), 0.1));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("terrain[0].gap.at must be a finite number"), std::string::npos) << *why;
  why = validate(step(0.0, 0.03));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("terrain[0].step.at must be > 0"), std::string::npos) << *why;
  why = validate(step(0.5, 0.0));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("terrain[0].step.height must not be 0"), std::string::npos) << *why;
  Terrain overlap = gap(0.3, 0.2);
  overlap.features.push_back({TerrainFeature::Kind::kStep, 0.4, 0.03});
  why = validate(overlap, &idx);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("terrain[1].step at 0.4 m overlaps terrain[0].gap (0.3..0.5 m)"),
            std::string::npos)
      << *why;
  EXPECT_EQ(idx, 1);
  // A step exactly at the far rim: a gap whose far side is higher.
  Terrain touching = gap(0.3, 0.2);
  touching.features.push_back({TerrainFeature::Kind::kStep, 0.5, 0.03});
  EXPECT_FALSE(validate(touching).has_value());
}

// A straight body with its first k links out over a gap, held from joint k at the near rim:
// tau_k = sum_{i<=k} m g x_i = m g l k^2 / 2 for equal uniform links (x_i = (k - i + 1/2) l).
TEST(Terrain, CantileverTorquesAreTheHandComputedStatics) {
  const BodyModel model(fum(), kG);
  const std::array<double, kMaxJoints> straight{};
  const double a = 0.3;
  for (int k = 1; k <= 5; ++k) {
    SCOPED_TRACE("cantilever of " + std::to_string(k) + " links");
    const double hand = kM * kG * kL * k * k / 2.0;
    EXPECT_NEAR(cantilever_torque_nm(fum(), kG, k), hand, 1e-9);
    // The head k links beyond the rim: point k (joint k) is the last one over floor.
    const RestPose rp =
        rest_on_terrain(model, contact(), gap(a, 0.5), straight.data(), a + k * kL - 1e-9);
    ASSERT_TRUE(rp.ok);
    EXPECT_NEAR(rp.theta1_rad, 0.0, 1e-9);
    EXPECT_NEAR(rp.tau_nm[static_cast<std::size_t>(k - 1)], hand, 1e-6);
    for (int j = 1; j < k; ++j) {  // inside the cantilever: the links ahead of each joint
      EXPECT_NEAR(rp.tau_nm[static_cast<std::size_t>(j - 1)], kM * kG * kL * j * j / 2.0, 1e-6);
    }
    // The body balances on the near side while its CoM (4.5 links behind the head) is over it.
    EXPECT_EQ(rp.stable, k <= 4);
  }
  // The figures the design starts from: four links about 0.9 N m, five about 1.4 N m.
  EXPECT_NEAR(cantilever_torque_nm(fum(), kG, 4), 0.909, 0.001);
  EXPECT_NEAR(cantilever_torque_nm(fum(), kG, 5), 1.420, 0.001);
}

// The head held lifted: the first k links straight and raised by beta at joint k, the rest flat
// on the floor: joint k holds the cantilever's weight at cos(beta) of its arm.
TEST(Terrain, HoldingTheHeadLiftedIsTheCantileverAtTheCosineOfItsAngle) {
  const BodyModel model(fum(), kG);
  const double beta = 30.0 * std::acos(-1.0) / 180.0;
  for (int k = 1; k <= 4; ++k) {
    SCOPED_TRACE("lifted links " + std::to_string(k));
    std::array<double, kMaxJoints> phi{};
    phi[static_cast<std::size_t>(k - 1)] = beta;
    const RestPose rp = rest_on_terrain(model, contact(), Terrain{}, phi.data(), 0.0);
    ASSERT_TRUE(rp.ok);
    EXPECT_TRUE(rp.stable);
    EXPECT_NEAR(rp.kin.p[0].z, k * kL * std::sin(beta), 1e-6);  // the head tip clear
    EXPECT_NEAR(rp.tau_nm[static_cast<std::size_t>(k - 1)],
                kM * kG * kL * k * k / 2.0 * std::cos(beta), 1e-6);
  }
}

TEST(Terrain, SupportsAreNeverOverAGap) {
  const BodyModel model(fum(), kG);
  const Terrain t = gap(0.3, 0.15);
  const CrossingPath path(t, CrossingOptions{});
  std::array<double, kMaxJoints> phi{};
  int bridged = 0;
  for (double head = 0.2; head < 1.2; head += 0.003) {
    path_shape(fum(), path, head, phi.data());
    const RestPose rp = rest_on_terrain(model, contact(), t, phi.data(), head);
    ASSERT_TRUE(rp.ok);
    EXPECT_TRUE(rp.stable) << head;
    EXPECT_FALSE(rp.dropped) << head;
    bool near = false, far = false;
    for (std::size_t e = 0; e < static_cast<std::size_t>(rp.contact.count); ++e) {
      const double d = -rp.kin.p[static_cast<std::size_t>(rp.contact.point[e])].x;
      EXPECT_TRUE(t.floor_at(d).has_value()) << "support at d = " << d << ", head at " << head;
      EXPECT_GE(rp.contact.nz_n[e], 0.0);
      near = near || d <= 0.3;
      far = far || d >= 0.45;
    }
    bridged += near && far ? 1 : 0;
  }
  EXPECT_GT(bridged, 10);  // it did rest on both rims at once
}

TEST(Terrain, AStepsSupportsLieOnTheFloorUnderThem) {
  const BodyModel model(fum(), kG);
  for (const double h : {0.03, -0.03}) {
    SCOPED_TRACE("step " + std::to_string(h));
    const Terrain t = step(0.4, h);
    const CrossingPath path(t, CrossingOptions{});
    std::array<double, kMaxJoints> phi{};
    const double head = 0.4 + 0.2;  // head on the new level, tail on the old one
    path_shape(fum(), path, head, phi.data());
    const RestPose rp = rest_on_terrain(model, contact(), t, phi.data(), head);
    ASSERT_TRUE(rp.ok);
    EXPECT_TRUE(rp.stable);
    int upper = 0, lower = 0;
    for (std::size_t e = 0; e < static_cast<std::size_t>(rp.contact.count); ++e) {
      const auto p = static_cast<std::size_t>(rp.contact.point[e]);
      const double d = -rp.kin.p[p].x;
      EXPECT_NEAR(rp.kin.p[p].z, *t.floor_at(d), 1e-3) << "point " << p;
      (d >= 0.4 ? upper : lower) += 1;
    }
    EXPECT_GE(upper, 1);
    EXPECT_GE(lower, 1);
    // Every point is on or above its floor.
    for (int p = 0; p <= kLinks; ++p) {
      const auto up = static_cast<std::size_t>(p);
      EXPECT_GE(rp.kin.p[up].z, *t.floor_at(-rp.kin.p[up].x) - 1e-6) << "point " << p;
    }
  }
}

TEST(Crossing, AGapWithinTheLimitsIsCrossedInPhases) {
  const CrossingCheck c = check_crossing(fum(), contact(), limits(0.2), gap(0.3, 0.15));
  EXPECT_FALSE(c.violation.has_value());
  ASSERT_EQ(c.features.size(), 1U);
  // 0.15 m = 2.01 links: the worst is a 3-link cantilever, 9/2 m g l.
  EXPECT_NEAR(c.features[0].peak_torque_nm, 4.5 * kM * kG * kL, 0.01);
  EXPECT_EQ(c.features[0].peak_phase, CrossPhase::kReach);
  EXPECT_GT(c.poses, 300U);
}

TEST(Crossing, TheWidestGapIsFoundAndATooWideOneRefusedNamingIt) {
  const double widest = widest_gap_m(fum(), contact(), limits(0.2));
  // Four links out balance on the near rim (0.91 N m < 1.2 N m); a fifth would tip the body.
  EXPECT_GT(widest, 4 * kL - 2e-3);
  EXPECT_LT(widest, 4 * kL + 2e-3);
  EXPECT_FALSE(check_crossing(fum(), contact(), limits(0.2), gap(0.3, widest - 0.002))
                   .violation.has_value());
  const CrossingCheck c = check_crossing(fum(), contact(), limits(0.2), gap(0.3, widest + 0.01));
  ASSERT_TRUE(c.violation.has_value());
  EXPECT_EQ(c.violation->phase, CrossPhase::kReach);
  EXPECT_EQ(c.violation->feature, 0);
  // A body of more links (the same link) is torque-bound: 5 links at 1.42 N m > 1.2 N m.
  const RobotParams long_body = RobotParams::uniform_rods(16, kL, kM);
  const CrossingCheck lc =
      check_crossing(long_body, contact(), limits(0.2), gap(0.3, 4 * kL + 0.01));
  ASSERT_TRUE(lc.violation.has_value());
  EXPECT_EQ(lc.violation->kind, Violation::Kind::kJointTorque);
  EXPECT_EQ(lc.violation->joint, 5);
  EXPECT_NEAR(lc.violation->value, 12.5 * kM * kG * kL, 0.01);
  EXPECT_NEAR(lc.violation->limit, 1.2, 1e-12);
  EXPECT_NEAR(widest_gap_m(long_body, contact(), limits(0.2)), 4 * kL, 2e-3);
  EXPECT_NEAR(widest_gap_m(long_body, contact(), limits(0.0)), 5 * kL, 2e-3);
}

TEST(Crossing, StepsUpAndDownWithinTheLimits) {
  for (const double h : {0.03, -0.03}) {
    SCOPED_TRACE("step " + std::to_string(h));
    const CrossingCheck c = check_crossing(fum(), contact(), limits(0.2), step(0.3, h));
    EXPECT_FALSE(c.violation.has_value());
    ASSERT_EQ(c.features.size(), 1U);
    EXPECT_GT(c.features[0].peak_torque_nm, 0.1);
    EXPECT_LT(c.features[0].peak_torque_nm, 1.2);
  }
  const double up = tallest_step_m(fum(), contact(), limits(0.2), true);
  const double down = tallest_step_m(fum(), contact(), limits(0.2), false);
  EXPECT_GT(up, 0.03);
  EXPECT_GT(down, 0.03);
  // Geometry and balance alone reach at least as high as within the torque too.
  CrossingOptions reach;
  reach.check_torque = false;
  EXPECT_GE(tallest_step_m(fum(), contact(), limits(0.2), true, reach), up);
  // A step taller than the tallest is refused.
  EXPECT_TRUE(
      check_crossing(fum(), contact(), limits(0.2), step(0.3, up + 0.01)).violation.has_value());
}

}  // namespace
}  // namespace snake3::gait
