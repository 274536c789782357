// The physics world driven straight from the gait's trajectory (no bus): the body crawls head
// first, the same run twice gives the same numbers, and a gait beyond the AX-12's 1.5 N·m
// saturates the servos at their torque limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "fum_body.hpp"
#include "snake3/gait/trajectory.hpp"
#include "snake3/physics/world.hpp"

namespace snake3::sim::physics {
namespace {

using namespace fum_body;  // kLinks, kLinkLength, kLinkMass, the gaits

struct CrawlRun {
  std::vector<double> com_x, com_z, torque;  // per 10 ms control tick; torque: all joints
  double peak_torque_nm = 0.0;
  double saturated_s = 0.0;  // time some servo spent at full duty
};

// Goals from the trajectory at 100 Hz (the firmware's loop rate), physics in lockstep.
CrawlRun crawl(const gait::GaitParams& g, double seconds, LinkEnd end = LinkEnd::kRounded) {
  BodyParams body = uniform_body(kLinks, kLinkLength, kLinkMass);
  body.link_end = end;
  auto created = World::create(body, WorldParams{});
  EXPECT_TRUE(created.has_value());
  World& w = *created.value();
  const gait::Trajectory traj(gait::RobotParams::uniform_rods(kLinks, kLinkLength, kLinkMass), g);
  gait::JointSample js;
  CrawlRun r;
  const double tick = 0.01;
  for (int k = 1; k * tick <= seconds + 1e-9; ++k) {
    const double t = k * tick;
    traj.sample(t, js);
    for (int j = 0; j < w.joints(); ++j) w.set_goal(j, js.phi_rad[static_cast<std::size_t>(j)]);
    w.step_to(t);
    const Vec3 c = w.com();
    r.com_x.push_back(c.x);
    r.com_z.push_back(c.z);
    bool saturated = false;
    for (int j = 0; j < w.joints(); ++j) {
      r.torque.push_back(w.joint(j).torque_nm);
      r.peak_torque_nm = std::max(r.peak_torque_nm, w.take_peak_torque(j));
      saturated = saturated || std::fabs(w.joint(j).duty) >= 1.0 - 1e-9;
    }
    if (saturated) r.saturated_s += tick;
  }
  return r;
}

TEST(World, TheFirmwaresGaitCrawlsHeadFirst) {
  const CrawlRun r = crawl(fum_gait(), 12.0);
  // Head first is +x. After the 2 s ramp, more than a wave period (6.7 s) of steady crawl.
  const double travel = r.com_x.back() - r.com_x[200];
  EXPECT_GT(travel, 0.05) << "the CoM moved " << travel << " m in 10 s";
  // It stays on the floor and upright: CoM between the axis height and the body's top.
  const auto [zmin, zmax] = std::minmax_element(r.com_z.begin(), r.com_z.end());
  EXPECT_GT(*zmin, 0.02);
  EXPECT_LT(*zmax, 0.12);
  EXPECT_LT(r.peak_torque_nm, 1.5);  // the planner's gait is within the AX-12's torque
}

TEST(World, AWaveRunningTheOtherWayCrawlsTailFirst) {
  gait::GaitParams g = fum_gait();
  g.wave_speed_mps = -0.05;
  const CrawlRun r = crawl(g, 12.0);
  EXPECT_LT(r.com_x.back() - r.com_x[200], -0.05);
}

TEST(World, TheSameRunTwiceGivesTheSameNumbers) {
  const CrawlRun a = crawl(fum_gait(), 4.0, LinkEnd::kFlat);
  const CrawlRun b = crawl(fum_gait(), 4.0, LinkEnd::kFlat);
  // Bit for bit: single-threaded MuJoCo, fixed step, no wall clock, no randomness.
  EXPECT_EQ(a.com_x, b.com_x);
  EXPECT_EQ(a.com_z, b.com_z);
  EXPECT_EQ(a.torque, b.torque);
}

TEST(World, AGaitBeyondTheTorqueLimitSaturatesTheServos) {
  // The servos can only give 1.5 N·m of what this gait asks.
  const CrawlRun r = crawl(beyond_torque_gait(), 10.0);
  EXPECT_GT(r.saturated_s, 0.2) << "no servo reached full duty";
  EXPECT_GT(r.peak_torque_nm, 1.4);
  // Never more than the stall torque plus the back-EMF braking of a back-driven motor.
  EXPECT_LT(r.peak_torque_nm, 3.0);
}

TEST(World, TorqueLimitRegisterCapsTheDrive) {
  BodyParams body = uniform_body(kLinks, kLinkLength, kLinkMass);
  auto created = World::create(body, WorldParams{});
  ASSERT_TRUE(created.has_value());
  World& w = *created.value();
  ServoSettings s;
  s.torque_limit_fraction = 0.2;  // Torque Limit 205: 0.3 N·m
  for (int j = 0; j < w.joints(); ++j) w.set_servo(j, s);
  // Ask the middle joint to fold far beyond what 0.3 N·m can lift.
  w.set_goal(3, 1.0);
  w.step_to(1.0);
  EXPECT_NEAR(std::fabs(w.joint(3).duty), 0.2, 1e-9);
  EXPECT_LE(std::fabs(w.joint(3).torque_nm), 0.3 + 1e-6 + 0.25 * std::fabs(w.joint(3).speed_radps));
  EXPECT_LT(w.joint(3).angle_rad, 1.0 - 0.1);  // it did not get there
}

TEST(World, JointsStopAtTheirHardStops) {
  auto created = World::create(uniform_body(kLinks, kLinkLength, kLinkMass), WorldParams{});
  ASSERT_TRUE(created.has_value());
  World& w = *created.value();
  // Goal beyond the ±62.5° range on the (light) tail joint: the stop holds it.
  w.set_goal(7, 1.5);
  w.step_to(2.0);
  const double range = 125.0 / 2.0 * 3.14159265358979323846 / 180.0;
  EXPECT_LT(w.joint(7).angle_rad, range + 0.03);
  EXPECT_GT(w.joint(7).angle_rad, range - 0.1);
}

}  // namespace
}  // namespace snake3::sim::physics
