// The planning stage of `snake3 run`: the run's options and the gait are decided before the
// first byte on the bus (a bad rate, duration or ramp is exit 2, a gait beyond the limits exit 4,
// with the port never opened and no EEPROM written), and the check is bounded by the gait, so a
// run of 10^6 s plans like one of 20 s.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>

#include "cli/exit_codes.hpp"
#include "run/signals.hpp"
#include "sim_fixture.hpp"
#include "snake3/gait/plan.hpp"
#include "snake3/hal/direction_pin.hpp"

namespace snake3::app {
namespace {

using namespace testing;

TEST(ValidateRun, RateDurationAndRamp) {
  const RunOptions ok = sim_options(20);
  for (const char* rate : {"1", "100", "1000"}) {
    EXPECT_FALSE(validate_run(fum_config({std::string("loop.rate_hz=") + rate}), ok)) << rate;
  }
  for (const char* rate : {"0.01", "0.5", "999.9e9"}) {
    const std::vector<std::string> sets{std::string("loop.rate_hz=") + rate};
    const auto cfg =
        config::load_config(std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml", sets);
    if (!cfg) continue;  // the configuration itself refuses it (exit 2 as well)
    const auto e = validate_run(*cfg, ok);
    ASSERT_TRUE(e) << rate;
    EXPECT_NE(e->find("outside 1..1000 Hz"), std::string::npos) << *e;
  }
  const auto cfg = fum_config();
  for (double d : {0.0, -5.0, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    RunOptions o = ok;
    o.duration_s = d;
    const auto e = validate_run(cfg, o);
    ASSERT_TRUE(e) << d;
    EXPECT_NE(e->find("--duration"), std::string::npos) << *e;
  }
  RunOptions configured = ok;
  configured.duration_s = kConfiguredDuration;
  EXPECT_FALSE(validate_run(cfg, configured));
  RunOptions short_run = ok;
  short_run.duration_s = 3.0;  // the 2 s ramps need 4 s
  const auto e = validate_run(cfg, short_run);
  ASSERT_TRUE(e);
  EXPECT_NE(e->find("gait.ramp (2 s) is longer than half of the run (--duration 3 s)"),
            std::string::npos)
      << *e;
  short_run.duration_s = 4.0;
  EXPECT_FALSE(validate_run(cfg, short_run));
}

// Each refusal ends the run before the port is opened: not a byte sent, no EEPROM written.
TEST(RunPlan, RefusalsComeBeforeTheBus) {
  struct Case {
    std::vector<std::string> sets;
    double duration_s;
    int exit_code;
  };
  const Case cases[] = {
      {{"loop.rate_hz=0.01", "robot.link_mass=1.0"}, 20, kExitUsage},  // 1 sample at 0.01 Hz
      {{"robot.link_mass=1.0"}, 20, kExitRefused},                     // 6.7 N·m at any rate
      {{"loop.rate_hz=1", "robot.link_mass=1.0"}, 20, kExitRefused},
      {{}, 3, kExitUsage},  // ramps longer than half the run
  };
  for (const Case& c : cases) {
    sim::VirtualBus vb(chain_1_to_8());
    hal::NoDirectionPin pin;
    Robot robot(vb.port(), vb.clock(), pin, fum_config(c.sets), sim_options(c.duration_s));
    EXPECT_EQ(robot.run(), c.exit_code) << c.sets.size() << " " << c.duration_s;
    EXPECT_FALSE(vb.port().is_open());
    EXPECT_EQ(vb.virtual_port().tx_busy_until(), hal::Nanos{0}) << "a byte went on the bus";
    EXPECT_EQ(robot.summary().eeprom_writes, 0U);
  }
}

// The plan of a long run does the same bounded work as a short one and keeps no samples: the
// loop samples the trajectory each tick, up to the run's end. The work is counted in samples (a
// wall-clock bound fails on a loaded host or under an emulator, where it proves nothing).
TEST(RunPlan, LongRunsPlanInBoundedWork) {
  // Two ramps of kSamplesPerRamp and at most kMaxSettlePeriods + 1 wave periods at the check
  // rate (the FUM gait's period is 1 s; 200 Hz is the finest it needs).
  const std::int64_t bound =
      2 * gait::kSamplesPerRamp + 2 * 200 * 2 + (gait::kMaxSettlePeriods + 1) * 200 * 2;
  std::int64_t first = 0;
  for (double d : {20.0, 3600.0, 1e6}) {
    sim::VirtualBus vb(chain_1_to_8());
    hal::NoDirectionPin pin;
    Robot robot(vb.port(), vb.clock(), pin, fum_config(), sim_options(d));
    ASSERT_TRUE(robot.plan_gait()) << d;
    const std::int64_t samples = robot.summary().plan_samples_checked;
    EXPECT_GT(samples, 1000) << d;
    EXPECT_LT(samples, bound) << d;  // a few thousand samples, whatever the run's length
    if (first == 0) {
      first = samples;
    } else {
      EXPECT_LT(samples, 2 * first) << d << ": a longer run checks no more than a short one";
    }
    ASSERT_NE(robot.trajectory(), nullptr);
    EXPECT_EQ(robot.trajectory()->end_time_s(), d);
    EXPECT_GT(robot.summary().joints[3].peak_predicted_torque_nm, 0.5);
  }
}

// A stop signal while the planner checks a long gait ends the start-up within one poll of the
// planner's cancellation hook (exit 0, torque never enabled, the port never opened), not when
// the check is done. The gait: a 600 s paper profile, checked sample by sample (120 001
// samples, seconds of work).
TEST(RunPlan, AStopSignalDuringPlanningEndsItPromptly) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  RunOptions opt = sim_options(kConfiguredDuration);
  opt.handle_signals = true;
  Robot robot(vb.port(), vb.clock(), pin,
              fum_config({"gait.profile=paper", "gait.duration=600", "gait.accel=0.001"}), opt);
  const auto t0 = std::chrono::steady_clock::now();
  std::thread stopper([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    request_stop();  // as the SIGINT handler does
  });
  const int rc = robot.run();
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stopper.join();
  clear_stop_requests();  // the counter outlives the handlers: leave none for the next test
  EXPECT_EQ(rc, kExitOk);
  EXPECT_LT(took, 1.0) << "planning was not cut short";
  EXPECT_NE(robot.summary().outcome.find("during start-up, torque never enabled"),
            std::string::npos)
      << robot.summary().outcome;
  EXPECT_EQ(robot.summary().plan_samples_checked, 0) << "the check ran to its end";
  EXPECT_FALSE(vb.port().is_open());
  EXPECT_EQ(vb.virtual_port().tx_busy_until(), hal::Nanos{0}) << "a byte went on the bus";
}

}  // namespace
}  // namespace snake3::app
