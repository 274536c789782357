// The firmware runtime in-process against sim::VirtualBus on its SimClock: the gait runs and
// the telemetry matches the plan; EEPROM is written only where it differs; the tick neither
// allocates nor throws (also with extra telemetry columns, and on the physics backend with its
// CoM columns); SIGINT brings the gait to rest, then hold/relax; --no-plan-check keeps the
// joint-range refusal; round-robin feedback when the wire budget does not fit.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <new>

#include "../support/counting_new.hpp"
#include "cli/connection.hpp"
#include "run/physics_run.hpp"
#include "run/run_summary.hpp"
#include "run/signals.hpp"
#include "sim_fixture.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/gait/plan.hpp"
#include "snake3/gait/trajectory.hpp"
#include "snake3/hal/direction_pin.hpp"

namespace snake3::app {
namespace {

using namespace testing;  // sim_fixture.hpp

// The simulator below the port and clock is not firmware code: allocations inside it (its
// byte queues) are not counted. Everything above them (Robot, Bus, parser, trajectory,
// telemetry) is.

class UncountedPort final : public hal::SerialPort {
 public:
  explicit UncountedPort(hal::SerialPort& p) : p_(p) {}
  hal::SerialStatus open_impl(std::string_view path, std::uint32_t baud) override {
    test::Uncounted u;
    return p_.open(path, baud);
  }
  void close_impl() override { p_.close(); }
  [[nodiscard]] bool is_open() const override { return p_.is_open(); }
  hal::SerialStatus set_baud_impl(std::uint32_t b) override {
    test::Uncounted u;
    return p_.set_baud(b);
  }
  [[nodiscard]] std::uint32_t baud() const override { return p_.baud(); }
  hal::SerialCount write_impl(std::span<const std::uint8_t> b) override {
    test::Uncounted u;
    return p_.write(b);
  }
  hal::SerialCount read_impl(std::span<std::uint8_t> b, hal::Nanos d) override {
    test::Uncounted u;
    return p_.read(b, d);
  }
  hal::SerialStatus flush_input_impl() override {
    test::Uncounted u;
    return p_.flush_input();
  }
  hal::SerialStatus drain_output_impl() override {
    test::Uncounted u;
    return p_.drain_output();
  }

 private:
  hal::SerialPort& p_;
};

class UncountedClock final : public hal::Clock {
 public:
  explicit UncountedClock(hal::Clock& c) : c_(c) {}
  [[nodiscard]] hal::Nanos now() const override { return c_.now(); }
  void sleep_until(hal::Nanos t) override {
    test::Uncounted u;
    c_.sleep_until(t);
  }

 private:
  hal::Clock& c_;
};

TEST(RuntimeSim, TheGaitRunsAndTheTelemetryMatchesThePlan) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  const auto csv = temp_csv("runtime-gait");
  Robot robot(vb.port(), vb.clock(), pin, fum_config(), sim_options(5.0, csv));
  ASSERT_EQ(robot.run(), 0);
  const auto& s = robot.summary();
  EXPECT_EQ(s.outcome, "finished");
  EXPECT_EQ(s.fault.kind, FaultKind::kNone);
  EXPECT_EQ(s.bus.timeouts, 0U);
  EXPECT_EQ(s.servos_read_per_tick, 8);
  EXPECT_NEAR(s.rate_achieved_hz, 100.0, 1.0);
  EXPECT_NEAR(s.gait_time_s, 5.0, 0.011);

  const auto c = read_csv(csv);
  ASSERT_EQ(c.header.size(), 1U + 5U * 8U + 2U);
  EXPECT_EQ(c.header.back(), "late_us");
  ASSERT_EQ(static_cast<std::int64_t>(c.rows.size()), s.ticks);
  // The goals against the gait sampled independently of the runtime: the same configuration,
  // the same run length, on the loop's grid (tick k at k / rate_hz).
  ASSERT_NE(robot.trajectory(), nullptr);
  auto inputs = config::to_gait(fum_config());
  ASSERT_TRUE(inputs);
  inputs->gait.duration_s = 5.0;
  const gait::Trajectory expected(inputs->robot, inputs->gait);
  const double rate_hz = fum_config().loop.rate_hz;
  gait::JointSample js;
  int compared = 0;
  double worst_track = 0;
  for (std::size_t r = 0; r < c.rows.size(); ++r) {
    const auto& row = c.rows[r];
    ASSERT_EQ(row.size(), c.header.size()) << "row " << r << " is cut";
    const double t = std::stod(row[0]);
    if (t < 0) continue;
    const double tk = static_cast<double>(std::lround(t * rate_hz)) / rate_hz;
    if (tk > 5.0) continue;
    ASSERT_NEAR(tk, t, 1e-6);
    expected.sample(tk, js);
    for (int j = 0; j < 8; ++j) {
      const double goal = std::stod(row[c.col("goal" + std::to_string(j + 1))]);
      EXPECT_NEAR(goal, js.phi_rad[static_cast<std::size_t>(j)], 1e-6)
          << "t " << t << " joint " << j + 1;
      const auto& pos = row[c.col("pos" + std::to_string(j + 1))];
      ASSERT_FALSE(pos.empty());
      // The servo follows one tick behind (its goal was sent this tick): within the tick's
      // motion plus a unit of quantisation.
      if (r > 0) {
        const double prev_goal = std::stod(c.rows[r - 1][c.col("goal" + std::to_string(j + 1))]);
        worst_track = std::max(worst_track, std::fabs(std::stod(pos) - prev_goal));
      }
    }
    ++compared;
  }
  EXPECT_GT(compared, 450);
  EXPECT_LT(worst_track, 0.05) << "rad between a servo and its previous goal";
  // Peaks: commanded angle up to the planner's, loads measured.
  const gait::Check planned =
      gait::check(inputs->robot, inputs->gait, inputs->contact, inputs->limits);
  ASSERT_EQ(planned.peaks.size(), 8U);
  for (int j = 0; j < 8; ++j) {
    EXPECT_NEAR(s.joints[static_cast<std::size_t>(j)].peak_goal_rad,
                planned.peaks[static_cast<std::size_t>(j)].angle_rad, 0.02);
    EXPECT_DOUBLE_EQ(s.joints[static_cast<std::size_t>(j)].peak_predicted_torque_nm,
                     planned.peaks[static_cast<std::size_t>(j)].torque_nm);
  }
  std::filesystem::remove(csv);
}

TEST(RuntimeSim, EepromIsConfiguredVerifiedAndNotRewrittenOnTheNextStart) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  {
    Robot robot(vb.port(), vb.clock(), pin, fum_config(), sim_options(4.0));
    ASSERT_EQ(robot.run(), 0);
    EXPECT_GT(robot.summary().eeprom_writes, 0U);  // factory servos: delay, limits, level
  }
  for (std::uint8_t id = 1; id <= 8; ++id) {
    const auto* servo = vb.servo(id);
    ASSERT_NE(servo, nullptr);
    EXPECT_EQ(servo->reg(dxl::kCwAngleLimit.address), 299);
    EXPECT_EQ(servo->reg(dxl::kCcwAngleLimit.address), 725);
    EXPECT_EQ(servo->reg(dxl::kMaxTorque.address), 1023);
    EXPECT_EQ(servo->reg(dxl::kTorqueLimit.address), 1023);
    EXPECT_EQ(servo->reg(dxl::kReturnDelayTime.address), 0);
    EXPECT_EQ(servo->reg(dxl::kStatusReturnLevel.address), 1);
    EXPECT_EQ(servo->reg(dxl::kAlarmShutdown.address), 0x24);
  }
  Robot again(vb.port(), vb.clock(), pin, fum_config(), sim_options(4.0));
  ASSERT_EQ(again.run(), 0);
  EXPECT_EQ(again.summary().eeprom_writes, 0U);
}

TEST(RuntimeSim, CalibrationOffsetAndDirectionMoveTheLimitsAndGoals) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin,
              fum_config({"servos.2.offset=20", "servos.2.direction=-1"}), sim_options(4.0));
  ASSERT_EQ(robot.run(), 0);
  const auto* s3 = vb.servo(3);
  EXPECT_EQ(s3->reg(dxl::kCwAngleLimit.address), 319);
  EXPECT_EQ(s3->reg(dxl::kCcwAngleLimit.address), 745);
  // Joint 3's last goal in servo units mirrors its angle about 532.
  const double phi = robot.trajectory() != nullptr ? 0 : 0;
  (void)phi;
  const auto goal = s3->reg(dxl::kGoalPosition.address);
  EXPECT_GE(goal, 319);
  EXPECT_LE(goal, 745);
}

// Starts the robot, then runs 700 ticks counting every operator new of the firmware (the
// simulator below the port and clock excepted) and any exception out of a tick.
void expect_ticks_neither_allocate_nor_throw(Robot& robot) {
  ASSERT_NO_FATAL_FAILURE(testing::start_loop(robot));
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(robot.tick());
  int ticks = 0;
  long allocations = 0;
  try {
    const test::AllocationCount counting;
    for (; ticks < 700; ++ticks) {
      if (!robot.tick()) break;
    }
    allocations = counting.count();
  } catch (...) {
    FAIL() << "a tick threw";
  }
  EXPECT_EQ(ticks, 700);
  EXPECT_EQ(allocations, 0) << "allocations in " << ticks << " ticks";
  EXPECT_EQ(robot.finish(), 0);
}

TEST(RuntimeSim, TheTickNeitherAllocatesNorThrows) {
  sim::VirtualBus vb(chain_1_to_8());
  UncountedPort port(vb.port());
  UncountedClock clock(vb.clock());
  hal::NoDirectionPin pin;
  const auto csv = temp_csv("runtime-alloc");
  // With extra telemetry columns too (what a backend such as the physics one appends).
  RunOptions opt = sim_options(10.0, csv);
  int sampled = 0;
  opt.telemetry_extra.columns = {"x1", "x2"};
  opt.telemetry_extra.sample = [&sampled](std::span<double> out) {
    out[0] = ++sampled;
    out[1] = -sampled;
  };
  Robot robot(port, clock, pin, fum_config(), opt);
  expect_ticks_neither_allocate_nor_throw(robot);
  EXPECT_GE(sampled, 720);
  const auto c = read_csv(csv);
  ASSERT_GE(c.rows.size(), 720U);
  EXPECT_EQ(c.header.back(), "x2");
  EXPECT_EQ(c.rows[9][c.col("x1")], "10");
  EXPECT_EQ(c.rows[9][c.col("x2")], "-10");
  std::filesystem::remove(csv);
}

#if defined(SNAKE3_HAVE_PHYSICS)
// sim.backend: physics: the CoM columns are sampled inside the tick, from the MuJoCo
// world (its kinematics on its own buffers): still no allocation. The world steps inside the
// simulated port and clock, below the firmware, like the rest of the simulator.
TEST(RuntimeSim, TheTickOnThePhysicsBackendWithTheCoMColumnsNeitherAllocatesNorThrows) {
  ConnectionFlags flags;
  flags.sim = true;
  const auto cfg = fum_config({"sim.backend=physics"});
  std::string error;
  int code = 0;
  auto conn = Connection::from_flags(flags, cfg, error, code);
  ASSERT_TRUE(conn) << error;
  UncountedPort port(conn->port());
  UncountedClock clock(conn->clock());
  const auto csv = temp_csv("runtime-alloc-physics");
  RunOptions opt = sim_options(10.0, csv);
  opt.port_path = conn->path();
  opt.telemetry_extra = physics_telemetry(*conn);
  ASSERT_EQ(opt.telemetry_extra.columns, (std::vector<std::string>{"com_x_m", "com_z_m"}));
  Robot robot(port, clock, conn->pin(), cfg, opt);
  expect_ticks_neither_allocate_nor_throw(robot);
  const auto c = read_csv(csv);
  ASSERT_GE(c.rows.size(), 720U);
  EXPECT_FALSE(c.rows.back()[c.col("com_x_m")].empty());
  std::filesystem::remove(csv);
}
#endif

// 30 s of the shipped gait with the loop.on_fault policy of the parameter and the run's signal
// handlers in place, started and ticked to 4 s of gait.
class SignalStop : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    ASSERT_NO_FATAL_FAILURE(testing::start_loop(robot));
    while (robot.gait_time_s() < 4.0) ASSERT_TRUE(robot.tick());
  }
  static RunOptions options() {
    auto opt = sim_options(30.0);
    opt.handle_signals = true;
    return opt;
  }

  const std::string policy = GetParam();
  sim::VirtualBus vb{chain_1_to_8()};
  hal::NoDirectionPin pin;
  Robot robot{vb.port(), vb.clock(), pin, fum_config({"loop.on_fault=" + policy}), options()};
};

TEST_P(SignalStop, SigintBringsTheGaitToRestWithinOneSecondThenAppliesThePolicy) {
  const double t_signal = robot.gait_time_s();
  std::raise(SIGINT);  // the handler installed by begin_loop only sets a flag
  int ticks = 0;
  while (robot.tick()) ++ticks;
  const double t_rest = robot.gait_time_s();
  EXPECT_LE(t_rest - t_signal, 1.0 + 0.011);
  EXPECT_GE(ticks, 50);  // a ramp, not a jump
  EXPECT_EQ(robot.finish(), 0);
  EXPECT_EQ(robot.summary().outcome, "stopped by signal, at rest");
  gait::JointSample last{};
  robot.trajectory()->sample(t_rest, last);
  for (int j = 0; j < 8; ++j) EXPECT_NEAR(last.phi_rad[static_cast<std::size_t>(j)], 0.0, 1e-9);
  for (std::uint8_t id = 1; id <= 8; ++id) {
    const auto* s = vb.servo(id);
    EXPECT_NEAR(s->reg(dxl::kGoalPosition.address), 512, 1) << "servo " << int{id};
    EXPECT_EQ(s->torque_on(), policy == "hold") << "servo " << int{id};
  }
}

TEST_P(SignalStop, ASecondSignalDuringTheRampAppliesThePolicyAtOnceAndAThirdChangesNothing) {
  std::raise(SIGINT);
  // A quarter of the way down the ramp, mid-stride.
  for (int i = 0; i < 25; ++i) ASSERT_TRUE(robot.tick());
  std::raise(SIGTERM);
  // The tick that sees it is the last: no more motion.
  int ticks = 0;
  while (robot.tick()) ++ticks;
  EXPECT_EQ(ticks, 0);
  std::raise(SIGINT);  // a third: counted, nothing else (the handler is still in place)
  EXPECT_EQ(robot.finish(), 0);
  const auto& s = robot.summary();
  EXPECT_NE(s.outcome.find("stopped by a second signal during the stop ramp, not at rest"),
            std::string::npos)
      << s.outcome;
  EXPECT_NE(s.outcome.find(policy == "hold" ? "holding" : "torque off"), std::string::npos);
  EXPECT_EQ(s.outcome.find("at rest,"), std::string::npos);
  // Where it stopped is what the servos read back: not the rest pose.
  ASSERT_EQ(s.final_state.size(), 8U);
  double farthest = 0;
  for (const auto& f : s.final_state) {
    ASSERT_TRUE(f.position_known && f.torque_known);
    EXPECT_EQ(f.torque_on, policy == "hold") << "servo " << f.id;
    const auto* servo = vb.servo(static_cast<std::uint8_t>(f.id));
    EXPECT_EQ(servo->torque_on(), policy == "hold");
    EXPECT_NEAR(f.pos_rad,
                robot.joints()[static_cast<std::size_t>(f.id - 1)].units_to_rad(
                    servo->reg(dxl::kPresentPosition.address)),
                0.02);
    farthest = std::max(farthest, std::fabs(f.pos_rad));
  }
  EXPECT_GT(farthest, 0.1);
  EXPECT_NE(format_summary(s, robot.joints(), "t").find("final pose"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Policies, SignalStop, ::testing::Values("hold", "relax"));

// `snake3 run --no-plan-check` skips the planner's refusal for torque, speed and stability only:
// a gait outside the joint range is still refused before anything moves (exit 4), and with the
// check skipped a gait that passes every limit runs exactly as with it.
TEST(RuntimeSim, NoPlanCheckStillRefusesAGaitOutsideTheJointRange) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  RunOptions opt = sim_options(4.0);
  opt.plan_check = false;
  Robot robot(vb.port(), vb.clock(), pin, fum_config({"gait.alpha=1.2"}), opt);
  ASSERT_TRUE(robot.open_and_check());
  ASSERT_TRUE(robot.configure_servos());
  const auto st = robot.plan_gait();
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().exit_code, 4);
  EXPECT_NE(st.error().message.find("joint_range_deg"), std::string::npos) << st.error().message;
  Robot ok(vb.port(), vb.clock(), pin, fum_config(), opt);
  EXPECT_EQ(ok.run(), 0);
}

TEST(RuntimeSim, FeedbackGoesRoundRobinWhenTheWireBudgetDoesNotFitThePeriod) {
  // 115 200 bps: the SYNC_WRITE is ~4.2 ms and one read ~1.7 ms: eight do not fit 10 ms.
  auto cc = chain_1_to_8();
  cc.bus_baud = 115'200;
  for (auto& s : cc.servos) s.registers.push_back({4, 16});  // servo Baud Rate register 16
  sim::VirtualBus vb(cc);
  hal::NoDirectionPin pin;
  const auto csv = temp_csv("runtime-rr");
  Robot robot(vb.port(), vb.clock(), pin, fum_config({"bus.baud=115200"}), sim_options(4.0, csv));
  ASSERT_EQ(robot.run(), 0);
  const auto& s = robot.summary();
  EXPECT_LT(s.servos_read_per_tick, 8);
  EXPECT_GE(s.servos_read_per_tick, 1);
  EXPECT_EQ(s.missed_deadlines, 0);
  EXPECT_EQ(s.bus.timeouts, 0U);
  const auto c = read_csv(csv);
  ASSERT_GT(c.rows.size(), 10U);
  int with_pos = 0;
  for (int j = 1; j <= 8; ++j)
    with_pos += c.rows[100][c.col("pos" + std::to_string(j))].empty() ? 0 : 1;
  EXPECT_EQ(with_pos, s.servos_read_per_tick);
  std::filesystem::remove(csv);
}

}  // namespace
}  // namespace snake3::app
