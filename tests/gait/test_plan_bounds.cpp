// Absurd numbers never pass the planner: a check that verified nothing (no sample, more than
// kMaxCheckSamples, a cancel) is a refusal (Violation::Kind::kUnchecked); the check ends
// promptly whatever K_n or the wave speed; a cancellation hook stops it within
// kCancelPollSamples samples, also during the remedies' bisection; plan() never contradicts
// its own samples; validate_ranges() names the key of every number outside a real snake's.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "gait_fixtures.hpp"
#include "snake3/gait/live_gait.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::gait {
namespace {

using testing::fum_gait;
using testing::fum_robot;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool unchecked(const std::optional<Violation>& v, Violation::Unchecked why) {
  return v && v->kind == Violation::Kind::kUnchecked && v->unchecked == why;
}

// K_n = 1e20 .. 1e300 used to give "0 samples checked" and a pass; 1e6 .. 1e15 spun for
// minutes. Each is now refused at once, before a sample (the bound is checked first).
TEST(PlanBounds, AbsurdKnIsRefusedAtOnceNeverPassed) {
  for (const double kn : {1e6, 1e7, 1e8, 1e10, 1e12, 1e15, 1e20, 1e30, 1e50, 1e300}) {
    GaitParams g = fum_gait();
    g.kn = kn;
    ASSERT_FALSE(validate(fum_robot(), g)) << kn;  // the library's domain allows it
    const auto t0 = Clock::now();
    const Check c = check(fum_robot(), g, ContactParams{}, Limits{});
    EXPECT_LT(seconds_since(t0), 2.0) << kn;
    ASSERT_TRUE(c.violation) << kn << ": passed with " << c.samples << " samples";
    EXPECT_TRUE(unchecked(c.violation, Violation::Unchecked::kTooManySamples)) << kn;
    EXPECT_GT(c.violation->value, static_cast<double>(kMaxCheckSamples)) << kn;
    EXPECT_LE(c.samples, kMaxCheckSamples) << kn;
    EXPECT_TRUE(c.violation->remedies.empty());
    EXPECT_TRUE(first_violation(fum_robot(), g, ContactParams{}, Limits{})) << kn;
  }
}

// A wave too fast to sample is refused at once; one so slow the body stands still is checked
// like any other (it passes on its samples, never on none).
TEST(PlanBounds, AbsurdWaveSpeedsEndPromptlyAndNeverPassUnchecked) {
  for (const double v : {1e9, -1e20, 1e300}) {
    GaitParams g = fum_gait();
    g.wave_speed_mps = v;
    const auto t0 = Clock::now();
    const Check c = check(fum_robot(), g, ContactParams{}, Limits{});
    EXPECT_LT(seconds_since(t0), 2.0) << v;
    EXPECT_TRUE(unchecked(c.violation, Violation::Unchecked::kTooManySamples)) << v;
  }
  for (const double v : {1e-300, 1e-12}) {
    GaitParams g = fum_gait();
    g.wave_speed_mps = v;
    const auto t0 = Clock::now();
    const Check c = check(fum_robot(), g, ContactParams{}, Limits{});
    EXPECT_LT(seconds_since(t0), 2.0) << v;
    EXPECT_LE(c.samples, kMaxCheckSamples);
    if (!c.violation) {
      EXPECT_GT(c.samples, 0U) << v;
    }
  }
}

// A gait whose span gives no sample at all: nothing verified, so refused (no pass on silence).
TEST(PlanBounds, ZeroSamplesIsNeverAPass) {
  GaitParams g = testing::table1_gait();
  g.duration_s = 1e-13;  // shorter than the check's smallest stretch
  ASSERT_FALSE(validate(testing::table1_robot(), g));
  const Check c = check(testing::table1_robot(), g, ContactParams{}, Limits{});
  EXPECT_EQ(c.samples, 0U);
  EXPECT_TRUE(unchecked(c.violation, Violation::Unchecked::kNoSamples));
}

TEST(PlanBounds, TheShippedGaitStillPassesWellWithinTheBound) {
  const Check c = check(fum_robot(), fum_gait(), ContactParams{}, Limits{});
  EXPECT_FALSE(c.violation);
  EXPECT_GT(c.samples, 0U);
  EXPECT_LT(c.samples, kMaxCheckSamples / 10);
  EXPECT_FALSE(c.cancelled);
}

// The hook is asked every kCancelPollSamples samples; true stops the check there, refused.
TEST(PlanBounds, ACancelStopsTheCheckWithinOnePoll) {
  int calls = 0;
  const Check c = check(fum_robot(), fum_gait(), ContactParams{}, Limits{}, RunSpan{}, [&] {
    ++calls;
    return true;
  });
  EXPECT_TRUE(c.cancelled);
  EXPECT_TRUE(unchecked(c.violation, Violation::Unchecked::kCancelled));
  EXPECT_EQ(c.samples, kCancelPollSamples);
  EXPECT_GE(calls, 1);
  // A hook that never says stop changes nothing.
  const Check free =
      check(fum_robot(), fum_gait(), ContactParams{}, Limits{}, RunSpan{}, [] { return false; });
  EXPECT_FALSE(free.violation);
  EXPECT_FALSE(free.cancelled);
}

// A refused gait spends most of its time in the remedies' bisection (dozens of checks): a
// cancel there stops it too, and the verdict is the cancel, not a partial advice.
TEST(PlanBounds, ACancelDuringTheRemediesStopsThem) {
  RobotParams heavy = RobotParams::uniform_rods(9, 0.670 / 9, 1.0);  // far beyond 1.5 N·m
  int polls = 0;
  int polls_uncancelled = 0;
  {
    const Check c = check(heavy, fum_gait(), ContactParams{}, Limits{}, RunSpan{}, [&] {
      ++polls_uncancelled;
      return false;
    });
    ASSERT_TRUE(c.violation);
    ASSERT_EQ(c.violation->kind, Violation::Kind::kJointTorque);
  }
  const auto t0 = Clock::now();
  const Check c = check(heavy, fum_gait(), ContactParams{}, Limits{}, RunSpan{},
                        [&] { return ++polls > polls_uncancelled / 2; });
  EXPECT_TRUE(c.cancelled);
  EXPECT_TRUE(unchecked(c.violation, Violation::Unchecked::kCancelled));
  EXPECT_LE(polls, polls_uncancelled / 2 + 2);  // stopped at the poll that said so
  EXPECT_LT(seconds_since(t0), 2.0);
}

// plan() gives check()'s verdict, and never "all respected" beside samples that break a limit.
TEST(PlanBounds, PlanOfAnAbsurdGaitIsRefused) {
  GaitParams g = fum_gait();
  g.kn = 1e20;
  const PlanResult r = plan(fum_robot(), g, ContactParams{}, Limits{}, 100);
  ASSERT_TRUE(r.violation);
  EXPECT_EQ(r.violation->kind, Violation::Kind::kUnchecked);
}

TEST(PlanBounds, PlanSamplesOfANanHorizonIsBoundedNotUndefined) {
  GaitParams g = fum_gait();
  g.duration_s = 0;
  g.kn = 1e-320;  // a subnormal: the wave period overflows to infinity
  // Saturated near half the size_t range (2^63 on a 64-bit host, 2^31 on the board), never
  // an undefined cast of infinity.
  EXPECT_GE(plan_samples(fum_robot(), g, 100), std::numeric_limits<std::size_t>::max() / 4);
}

// The blend check of a console change is bounded the same way.
TEST(PlanBounds, AnAbsurdBlendIsRefusedNotLoopedOver) {
  GaitParams g = fum_gait();
  g.duration_s = 0;
  LiveGait live(fum_robot(), g);
  LiveParams to = live.target();
  to.kn = 1e15;
  if (live.retarget(1.0, to, 2.0) != RetargetRefusal::kNone) return;  // refused already
  const auto t0 = Clock::now();
  const auto v = check_blend(live, Limits{});
  EXPECT_LT(seconds_since(t0), 2.0);
  ASSERT_TRUE(v);
}

// Every number outside a real snake's range is named by its configuration key.
TEST(Ranges, EachKeyOutsideItsRangeIsNamed) {
  struct Case {
    const char* key;
    void (*apply)(RobotParams&, GaitParams&);
  };
  const Case cases[] = {
      {"gait.kn", [](RobotParams&, GaitParams& g) { g.kn = 1e20; }},
      {"gait.kn", [](RobotParams&, GaitParams& g) { g.kn = 4.6; }},  // > 9 links / 2
      {"gait.kn", [](RobotParams&, GaitParams& g) { g.kn = 0.1; }},
      {"gait.alpha", [](RobotParams&, GaitParams& g) { g.alpha_rad = 2.0; }},
      {"gait.wave_speed", [](RobotParams&, GaitParams& g) { g.wave_speed_mps = 3.0; }},
      {"gait.wave_speed", [](RobotParams&, GaitParams& g) { g.wave_speed_mps = -1e-6; }},
      {"gait.ramp", [](RobotParams&, GaitParams& g) { g.ramp_s = 0.001; }},
      {"gait.ramp",
       [](RobotParams&, GaitParams& g) {
         g.ramp_s = 100;
         g.duration_s = 0;
       }},
      {"gait.duration", [](RobotParams&, GaitParams& g) { g.duration_s = 1e9; }},
      {"gait.body_length", [](RobotParams&, GaitParams& g) { g.body_length_m = 100; }},
      {"robot.link_length[1]",
       [](RobotParams& r, GaitParams&) { r = RobotParams::uniform_rods(9, 5.0, 0.15); }},
      {"robot.link_mass[1]",
       [](RobotParams& r, GaitParams&) { r = RobotParams::uniform_rods(9, 0.07, 1e6); }},
      {"robot.inertia[3]", [](RobotParams& r, GaitParams&) { r.inertia_kgm2[2] = 1.0; }},
      {"gait.accel",
       [](RobotParams&, GaitParams& g) {
         g.profile = Profile::kPaper;
         g.accel_mps2 = 50;
       }},
  };
  for (const Case& c : cases) {
    RobotParams r = fum_robot();
    GaitParams g = fum_gait();
    c.apply(r, g);
    const auto e = validate_ranges(r, g);
    ASSERT_TRUE(e) << c.key;
    EXPECT_EQ(e->rfind(std::string(c.key) + " must be in", 0), 0U) << *e;
  }
  EXPECT_FALSE(validate_ranges(fum_robot(), fum_gait()));
  EXPECT_FALSE(validate_ranges(testing::table1_robot(), testing::table1_gait()));
}

}  // namespace
}  // namespace snake3::gait
