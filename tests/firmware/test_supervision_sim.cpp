// Servo supervision in the loop, in-process on the virtual bus: a servo that goes limp (torque
// turned off by another master), one that resets (a brown-out: RAM back at its power-on values,
// torque off) and one that is driven but cannot move (Torque Limit 0: only the tracking error
// shows it) each stop the run with exit 3, naming the servo, within the time the contract
// gives; the summary's final state is what the servos read back after the policy.
#include <gtest/gtest.h>

#include <functional>

#include "sim_fixture.hpp"
#include "snake3/dxl/control_table.hpp"

namespace snake3::app {
namespace {

using testing::chain_1_to_8;
using testing::fum_config;
using testing::sim_options;

struct Stopped {
  int rc = 0;
  double t_inject = 0;
  RunSummary summary;
};

// Runs the gait to 3 s, injects, ticks until the loop ends and finishes.
Stopped run_and_inject(const std::function<void(sim::VirtualBus&)>& inject,
                       std::vector<std::string> overrides = {}) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin, fum_config(std::move(overrides)), sim_options(20.0));
  Stopped s;
  if (!robot.open_and_check() || !robot.configure_servos() || !robot.plan_gait() ||
      !robot.activate() || !robot.begin_loop()) {
    ADD_FAILURE() << "start-up failed";
    return s;
  }
  while (robot.gait_time_s() < 3.0) {
    if (!robot.tick()) {
      ADD_FAILURE() << "stopped before the injection: " << robot.summary().outcome;
      return s;
    }
  }
  s.t_inject = robot.gait_time_s();
  inject(vb);
  int ticks = 0;
  while (robot.tick()) {
    if (++ticks > 2000) {
      ADD_FAILURE() << "no fault within 20 s of the injection";
      break;
    }
  }
  s.rc = robot.finish();
  s.summary = robot.summary();
  return s;
}

void expect_torque_fault_on(const Stopped& s, int id) {
  EXPECT_EQ(s.rc, 3);
  EXPECT_EQ(s.summary.fault.kind, FaultKind::kTorqueOff) << s.summary.fault_text;
  EXPECT_EQ(s.summary.fault.id, id) << s.summary.fault_text;
  EXPECT_LE(s.summary.fault.t_s - s.t_inject, 0.5) << s.summary.fault_text;
  EXPECT_NE(s.summary.fault_text.find("servo " + std::to_string(id) + " "), std::string::npos)
      << s.summary.fault_text;
  EXPECT_NE(s.summary.fault_text.find("Torque Enable reads 0"), std::string::npos);
  // hold: the faulted servo is (and reads back) torque off, the healthy ones hold, torque on.
  ASSERT_EQ(s.summary.final_state.size(), 8U);
  for (const auto& f : s.summary.final_state) {
    EXPECT_TRUE(f.torque_known && f.position_known) << "servo " << f.id;
    EXPECT_EQ(f.torque_on, f.id != id) << "servo " << f.id;
  }
}

TEST(Supervision, ALimpServoMidGaitIsExit3Within05sNamingIt) {
  const auto s = run_and_inject(
      [](sim::VirtualBus& vb) { ASSERT_TRUE(vb.servo(3)->poke(dxl::kTorqueEnable.address, 0)); });
  expect_torque_fault_on(s, 3);
}

TEST(Supervision, AServoThatResetsMidGaitIsExit3Within05sNamingIt) {
  const auto s = run_and_inject([](sim::VirtualBus& vb) { vb.servo(6)->power_cycle(); });
  expect_torque_fault_on(s, 6);
}

TEST(Supervision, TheLastServoOfTheChainIsCheckedAsOftenAsTheFirst) {
  // Round-robin from servo 1: the last one is the slowest to be reached.
  const auto s = run_and_inject(
      [](sim::VirtualBus& vb) { ASSERT_TRUE(vb.servo(8)->poke(dxl::kTorqueEnable.address, 0)); });
  expect_torque_fault_on(s, 8);
}

TEST(Supervision, AServoThatCannotMoveIsATrackingFaultNamingItTheErrorAndTheTime) {
  // Torque on but Torque Limit 0: the servo answers, its torque reads on, it does not move.
  const auto s = run_and_inject(
      [](sim::VirtualBus& vb) { ASSERT_TRUE(vb.servo(4)->poke(dxl::kTorqueLimit.address, 0)); });
  EXPECT_EQ(s.rc, 3);
  EXPECT_EQ(s.summary.fault.kind, FaultKind::kTracking) << s.summary.fault_text;
  EXPECT_EQ(s.summary.fault.id, 4) << s.summary.fault_text;
  EXPECT_GT(s.summary.fault.value, 15.0 * std::numbers::pi / 180.0);
  // The gait's wave takes the goal away from the frozen joint within a period of the wave.
  EXPECT_LE(s.summary.fault.t_s - s.t_inject, 2.5) << s.summary.fault_text;
  EXPECT_NE(s.summary.fault_text.find("servo 4 (joint 4): tracking error: "), std::string::npos)
      << s.summary.fault_text;
  EXPECT_NE(s.summary.fault_text.find("deg off the commanded position"), std::string::npos);
  EXPECT_NE(s.summary.fault_text.find("at t = "), std::string::npos);
}

TEST(Supervision, ALargerBoundRidesThroughWhatTheDefaultCatches) {
  // The same frozen servo with the bound at 300 deg: no tracking fault (the run goes on to its
  // end, where the hold policy leaves it).
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin, fum_config({"loop.max_tracking_error_deg=300"}),
              sim_options(5.0));
  ASSERT_NO_FATAL_FAILURE(testing::start_loop(robot));
  while (robot.gait_time_s() < 1.0) ASSERT_TRUE(robot.tick());
  ASSERT_TRUE(vb.servo(4)->poke(dxl::kTorqueLimit.address, 0));
  while (robot.tick()) {
  }
  EXPECT_EQ(robot.finish(), 0) << robot.summary().fault_text;
  // ... and the summary shows how far it was off.
  EXPECT_GT(robot.summary().joints[3].peak_tracking_error_rad, 15.0 * std::numbers::pi / 180.0);
}

TEST(Supervision, AHealthyRunStaysOnTrackAndReadsBackEveryServoHolding) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin, fum_config(), sim_options(4.0));
  EXPECT_EQ(robot.run(), 0) << robot.summary().fault_text;
  const auto& s = robot.summary();
  for (const auto& j : s.joints) {
    EXPECT_LT(j.peak_tracking_error_rad, 5.0 * std::numbers::pi / 180.0);
  }
  ASSERT_EQ(s.final_state.size(), 8U);
  for (const auto& f : s.final_state) {
    EXPECT_TRUE(f.torque_known && f.torque_on) << "servo " << f.id;
    ASSERT_TRUE(f.position_known);
    // At rest at the end of the gait: the read-back pose is the servo's own.
    const auto* servo = vb.servo(static_cast<std::uint8_t>(f.id));
    EXPECT_NEAR(f.pos_rad,
                robot.joints()[static_cast<std::size_t>(f.id - 1)].units_to_rad(
                    servo->reg(dxl::kPresentPosition.address)),
                1e-9);
  }
}

TEST(Supervision, RelaxReadsBackEveryServoOff) {
  const auto s = run_and_inject(
      [](sim::VirtualBus& vb) { ASSERT_TRUE(vb.servo(2)->poke(dxl::kTorqueEnable.address, 0)); },
      {"loop.on_fault=relax"});
  EXPECT_EQ(s.rc, 3);
  ASSERT_EQ(s.summary.final_state.size(), 8U);
  for (const auto& f : s.summary.final_state) {
    EXPECT_TRUE(f.torque_known && !f.torque_on) << "servo " << f.id;
  }
}

}  // namespace
}  // namespace snake3::app
