// The configuration's `terrain:` section: absent = the flat floor; gaps and steps read in order;
// every bad feature (overlap, negative width, NaN, a step taller than the body can reach, a
// misspelt key) refused with the feature's key and its line; written back by to_yaml().
#include <gtest/gtest.h>

#include <string>

#include "snake3/config/config.hpp"
#include "snake3/config/emit.hpp"

namespace {

using snake3::config::ConfigError;
using snake3::config::parse_config;
using snake3::config::TerrainFeatureConfig;
using Kind = ConfigError::Kind;

// The FUM Snake-3's body and gait; line numbers below refer to this text + the terrain lines.
const std::string kBody =
    "robot:\n"                       // 1
    "  links: 9\n"                   // 2
    "  link_length: 0.0744444444\n"  // 3
    "  link_mass: 0.155555556\n"     // 4
    "gait:\n"                        // 5
    "  alpha: 0.6\n"                 // 6
    "  kn: 2.0\n"                    // 7
    "limits:\n"                      // 8
    "  torque_margin: 0.2\n";        // 9

ConfigError refused(const std::string& terrain) {
  auto c = parse_config(kBody + terrain, "t.yaml");
  EXPECT_FALSE(c.has_value());
  return c.has_value() ? ConfigError{} : c.error();
}

TEST(ConfigTerrain, AbsentIsTheFlatFloor) {
  auto c = parse_config(kBody, "t.yaml");
  ASSERT_TRUE(c.has_value()) << c.error().describe();
  EXPECT_TRUE(c.value().terrain.empty());
  // Not listed among the defaulted sections: the flat floor is no forgotten setting.
  for (const auto& s : c.value().defaulted_sections) EXPECT_NE(s, "terrain");
}

TEST(ConfigTerrain, GapsAndStepsInOrder) {
  auto c = parse_config(kBody +
                            "terrain:\n"                              // 10
                            "  - {gap: {at: 0.30, width: 0.15}}\n"    // 11
                            "  - {step: {at: 0.80, height: 0.03}}\n"  // 12
                            "  - step: {at: 1.20, height: -0.03}\n",  // 13
                        "t.yaml");
  ASSERT_TRUE(c.has_value()) << c.error().describe();
  const auto& t = c.value().terrain;
  ASSERT_EQ(t.size(), 3U);
  EXPECT_EQ(t[0].kind, TerrainFeatureConfig::Kind::kGap);
  EXPECT_DOUBLE_EQ(t[0].at_m, 0.30);
  EXPECT_DOUBLE_EQ(t[0].size_m, 0.15);
  EXPECT_EQ(t[1].kind, TerrainFeatureConfig::Kind::kStep);
  EXPECT_DOUBLE_EQ(t[2].size_m, -0.03);
  // Written back and read again: the same terrain.
  auto again = parse_config(snake3::config::to_yaml(c.value()), "again.yaml");
  ASSERT_TRUE(again.has_value()) << again.error().describe();
  ASSERT_EQ(again.value().terrain.size(), 3U);
  EXPECT_DOUBLE_EQ(again.value().terrain[1].size_m, 0.03);
  EXPECT_EQ(again.value().terrain[2].kind, TerrainFeatureConfig::Kind::kStep);
}

TEST(ConfigTerrain, ANegativeWidthNamesItsKeyAndLine) {
  const ConfigError e = refused("terrain:\n  - {gap: {at: 0.3, width: -0.1}}\n");
  EXPECT_EQ(e.kind, Kind::kBadValue);
  EXPECT_EQ(e.key, "terrain[0].gap.width");
  EXPECT_EQ(e.line, 11);
  EXPECT_NE(e.describe().find("t.yaml:11: terrain[0].gap.width"), std::string::npos)
      << e.describe();
  EXPECT_NE(e.message.find("must be > 0"), std::string::npos) << e.message;
}

TEST(ConfigTerrain, OverlappingFeaturesAreRefused) {
  const ConfigError e = refused(
      "terrain:\n"
      "  - {gap: {at: 0.3, width: 0.2}}\n"       // 11
      "  - {step: {at: 0.4, height: 0.03}}\n");  // 12
  EXPECT_EQ(e.key, "terrain[1].step.at");
  EXPECT_EQ(e.line, 12);
  EXPECT_NE(e.message.find("overlaps terrain[0].gap"), std::string::npos) << e.message;
}

TEST(ConfigTerrain, NaNAndWrongShapesAreRefused) {
  ConfigError e = refused("terrain:\n  - {gap: {at: nan, width: 0.1}}\n");
  EXPECT_EQ(e.key, "terrain[0].gap.at");
  EXPECT_EQ(e.line, 11);
  EXPECT_NE(e.message.find("finite"), std::string::npos) << e.message;
  e = refused("terrain:\n  - {gap: {at: 0.3, wdth: 0.1}}\n");
  EXPECT_EQ(e.kind, Kind::kUnknownKey);
  EXPECT_EQ(e.key, "terrain[0].gap.wdth");
  EXPECT_NE(e.message.find("did you mean 'width'"), std::string::npos) << e.message;
  e = refused("terrain:\n  - {hole: {at: 0.3, width: 0.1}}\n");
  EXPECT_EQ(e.kind, Kind::kUnknownKey);
  EXPECT_EQ(e.key, "terrain[0].hole");
  e = refused("terrain:\n  - {step: {at: 0.3}}\n");
  EXPECT_EQ(e.kind, Kind::kMissing);
  EXPECT_EQ(e.key, "terrain[0].step.height");
  e = refused("terrain: {gap: {at: 0.3, width: 0.1}}\n");
  EXPECT_EQ(e.kind, Kind::kWrongType);
  EXPECT_EQ(e.key, "terrain");
}

TEST(ConfigTerrain, AStepTallerThanTheBodyCanReachIsRefused) {
  const ConfigError e = refused("terrain:\n  - {step: {at: 0.5, height: 0.25}}\n");
  EXPECT_EQ(e.kind, Kind::kBadValue);
  EXPECT_EQ(e.key, "terrain[0].step.height");
  EXPECT_EQ(e.line, 11);
  EXPECT_NE(e.message.find("taller than this body can reach (up 0.13"), std::string::npos)
      << e.message;
  // A step it can reach loads (whether the servos can lift it is the plan's business).
  EXPECT_TRUE(parse_config(kBody + "terrain:\n  - {step: {at: 0.5, height: 0.06}}\n", "t.yaml")
                  .has_value());
}

}  // namespace

// `maneuvers:` read in order, written back, and every bad entry refused with its key and line.
namespace {

using snake3::config::ManeuverConfig;

TEST(ConfigManeuvers, LiftsAndLoweringsReadAndWrittenBack) {
  auto c = parse_config(kBody +
                            "maneuvers:\n"                                             // 10
                            "  - {lift_head: {at: 2.0, links: 2}}\n"                   // 11
                            "  - {lower_head: {at: 12.0, ramp: 2.0}}\n"                // 12
                            "  - {lift_head: {at: 15.0, links: 3, angle_deg: 20}}\n",  // 13
                        "m.yaml");
  ASSERT_TRUE(c.has_value()) << c.error().describe();
  const auto& m = c.value().maneuvers;
  ASSERT_EQ(m.size(), 3U);
  EXPECT_EQ(m[0].kind, ManeuverConfig::Kind::kLiftHead);
  EXPECT_EQ(m[0].links, 2);
  EXPECT_DOUBLE_EQ(m[0].angle_deg, 30.0);
  EXPECT_DOUBLE_EQ(m[0].ramp_s, 1.5);
  EXPECT_EQ(m[1].kind, ManeuverConfig::Kind::kLowerHead);
  EXPECT_DOUBLE_EQ(m[1].ramp_s, 2.0);
  EXPECT_DOUBLE_EQ(m[2].angle_deg, 20.0);
  auto again = parse_config(snake3::config::to_yaml(c.value()), "again.yaml");
  ASSERT_TRUE(again.has_value()) << again.error().describe();
  ASSERT_EQ(again.value().maneuvers.size(), 3U);
  EXPECT_EQ(again.value().maneuvers[2].links, 3);
  EXPECT_TRUE(parse_config(kBody, "m.yaml").value().maneuvers.empty());
}

TEST(ConfigManeuvers, BadEntriesAreRefusedNamingKeyAndLine) {
  struct Case {
    std::string text, key, words;
  };
  const Case cases[] = {
      {"  - {lift_head: {at: 1.0, links: 9}}\n", "maneuvers[0].lift_head.links", ""},
      {"  - {lift_head: {at: -1.0, links: 2}}\n", "maneuvers[0].lift_head.at", ">= 0"},
      {"  - {lift_head: {at: 1.0, links: 2, angle_deg: 70}}\n", "maneuvers[0].lift_head.angle_deg",
       "62.5"},
      {"  - {lift_head: {at: 1.0, links: 2, ramp: 0}}\n", "maneuvers[0].lift_head.ramp", "> 0"},
      {"  - {lower_head: {at: 1.0}}\n", "maneuvers[0].lower_head", "not lifted"},
      {"  - {lift_head: {at: 1.0, links: 2}}\n  - {lift_head: {at: 5.0, links: 2}}\n",
       "maneuvers[1].lift_head", "lifted already"},
      {"  - {lift_head: {at: 1.0, links: 2}}\n  - {lower_head: {at: 2.0}}\n",
       "maneuvers[1].lower_head.at", "2.5"},
      {"  - {lift_head: {at: 1.0, link: 2}}\n", "maneuvers[0].lift_head.link", "links"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const ConfigError e = refused("maneuvers:\n" + c.text);
    const std::string d = e.describe();
    EXPECT_NE(d.find("t.yaml:1"), std::string::npos) << d;
    EXPECT_NE(d.find(c.key), std::string::npos) << d;
    EXPECT_NE(d.find(c.words), std::string::npos) << d;
  }
}

}  // namespace

namespace {

TEST(ConfigCrossing, AbsentHasNoStrideAndTheDefaults) {
  auto c = parse_config(kBody, "t.yaml");
  ASSERT_TRUE(c.has_value()) << c.error().describe();
  const auto& x = c.value().crossing;
  EXPECT_FALSE(x.stride_m.has_value());
  EXPECT_DOUBLE_EQ(x.tolerance, 0.05);
  EXPECT_DOUBLE_EQ(x.margin_m, 0.03);
  EXPECT_EQ(x.lift_links, 1);
}

TEST(ConfigCrossing, ReadAndWrittenBack) {
  auto c = parse_config(kBody +
                            "crossing:\n"                                                  // 10
                            "  {stride: 0.09, tolerance: 0.1, margin: 0.04, ramp: 1.5,\n"  // 11
                            "   lift_deg: 20, lift_links: 2, gap_lift_deg: 30}\n",         // 12
                        "t.yaml");
  ASSERT_TRUE(c.has_value()) << c.error().describe();
  const auto& x = c.value().crossing;
  ASSERT_TRUE(x.stride_m.has_value());
  EXPECT_DOUBLE_EQ(*x.stride_m, 0.09);
  EXPECT_DOUBLE_EQ(x.tolerance, 0.1);
  EXPECT_DOUBLE_EQ(x.margin_m, 0.04);
  EXPECT_DOUBLE_EQ(x.ramp_s, 1.5);
  EXPECT_DOUBLE_EQ(x.lift_deg, 20);
  EXPECT_EQ(x.lift_links, 2);
  EXPECT_DOUBLE_EQ(x.gap_lift_deg, 30);
  auto again = parse_config(snake3::config::to_yaml(c.value()), "again.yaml");
  ASSERT_TRUE(again.has_value()) << again.error().describe();
  EXPECT_DOUBLE_EQ(*again.value().crossing.stride_m, 0.09);
  EXPECT_EQ(again.value().crossing.lift_links, 2);
}

TEST(ConfigCrossing, BadValuesAreRefusedNamingTheKey) {
  struct Case {
    std::string text, key;
  };
  for (const Case& k : {Case{"crossing: {stride: 0}\n", "crossing.stride"},
                        Case{"crossing: {stride: -0.1}\n", "crossing.stride"},
                        Case{"crossing: {tolerance: 0.95}\n", "crossing.tolerance"},
                        Case{"crossing: {margin: -0.01}\n", "crossing.margin"},
                        Case{"crossing: {ramp: 0}\n", "crossing.ramp"},
                        Case{"crossing: {lift_deg: 70}\n", "crossing.lift_deg"},
                        Case{"crossing: {gap_lift_deg: -1}\n", "crossing.gap_lift_deg"},
                        Case{"crossing: {lift_links: 9}\n", "crossing.lift_links"},
                        Case{"crossing: {stride: .nan}\n", "crossing.stride"}}) {
    SCOPED_TRACE(k.text);
    const ConfigError e = refused(k.text);
    EXPECT_EQ(e.key, k.key) << e.describe();
    EXPECT_EQ(e.line, 10) << e.describe();
  }
  const ConfigError typo = refused("crossing: {strid: 0.09}\n");
  EXPECT_EQ(typo.kind, Kind::kUnknownKey);
  EXPECT_NE(typo.describe().find("stride"), std::string::npos) << typo.describe();
}

}  // namespace
