// What reaches the run from outside the loop, in-process against sim::VirtualBus: every stop
// signal (SIGHUP, SIGTERM, SIGQUIT, SIGALRM, SIGXCPU, SIGPWR) in every phase (start-up, the
// approach, the gait, the stop ramp) ends the run as SIGTERM does (the policy, the summary,
// exit 0); the ignored signals change nothing; a telemetry reader that goes away (EPIPE) is a
// telemetry write failure (exit 3), not a kill; a stall of the loop's clock is a fault and no
// goal after it jumps; the driver's rate guard stops a gait faster than the joint speed limit.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <string>
#include <vector>

#include "run/fault_monitor.hpp"
#include "run/runtime.hpp"
#include "run/signals.hpp"
#include "sim_fixture.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/hal/direction_pin.hpp"

namespace snake3::app {
namespace {

using testing::chain_1_to_8;
using testing::fum_config;
using testing::sim_options;

// The virtual bus's clock, raising `sig` on the first call once armed: a signal that lands
// inside whatever the run is doing then (here: the start-up's first exchange on the bus).
class RaisingClock final : public hal::Clock {
 public:
  explicit RaisingClock(hal::Clock& inner) : inner_(inner) {}
  [[nodiscard]] hal::Nanos now() const override {
    fire();
    return inner_.now();
  }
  void sleep_until(hal::Nanos t) override {
    fire();
    inner_.sleep_until(t);
  }
  void arm(int sig) { sig_ = sig; }

 private:
  void fire() const {
    if (sig_ == 0) return;
    const int s = sig_;
    sig_ = 0;
    std::raise(s);
  }
  hal::Clock& inner_;
  mutable int sig_ = 0;
};

// Servos start at 600 (not the straight pose): the approach takes about 0.9 s at 30 deg/s.
sim::ChainConfig chain_off_pose() {
  auto cc = chain_1_to_8();
  for (auto& s : cc.servos) s.registers.push_back({dxl::kPresentPosition.address, 600});
  return cc;
}

enum class Phase { kStartUp, kApproach, kGait, kRamp };

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::kStartUp:
      return "StartUp";
    case Phase::kApproach:
      return "Approach";
    case Phase::kGait:
      return "Gait";
    case Phase::kRamp:
      return "StopRamp";
  }
  return "?";
}

struct Case {
  int sig;
  Phase phase;
};

class StopSignal : public ::testing::TestWithParam<Case> {};

TEST_P(StopSignal, EndsTheRunAsSigtermDoesWithThePolicyAndTheSummary) {
  const int sig = GetParam().sig;
  const Phase phase = GetParam().phase;
  sim::VirtualBus vb(chain_off_pose());
  hal::NoDirectionPin pin;
  RaisingClock clock(vb.clock());
  auto opt = sim_options(4.0);
  opt.handle_signals = true;
  struct State {
    int ticks = 0;
    int first_sent_at = -1;
    bool sent = false;
  } st;
  opt.on_tick = [&st, sig, phase](double t_s) {
    ++st.ticks;
    if (st.sent) {
      // The stop ramp: the signal under test 25 ticks after a SIGTERM began it.
      if (phase == Phase::kRamp && st.first_sent_at >= 0 && st.ticks == st.first_sent_at + 25) {
        std::raise(sig);
        st.first_sent_at = -1;
      }
      return;
    }
    if ((phase == Phase::kApproach && t_s < 0 && st.ticks == 10) ||
        (phase == Phase::kGait && t_s >= 1.0)) {
      std::raise(sig);
      st.sent = true;
    } else if (phase == Phase::kRamp && t_s >= 1.0) {
      std::raise(SIGTERM);
      st.sent = true;
      st.first_sent_at = st.ticks;
    }
  };
  Robot robot(vb.port(), clock, pin, fum_config(), opt);
  if (phase == Phase::kStartUp) clock.arm(sig);
  const int rc = robot.run();
  const auto& s = robot.summary();
  EXPECT_EQ(rc, 0) << s.outcome << s.fault_text;
  EXPECT_EQ(s.stop_signal, sig) << signal_name(s.stop_signal);
  switch (phase) {
    case Phase::kStartUp:
      EXPECT_EQ(s.outcome, "stopped by signal during start-up, torque never enabled");
      EXPECT_EQ(s.ticks, 0);
      for (std::uint8_t id = 1; id <= 8; ++id) EXPECT_FALSE(vb.servo(id)->torque_on());
      break;
    case Phase::kApproach:
      EXPECT_EQ(s.outcome, "stopped by signal during the approach, holding where it was");
      break;
    case Phase::kGait:
      EXPECT_EQ(s.outcome, "stopped by signal, at rest");
      for (std::uint8_t id = 1; id <= 8; ++id) {
        EXPECT_NEAR(vb.servo(id)->reg(dxl::kGoalPosition.address), 512, 1) << int{id};
      }
      break;
    case Phase::kRamp:
      EXPECT_NE(s.outcome.find("stopped by a second signal during the stop ramp"),
                std::string::npos)
          << s.outcome;
      break;
  }
  if (phase != Phase::kStartUp) {
    // The shipped policy is hold: torque on, read back from every servo, summary written.
    ASSERT_EQ(s.final_state.size(), 8U);
    for (const auto& f : s.final_state) {
      EXPECT_TRUE(f.torque_known && f.torque_on) << "servo " << f.id;
    }
    const std::string text = format_summary(s, robot.joints(), "t");
    EXPECT_NE(text.find(std::string("stop signal     ") + signal_name(sig)), std::string::npos)
        << text;
  }
}

std::vector<Case> all_cases() {
  std::vector<Case> v;
  for (int sig : {SIGHUP, SIGTERM, SIGQUIT, SIGALRM, SIGXCPU, SIGPWR}) {
    for (Phase p : {Phase::kStartUp, Phase::kApproach, Phase::kGait, Phase::kRamp}) {
      v.push_back({sig, p});
    }
  }
  return v;
}

INSTANTIATE_TEST_SUITE_P(EveryPhase, StopSignal, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(signal_name(i.param.sig)).substr(3) + "In" +
                                  phase_name(i.param.phase);
                         });

// Signals without a meaning for a run are ignored while it runs: the gait goes on to its end.
TEST(IgnoredSignals, MidGaitChangeNothingAndTheRunFinishes) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  auto opt = sim_options(4.5);
  opt.handle_signals = true;
  bool sent = false;
  opt.on_tick = [&sent](double t_s) {
    if (sent || t_s < 0.5) return;
    sent = true;
    for (int sig : {SIGPIPE, SIGXFSZ, SIGUSR1, SIGUSR2, SIGVTALRM, SIGPROF, SIGIO, SIGSTKFLT}) {
      std::raise(sig);
    }
    for (int sig = SIGRTMIN; sig <= SIGRTMAX; ++sig) std::raise(sig);
  };
  Robot robot(vb.port(), vb.clock(), pin, fum_config(), opt);
  EXPECT_EQ(robot.run(), 0);
  EXPECT_TRUE(sent);
  EXPECT_EQ(robot.summary().outcome, "finished");
  EXPECT_EQ(robot.summary().stop_signal, 0);
}

// The dispositions found are back once the scope (a run) is over.
TEST(IgnoredSignals, TheDispositionsFoundAreRestoredAfterTheRun) {
  struct sigaction hup_before {};
  struct sigaction pipe_before {};
  ASSERT_EQ(sigaction(SIGHUP, nullptr, &hup_before), 0);
  ASSERT_EQ(sigaction(SIGPIPE, nullptr, &pipe_before), 0);
  {
    StopSignalScope scope;
    ASSERT_TRUE(scope.installed());
    struct sigaction during {};
    ASSERT_EQ(sigaction(SIGHUP, nullptr, &during), 0);
    EXPECT_NE(during.sa_handler, SIG_DFL);
    EXPECT_NE(during.sa_handler, SIG_IGN);
    ASSERT_EQ(sigaction(SIGPIPE, nullptr, &during), 0);
    EXPECT_EQ(during.sa_handler, SIG_IGN);
  }
  struct sigaction after {};
  ASSERT_EQ(sigaction(SIGHUP, nullptr, &after), 0);
  EXPECT_EQ(after.sa_handler, hup_before.sa_handler);
  ASSERT_EQ(sigaction(SIGPIPE, nullptr, &after), 0);
  EXPECT_EQ(after.sa_handler, pipe_before.sa_handler);
}

// `--telemetry -` into a pipe whose reader goes away mid-gait (`| head -c N`): SIGPIPE is
// ignored, the failed write (EPIPE) is a telemetry write failure, the policy, exit 3.
TEST(BrokenPipe, ATelemetryReaderThatGoesAwayIsATelemetryFaultNotAKill) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  std::fflush(stdout);
  const int saved = ::dup(STDOUT_FILENO);
  ASSERT_GE(saved, 0);
  ASSERT_EQ(::dup2(fds[1], STDOUT_FILENO), STDOUT_FILENO);
  ::close(fds[1]);
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  auto opt = sim_options(4.5, "-");
  opt.handle_signals = true;
  int reader = fds[0];
  // The rows of the first second fit the pipe and the writer's chunks; then the reader goes.
  opt.on_tick = [&reader](double t_s) {
    if (reader >= 0 && t_s >= 0.5) {
      ::close(reader);
      reader = -1;
    }
  };
  int rc = -1;
  RunSummary s;
  {
    Robot robot(vb.port(), vb.clock(), pin, fum_config(), opt);
    rc = robot.run();
    s = robot.summary();
  }
  ::dup2(saved, STDOUT_FILENO);
  ::close(saved);
  if (reader >= 0) ::close(reader);
  EXPECT_EQ(rc, 3) << s.outcome;
  EXPECT_EQ(s.fault.kind, FaultKind::kTelemetry) << s.fault_text;
  EXPECT_NE(s.fault_text.find("writing standard output (--telemetry -) failed: Broken pipe"),
            std::string::npos)
      << s.fault_text;
  EXPECT_LT(s.gait_time_s, 2.0);  // stopped at the failure, not at the end
  ASSERT_EQ(s.final_state.size(), 8U);
  for (const auto& f : s.final_state) EXPECT_TRUE(f.torque_known && f.torque_on);  // hold
}

// A 2 s stall of the loop's clock mid-gait (the process stopped, the host swapping): a fault
// naming the gap, and no goal sent after it.
TEST(Stall, AGapLongerThanMaxStallIsAFaultAndNoGoalJumps) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  auto opt = sim_options(6.0);
  std::array<int, 8> goal_before{};
  bool stalled = false;
  opt.on_tick = [&](double t_s) {
    if (stalled || t_s < 2.0) return;
    stalled = true;
    for (std::uint8_t id = 1; id <= 8; ++id) {
      goal_before[id - 1U] = vb.servo(id)->reg(dxl::kGoalPosition.address);
    }
    vb.clock().advance(std::chrono::seconds(2));  // the servos go on to their goals meanwhile
  };
  Robot robot(vb.port(), vb.clock(), pin, fum_config(), opt);
  EXPECT_EQ(robot.run(), 3);
  ASSERT_TRUE(stalled);
  const auto& s = robot.summary();
  EXPECT_EQ(s.fault.kind, FaultKind::kStall) << s.fault_text;
  EXPECT_NE(s.fault_text.find("loop stalled for 2.0 s"), std::string::npos) << s.fault_text;
  for (std::uint8_t id = 1; id <= 8; ++id) {
    const auto* servo = vb.servo(id);
    EXPECT_EQ(servo->reg(dxl::kGoalPosition.address), goal_before[id - 1U]) << int{id};
    EXPECT_TRUE(servo->torque_on());  // hold: where it was
  }
  EXPECT_GE(s.missed_deadlines, 190);
}

// A stall just under the bound resumes (the gait is not faulted by ordinary lateness).
TEST(Stall, AGapWithinMaxStallIsNoFault) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  auto opt = sim_options(4.5);
  bool stalled = false;
  opt.on_tick = [&](double t_s) {
    if (stalled || t_s < 1.0) return;
    stalled = true;
    vb.clock().advance(std::chrono::milliseconds(80));
  };
  Robot robot(vb.port(), vb.clock(), pin,
              fum_config({"loop.max_stall_s=0.2", "loop.missed_deadline_budget=100"}), opt);
  EXPECT_EQ(robot.run(), 0) << robot.summary().fault_text;
  EXPECT_TRUE(stalled);
}

// Defence in depth: with the plan check off, a gait faster than limits.max_joint_speed_dps
// meets the driver's rate guard: nothing too fast is sent, exit 3 naming it. (At 5 deg/s the
// guard allows 17 units/s, one period of it and a unit: 2.2 units a tick, 64 deg/s; the gait at
// 0.2 m/s needs about 190 deg/s.)
TEST(RateGuard, AGaitFasterThanTheJointSpeedLimitIsRefusedByTheDriver) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  auto opt = sim_options(4.0);
  opt.plan_check = false;
  Robot robot(vb.port(), vb.clock(), pin,
              fum_config({"limits.max_joint_speed_dps=5", "loop.approach_speed_dps=5",
                          "gait.wave_speed=0.2"}),
              opt);
  EXPECT_EQ(robot.run(), 3);
  const auto& s = robot.summary();
  EXPECT_EQ(s.fault.kind, FaultKind::kGoalTooFast) << s.fault_text;
  EXPECT_NE(s.fault_text.find("rate guard"), std::string::npos) << s.fault_text;
  EXPECT_GE(s.goals_refused, 1);
  EXPECT_GE(robot.bus().stats().refused, 1U);
}

}  // namespace
}  // namespace snake3::app
