// The terrain on the physics body through `snake3 run --sim --set sim.backend=physics`: the
// MuJoCo world has the gap (a trench deeper than the robot is tall) and the step, and the run's
// summary has one line per feature. Short runs with the feature just ahead of the head: the
// head crosses a 0.15 m gap without touching its bottom and gets onto a 30 mm step; a body that
// touches a gap's bottom is a failure the summary names, exit 3. The loop runs the crossing
// (crossing: in configs/fum-snake3.yaml): a 0.15 m gap bridged and a 30 mm step climbed whole;
// without crossing.stride it runs the plain wave, which lets the head drop into a wide gap.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"

namespace snake3::app {
namespace {

struct Cli {
  int code = -1;
  std::string out, err;
};

Cli run_physics(const std::string& terrain, double duration_s,
                const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"run",
                                   "--config",
                                   std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml",
                                   "--sim",
                                   "--set",
                                   "sim.backend=physics",
                                   "--set",
                                   "limits.torque_margin=0.2",
                                   "--set",
                                   "terrain=[" + terrain + "]",
                                   "--duration",
                                   std::to_string(duration_s)};
  args.insert(args.end(), extra.begin(), extra.end());
  constexpr std::array<AddCommand, 1> kRunOnly{add_run};
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  Cli r;
  r.code = run_cli(args, kRunOnly, "test");
  r.out = ::testing::internal::GetCapturedStdout();
  r.err = ::testing::internal::GetCapturedStderr();
  return r;
}

TEST(TerrainPhysics, TheHeadCrossesAGapWithoutTouchingItsBottom) {
  const Cli r = run_physics("{gap: {at: 0.05, width: 0.15}}", 16.0);
  EXPECT_EQ(r.code, kExitOk) << r.out << r.err;
  EXPECT_NE(r.out.find("terrain[0].gap (0.150 m wide at 0.05 m): not crossed (head across at"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("lowest body point over it -0.0"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("FAILED"), std::string::npos) << r.out;
}

TEST(TerrainPhysics, TheHeadGetsOntoAStep) {
  const Cli r = run_physics("{step: {at: 0.05, height: 0.03}}", 16.0);
  EXPECT_EQ(r.code, kExitOk) << r.out << r.err;
  EXPECT_NE(r.out.find("terrain[0].step (0.030 m up at 0.05 m): not crossed (head across at"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("FAILED"), std::string::npos) << r.out;
}

TEST(TerrainPhysics, TouchingAGapsBottomIsAFailureNamedInTheSummary) {
  // 0.27 m: within the planner's 0.299 m, but the flat floor's wave (no crossing.stride: the
  // loop runs the plain wave, and says so) lets the head drop into it.
  const Cli r =
      run_physics("{gap: {at: 0.02, width: 0.27}}", 20.0, {"--set", "crossing.stride=null"});
  EXPECT_EQ(r.code, kExitFault) << r.out << r.err;
  EXPECT_NE(r.out.find("FAILED: the body touched the gap's bottom at"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("touched the bottom of a gap"), std::string::npos) << r.err;
}

// The number after `key` on the summary's line of feature 0 (NaN when absent).
double number_after(const std::string& text, const std::string& key) {
  const auto line = text.find("terrain[0].");
  if (line == std::string::npos) return std::nan("");
  const auto at = text.find(key, line);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(text.c_str() + at + key.size(), nullptr);
}

TEST(TerrainPhysics, TheLoopsCrossingBridgesA015mGapWhole) {
  // The head lifted as it reaches across, the section over the gap held straight while the
  // joints on the floor keep the wave, the tail lifted as it leaves: the whole body across.
  const Cli r = run_physics("{gap: {at: 0.05, width: 0.15}}", 78.0);
  EXPECT_EQ(r.code, kExitOk) << r.out << r.err;
  EXPECT_NE(r.out.find("terrain[0].gap (0.150 m wide at 0.05 m): crossed at"), std::string::npos)
      << r.out;
  // Held at the rims' height: no point sagged more than 3 cm (the trench is 12 cm deep).
  const double lowest = number_after(r.out, "lowest body point over it ");
  EXPECT_GT(lowest, -0.03) << r.out;
  const double load = number_after(r.out, "peak measured load ");
  EXPECT_LT(load, 1.2) << r.out;  // the usable torque at limits.torque_margin 0.2
  // The stride line (what crossing.stride is calibrated from): the steady speed times the
  // 6.70 s wave period of the shipped gait.
  const auto sp = r.out.find("physics: steady speed ");
  const auto st = r.out.find("physics: stride ");
  ASSERT_NE(sp, std::string::npos) << r.out;
  ASSERT_NE(st, std::string::npos) << r.out;
  const double speed = std::strtod(r.out.c_str() + sp + 22, nullptr) * 1e-3;
  const double stride = std::strtod(r.out.c_str() + st + 16, nullptr);
  EXPECT_NEAR(stride, speed * 0.67 / 2 / 0.05, 1e-3) << r.out;
  // The crossing's own mean stride (head travel per wave period until the tail was across): the
  // figure a constant stride must have to time the crossing's end, below the flat floor's.
  const double mean = number_after(r.out, "the head's mean stride until then ");
  EXPECT_GT(mean, 0.03) << r.out;
  EXPECT_LT(mean, 0.111) << r.out;
  EXPECT_EQ(r.out.find("FAILED"), std::string::npos) << r.out;
}

TEST(TerrainPhysics, TheCalibratedCrossingBridgesA020mGapWhole) {
  // A 0.20 m gap (30 % of the body) with two links lifted as the head reaches across and the
  // stride calibrated on this crossing itself: the shipped 0.0898 m brings the body across, but
  // its holds release before the tail is over the far floor (the tail dips 11 cm); the summary's
  // "mean stride until then" of that run, 0.0555 m, times the holds to the body's pace.
  const Cli r = run_physics("{gap: {at: 0.05, width: 0.20}}", 110.0,
                            {"--set", "crossing.stride=0.0555", "--set", "crossing.lift_links=2"});
  EXPECT_EQ(r.code, kExitOk) << r.out << r.err;
  EXPECT_NE(r.out.find("terrain[0].gap (0.200 m wide at 0.05 m): crossed at"), std::string::npos)
      << r.out;
  // Held near the rims' height: no point sagged more than 5 cm (the trench is 12 cm deep).
  EXPECT_GT(number_after(r.out, "lowest body point over it "), -0.05) << r.out;
  EXPECT_LT(number_after(r.out, "peak measured load "), 1.2) << r.out;
  // The calibration holds: this run's own mean stride is within the tolerance the schedule
  // allows for (5 %) and a little more of the stride it was given.
  EXPECT_NEAR(number_after(r.out, "the head's mean stride until then "), 0.0555, 0.0555 * 0.08)
      << r.out;
  EXPECT_EQ(r.out.find("FAILED"), std::string::npos) << r.out;
}

TEST(TerrainPhysics, TheLoopsCrossingClimbsA30mmStepWhole) {
  // Each link inclined onto the step as it straddles the face (the links ahead level on the
  // step, those behind on the floor): the rounded link ends, as tall as the face, never meet it
  // square, which the plain wave's arches could not get over.
  const Cli r = run_physics("{step: {at: 0.05, height: 0.03}}", 72.0);
  EXPECT_EQ(r.code, kExitOk) << r.out << r.err;
  EXPECT_NE(r.out.find("terrain[0].step (0.030 m up at 0.05 m): crossed at"), std::string::npos)
      << r.out;
  EXPECT_GT(number_after(r.out, "lowest body point over it "), -0.005) << r.out;
  EXPECT_EQ(r.out.find("FAILED"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace snake3::app
