// Every fault of the virtual bus's fault list (sim_bus chain_config.hpp: silent, stuck, alarm
// overload/overheat/voltage, vanish, drop, corrupt, delay) end as the fault rules say: the loop
// stops commanding new motion within two ticks, applies the policy (hold: healthy servos keep the
// last pose with torque on; relax: torque off on all), names the servo, the fault and the time,
// writes the telemetry whole, and exits 3. Nothing hangs.
#include <gtest/gtest.h>

#include <functional>

#include "sim_fixture.hpp"
#include "snake3/dxl/control_table.hpp"

namespace snake3::app {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;
using namespace testing;  // sim_fixture.hpp

struct FaultCase {
  const char* name;
  std::function<void(sim::VirtualBus&, hal::Nanos now)> inject;
  std::vector<FaultKind> expected;  // any of
  int joint;                        // expected joint (0: not a servo's fault)
  double within_s;                  // detection no later than this after injection
  std::vector<std::string> overrides = {};
};

std::vector<FaultCase> cases() {
  const auto at = [](hal::Nanos now) { return now + milliseconds(5); };
  return {
      {"silent",
       [=](sim::VirtualBus& vb, hal::Nanos n) { vb.silence(3, at(n)); },
       {FaultKind::kNoReply},
       3,
       0.05},
      {"alarm_overload",
       [=](sim::VirtualBus& vb, hal::Nanos n) {
         vb.raise_alarm(2, sim::AlarmKind::kOverload, at(n));
       },
       {FaultKind::kServoError},
       2,
       0.03},
      {"alarm_overheat",
       [=](sim::VirtualBus& vb, hal::Nanos n) {
         vb.raise_alarm(5, sim::AlarmKind::kOverheat, at(n));
       },
       {FaultKind::kServoError},
       5,
       0.03},
      {"alarm_voltage",
       [=](sim::VirtualBus& vb, hal::Nanos n) {
         vb.raise_alarm(8, sim::AlarmKind::kVoltage, at(n));
       },
       {FaultKind::kServoError},
       8,
       0.03},
      {"stuck",
       [=](sim::VirtualBus& vb, hal::Nanos n) { vb.stick(4, at(n)); },
       {FaultKind::kServoError, FaultKind::kOverload},
       4,
       3.0},
      {"vanish",
       [=](sim::VirtualBus& vb, hal::Nanos n) { vb.vanish(at(n)); },
       {FaultKind::kBusError, FaultKind::kNoReply},
       0,
       0.05},
      {"drop",
       [](sim::VirtualBus& vb, hal::Nanos) { vb.drop_replies(0.95); },
       {FaultKind::kNoReply},
       -1,
       0.2},
      {"corrupt",
       [](sim::VirtualBus& vb, hal::Nanos) { vb.corrupt_replies(0.5); },
       {FaultKind::kNoReply},
       -1,
       0.2},
      // Replies later than a whole period: no read fits a tick any more, so supervision (or
      // the missing replies before the bus has learnt the delay) stops the run; the loop
      // itself is never late (a slower responder only degrades the feedback:
      // test_late_responder_sim.cpp).
      {"delay",
       [](sim::VirtualBus& vb, hal::Nanos) { vb.delay_replies(milliseconds(15)); },
       {FaultKind::kNoReply, FaultKind::kUnsupervised},
       -1,
       0.6},
  };
}

class Faults : public ::testing::TestWithParam<std::tuple<std::size_t, const char*>> {};

TEST_P(Faults, EndWithThePolicyTheTelemetryAndExit3) {
  const auto fc = cases()[std::get<0>(GetParam())];
  const std::string policy = std::get<1>(GetParam());
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  const auto csv = temp_csv(std::string("fault-") + fc.name + "-" + policy);
  auto overrides = fc.overrides;
  overrides.push_back("loop.on_fault=" + policy);
  Robot robot(vb.port(), vb.clock(), pin, fum_config(overrides), sim_options(20.0, csv));
  ASSERT_NO_FATAL_FAILURE(testing::start_loop(robot));
  while (robot.gait_time_s() < 3.0) ASSERT_TRUE(robot.tick());
  const double t_inject = robot.gait_time_s();
  fc.inject(vb, vb.clock().now());

  // Count SYNC_WRITEs (new motion) from now on.
  int sync_writes_after_fault = 0;
  bool latched = false;
  vb.chain().set_packet_observer([&](const sim::PacketEvent& e) {
    if (latched && e.from_master && e.bytes.size() > 4 && e.bytes[4] == 0x83) {
      ++sync_writes_after_fault;
    }
  });
  int ticks = 0;
  while (robot.tick()) {
    ASSERT_LT(++ticks, 2000) << "no fault detected";
  }
  latched = true;
  const double t_fault = robot.gait_time_s();
  EXPECT_EQ(robot.finish(), 3);
  const auto& s = robot.summary();
  EXPECT_EQ(s.outcome, "fault");
  EXPECT_NE(std::find(fc.expected.begin(), fc.expected.end(), s.fault.kind), fc.expected.end())
      << "got " << to_string(s.fault.kind) << ": " << s.fault_text;
  if (fc.joint > 0) {
    EXPECT_EQ(s.fault.joint, fc.joint) << s.fault_text;
    EXPECT_EQ(s.fault.id, fc.joint) << s.fault_text;
  }
  EXPECT_GE(s.fault.t_s, t_inject);
  EXPECT_LE(s.fault.t_s - t_inject, fc.within_s) << s.fault_text;
  EXPECT_NE(s.fault_text.find("t = "), std::string::npos);
  // The tick that saw the fault was the last to command motion: the policy's hold re-send is
  // the only SYNC_WRITE after it (relax sends none).
  EXPECT_LE(sync_writes_after_fault, policy == "hold" ? 1 : 0);
  // Policy.
  const bool bus_gone = s.fault.kind == FaultKind::kBusError || std::string(fc.name) == "vanish";
  if (!bus_gone) {
    for (std::uint8_t id = 1; id <= 8; ++id) {
      const auto* servo = vb.servo(id);
      // A silent servo hears nothing, not even the policy: it is left out.
      if (std::string(fc.name) == "silent" && id == 3) continue;
      const bool faulted = s.fault.id == id;
      if (policy == "relax") {
        EXPECT_FALSE(servo->torque_on()) << "servo " << int{id};
      } else {
        // hold: the faulted servo relaxed, every healthy one on with its last goal.
        EXPECT_EQ(servo->torque_on(), !faulted) << "servo " << int{id};
      }
    }
  }
  // Telemetry: every tick, every row whole, up to the fault.
  const auto c = read_csv(csv);
  ASSERT_EQ(static_cast<std::int64_t>(c.rows.size()), s.ticks);
  for (const auto& row : c.rows) ASSERT_EQ(row.size(), c.header.size());
  EXPECT_NEAR(std::stod(c.rows.back()[0]), t_fault, 1e-6);
  std::filesystem::remove(csv);
}

std::string case_name(const ::testing::TestParamInfo<Faults::ParamType>& info) {
  return std::string(cases()[std::get<0>(info.param)].name) + "_" + std::get<1>(info.param);
}

INSTANTIATE_TEST_SUITE_P(SimFaultList, Faults,
                         ::testing::Combine(::testing::Range<std::size_t>(0, cases().size()),
                                            ::testing::Values("hold", "relax")),
                         case_name);

TEST(Faults, AMissingServoAtStartUpIsExit5NamingIt) {
  sim::VirtualBus vb(sim::ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 8}));
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin, fum_config(), sim_options(1.0));
  auto st = robot.open_and_check();
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().exit_code, 5);
  EXPECT_NE(st.error().message.find("servo 7 did not answer"), std::string::npos)
      << st.error().message;
}

TEST(Faults, AWrongModelIsExit5) {
  auto cc = chain_1_to_8();
  cc.servos[3].registers.push_back({0, 18});  // an AX-18 at ID 4
  sim::VirtualBus vb(cc);
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin, fum_config(), sim_options(5.0));
  EXPECT_EQ(robot.run(), 5);
}

TEST(Faults, ALimitBreakingGaitIsExit4AndNoGoalIsEverSent) {
  sim::VirtualBus vb(chain_1_to_8());
  int goal_writes = 0;
  vb.chain().set_packet_observer([&](const sim::PacketEvent& e) {
    // WRITE or SYNC_WRITE starting at Goal Position (30).
    if (e.from_master && e.bytes.size() > 5 && (e.bytes[4] == 0x03 || e.bytes[4] == 0x83) &&
        e.bytes[5] == 30) {
      ++goal_writes;
    }
  });
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin, fum_config({"gait.alpha=1.2"}), sim_options(5.0));
  EXPECT_EQ(robot.run(), 4);
  EXPECT_EQ(goal_writes, 0);
  for (std::uint8_t id = 1; id <= 8; ++id) EXPECT_FALSE(vb.servo(id)->torque_on());
}

}  // namespace
}  // namespace snake3::app
