// The terrain through the firmware: `snake3 run` refuses a crossing beyond the limits with exit 4
// before a byte reaches the bus, naming the feature, phase and the widest gap this body crosses;
// `snake3 plan` prints one line per feature with the widest gap and tallest steps, and refuses
// (exit 4) the same way.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "sim_fixture.hpp"

namespace snake3::app {
namespace {

using testing::fum_config;
using testing::sim_options;

struct Cli {
  int code = -1;
  std::string out, err;
};

Cli plan(const std::vector<std::string>& rest) {
  // Built front to back: an insert at begin() trips GCC 12's -Wnull-dereference on armel.
  std::vector<std::string> args{"plan"};
  args.insert(args.end(), rest.begin(), rest.end());
  constexpr std::array<AddCommand, 1> kPlanOnly{add_plan};
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  Cli r;
  r.code = run_cli(args, kPlanOnly, "test");
  r.out = ::testing::internal::GetCapturedStdout();
  r.err = ::testing::internal::GetCapturedStderr();
  return r;
}

const std::string kFum = std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml";

TEST(TerrainRun, ATooWideGapIsRefusedBeforeAnyByteIsSent) {
  sim::VirtualBus vb(testing::chain_1_to_8());
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin,
              fum_config({"limits.torque_margin=0.2", "terrain=[{gap: {at: 0.3, width: 0.40}}]"}),
              sim_options(4.0));
  EXPECT_EQ(robot.run(), kExitRefused);
  EXPECT_EQ(vb.chain().stats().packets_in, 0U);  // nothing reached the bus
}

TEST(TerrainRun, TheRefusalNamesFeaturePhaseAndTheWidestGap) {
  sim::VirtualBus vb(testing::chain_1_to_8());
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin,
              fum_config({"limits.torque_margin=0.2", "terrain=[{gap: {at: 0.3, width: 0.40}}]"}),
              sim_options(4.0));
  const auto st = robot.plan_gait();
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().exit_code, kExitRefused);
  const std::string& m = st.error().message;
  EXPECT_NE(m.find("terrain[0].gap (0.400 m wide at 0.30 m), phase reach"), std::string::npos) << m;
  EXPECT_NE(m.find("the widest gap this body crosses within the limits is 0.29"), std::string::npos)
      << m;
}

// The loop's own crossing is planned before the bus too: a gap within the planner's limits but
// so near the head that its blends would have to start before the gait does is refused, exit 4,
// naming the nearest position that has time; a blend (crossing.ramp) faster than the joint speed
// limit is refused the same way.
TEST(TerrainRun, TheLoopsCrossingIsRefusedBeforeAnyByteWhenItCannotBeRun) {
  {
    sim::VirtualBus vb(testing::chain_1_to_8());
    hal::NoDirectionPin pin;
    Robot robot(vb.port(), vb.clock(), pin,
                fum_config({"limits.torque_margin=0.2", "terrain=[{gap: {at: 0.02, width: 0.15}}]",
                            "crossing.stride=0.0898"}),
                sim_options(4.0));
    const auto st = robot.plan_gait();
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().exit_code, kExitRefused);
    const std::string& m = st.error().message;
    EXPECT_NE(m.find("terrain[0].gap (0.150 m wide at 0.02 m): too near for the loop's crossing"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("it needs to be at least 0.02"), std::string::npos) << m;
  }
  {
    // A blend so short that the head's lift turns joint 1 faster than the limit.
    sim::VirtualBus vb(testing::chain_1_to_8());
    hal::NoDirectionPin pin;
    Robot robot(vb.port(), vb.clock(), pin,
                fum_config({"limits.torque_margin=0.2", "terrain=[{gap: {at: 0.05, width: 0.15}}]",
                            "crossing.stride=0.0898", "crossing.ramp=0.05",
                            "limits.max_joint_speed_dps=120"}),
                sim_options(4.0));
    EXPECT_EQ(robot.run(), kExitRefused);
    EXPECT_EQ(vb.chain().stats().packets_in, 0U);  // nothing reached the bus
  }
}

TEST(TerrainPlan, PlanPrintsTheCrossingAndTheWidestGap) {
  const Cli r = plan({"--config", kFum, "--set", "limits.torque_margin=0.2", "--set",
                      "terrain=[{gap: {at: 0.3, width: 0.15}}, {step: {at: 1.2, height: 0.03}}]"});
  EXPECT_EQ(r.code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("terrain: 2 features"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("terrain[0].gap (0.150 m wide at 0.30 m): crossed in plan, peak 0.511 "
                       "N·m at joint 3 (reach"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("terrain[1].step (0.030 m up at 1.20 m): crossed in plan"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("widest gap within the limits: 0.29"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tallest step up within the limits: 0.1"), std::string::npos) << r.out;
}

#if SNAKE3_WITH_PLOT
// The PNG's height from its IHDR chunk (bytes 20..23, big-endian).
int png_height(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 24> h{};
  in.read(reinterpret_cast<char*>(h.data()), static_cast<std::streamsize>(h.size()));
  if (!in) return -1;
  return (h[20] << 24) | (h[21] << 16) | (h[22] << 8) | h[23];
}

TEST(TerrainPlan, ThePlotAddsTheFilmStripAndTheTorquesAlongTheCrossing) {
  const auto flat_png =
      (std::filesystem::temp_directory_path() / "snake3_terrain_flat.png").string();
  const auto gap_png = (std::filesystem::temp_directory_path() / "snake3_terrain_gap.png").string();
  const Cli flat = plan({"--config", kFum, "--plot", flat_png});
  ASSERT_EQ(flat.code, kExitOk) << flat.err;
  const Cli gap = plan(
      {"--config", kFum, "--set", "terrain=[{gap: {at: 0.3, width: 0.2}}]", "--plot", gap_png});
  ASSERT_EQ(gap.code, kExitOk) << gap.err;
  const int h0 = png_height(flat_png), h1 = png_height(gap_png);
  ASSERT_GT(h0, 0);
  EXPECT_GT(h1, h0 + 600);  // two more panels of 400 px
  std::filesystem::remove(flat_png);
  std::filesystem::remove(gap_png);
}
#else
TEST(TerrainPlan, APlotOnABuildWithoutPlotsIsAUsageErrorSayingSo) {
  const Cli r = plan({"--config", kFum, "--set", "terrain=[{gap: {at: 0.3, width: 0.2}}]", "--plot",
                      "unused.png"});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_NE(r.err.find("this build has no plots"), std::string::npos) << r.err;
}
#endif

TEST(TerrainPlan, ATooWideGapIsExit4NamingTheWidest) {
  const Cli r = plan({"--config", kFum, "--set", "limits.torque_margin=0.2", "--set",
                      "terrain=[{gap: {at: 0.3, width: 0.35}}]"});
  EXPECT_EQ(r.code, kExitRefused);
  EXPECT_NE(r.err.find("refused: terrain[0].gap (0.350 m wide at 0.30 m), phase reach"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("widest gap this body crosses within the limits is 0.29"), std::string::npos)
      << r.err;
}

TEST(TerrainPlan, BadTerrainIsExit2NamingKeyAndLine) {
  const Cli r = plan({"--config", kFum, "--set", "terrain=[{gap: {at: 0.3, width: -0.1}}]"});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_NE(r.err.find("terrain[0].gap.width"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace snake3::app
