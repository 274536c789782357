// Config -> gait library parameters: every field arrives, the CoM offset changes reference
// point (rear joint in the YAML, front point P_i of eq. 15 in the gait library), and both
// shipped configurations pass the gait library's own validation.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"

namespace {

using namespace snake3;

std::filesystem::path configs_dir() {
  // The source tree from the build (not __FILE__: a compiler cache may make that relative).
  return std::filesystem::path(SNAKE3_SOURCE_DIR) / "configs";
}

TEST(ConfigToGait, EveryFieldArrivesInTheGaitTypes) {
  const auto c = config::parse_config(
      "robot: {links: 3, link_length: [0.1, 0.2, 0.3], link_mass: 0.5, com_offset: [0.02, 0.1, "
      "0.25], inertia: 0.001}\n"
      "gait: {alpha: 0.4, kn: 1.5, profile: paper, duration: 10, accel: 0.1}\n"
      "contact: {mu: 0.5, gravity: 9.8, support_rule: minimum-norm, touch_tolerance: 0.002}\n"
      "limits: {joint_range_deg: 100, max_joint_speed_dps: 200, max_torque_nm: 1.2, "
      "torque_margin: 0.1, check_stability: false}\n",
      "t.yaml");
  ASSERT_TRUE(c.has_value()) << c.error().describe();
  const auto g = config::to_gait(*c);
  ASSERT_TRUE(g.has_value()) << g.error().describe();
  EXPECT_EQ(g->robot.links, 3);
  EXPECT_DOUBLE_EQ(g->robot.link_length_m[2], 0.3);
  EXPECT_DOUBLE_EQ(g->robot.link_mass_kg[1], 0.5);
  EXPECT_DOUBLE_EQ(g->robot.inertia_kgm2[0], 0.001);
  // 0.02 m from the rear joint of a 0.1 m link is 0.08 m from its front point.
  EXPECT_DOUBLE_EQ(g->robot.com_offset_m[0], 0.08);
  EXPECT_DOUBLE_EQ(g->robot.com_offset_m[1], 0.1);
  EXPECT_DOUBLE_EQ(g->robot.com_offset_m[2], 0.05);
  EXPECT_DOUBLE_EQ(g->gait.alpha_rad, 0.4);
  EXPECT_DOUBLE_EQ(g->gait.kn, 1.5);
  EXPECT_DOUBLE_EQ(g->gait.body_length_m, 0.6);
  EXPECT_EQ(g->gait.profile, gait::Profile::kPaper);
  EXPECT_DOUBLE_EQ(g->gait.duration_s, 10.0);
  EXPECT_DOUBLE_EQ(g->gait.accel_mps2, 0.1);
  EXPECT_DOUBLE_EQ(g->contact.mu, 0.5);
  EXPECT_DOUBLE_EQ(g->contact.gravity_mps2, 9.8);
  EXPECT_EQ(g->contact.rule, gait::SupportRule::kMinimumNorm);
  EXPECT_DOUBLE_EQ(g->contact.touch_tolerance_m, 0.002);
  EXPECT_DOUBLE_EQ(g->limits.joint_range_deg, 100.0);
  EXPECT_DOUBLE_EQ(g->limits.max_joint_speed_dps, 200.0);
  EXPECT_DOUBLE_EQ(g->limits.max_torque_nm, 1.2);
  EXPECT_DOUBLE_EQ(g->limits.torque_margin, 0.1);
  EXPECT_FALSE(g->limits.check_stability);
}

TEST(ConfigToGait, TheDefaultRodMatchesTheGaitLibrarysUniformRods) {
  const auto c = config::parse_config(
      "robot: {links: 16, link_length: 0.1, link_mass: 0.1}\ngait: {alpha: 0.5, kn: 2}\n",
      "t.yaml");
  ASSERT_TRUE(c.has_value());
  const auto g = config::to_gait(c->robot);
  const auto rods = gait::RobotParams::uniform_rods(16, 0.1, 0.1);
  EXPECT_EQ(g.link_length_m, rods.link_length_m);
  EXPECT_EQ(g.link_mass_kg, rods.link_mass_kg);
  EXPECT_EQ(g.com_offset_m, rods.com_offset_m);
  for (std::size_t i = 0; i < 16; ++i) {
    EXPECT_DOUBLE_EQ(g.inertia_kgm2[i], rods.inertia_kgm2[i]);
  }
}

TEST(ConfigToGait, BothShippedConfigsAreAcceptedByTheGaitLibrary) {
  for (const char* name : {"fum-snake3.yaml", "paper-table1.yaml"}) {
    const auto c = config::load_config((configs_dir() / name).string());
    ASSERT_TRUE(c.has_value()) << c.error().describe();
    const auto g = config::to_gait(*c);
    EXPECT_TRUE(g.has_value()) << name << ": " << g.error().describe();
  }
}

}  // namespace
