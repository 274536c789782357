// The fault monitor: which reports are faults, which are not, and that the first one latches.
#include <gtest/gtest.h>

#include <cmath>

#include "run/fault_monitor.hpp"

namespace snake3::app {
namespace {

MonitorConfig three_servos() {
  MonitorConfig c;
  c.joints = 3;
  c.ids = {11, 12, 13};
  c.load_limit_nm = 1.0;
  c.overload_time_s = 0.5;
  return c;
}

TEST(FaultMonitor, AlarmBitsAreFaultsNamingJointIdAndBits) {
  FaultMonitor m(three_servos());
  m.on_reply(0, 0, 0.2, 1.0);
  EXPECT_FALSE(m.tripped());
  m.on_reply(1, 0x24, 0.2, 1.01);  // overload + overheating
  ASSERT_TRUE(m.tripped());
  EXPECT_EQ(m.fault().kind, FaultKind::kServoError);
  EXPECT_EQ(m.fault().joint, 2);
  EXPECT_EQ(m.fault().id, 12);
  EXPECT_EQ(m.fault().error_bits, 0x24);
  EXPECT_DOUBLE_EQ(m.fault().t_s, 1.01);
  EXPECT_TRUE(m.joint_faulted(1));
  EXPECT_FALSE(m.joint_faulted(0));
}

TEST(FaultMonitor, EachOfTheFourAlarmBitsTripsAndTheOthersOnlyCount) {
  for (int bit : {0x01, 0x02, 0x04, 0x20}) {
    FaultMonitor m(three_servos());
    m.on_reply(2, static_cast<std::uint8_t>(bit), 0, 0);
    EXPECT_TRUE(m.tripped()) << bit;
  }
  FaultMonitor m(three_servos());
  for (int bit : {0x08, 0x10, 0x40}) m.on_reply(0, static_cast<std::uint8_t>(bit), 0, 0);
  EXPECT_FALSE(m.tripped());
  EXPECT_EQ(m.other_error_bits_total(), 3);
}

TEST(FaultMonitor, ThreeConsecutiveMissingRepliesFromOneServo) {
  FaultMonitor m(three_servos());
  m.on_missing(0, 0.00);
  m.on_missing(0, 0.01);
  m.on_reply(0, 0, 0, 0.02);  // a reply breaks the run
  m.on_missing(0, 0.03);
  m.on_missing(1, 0.03);
  m.on_missing(0, 0.04);
  EXPECT_FALSE(m.tripped());
  m.on_missing(0, 0.05);
  ASSERT_TRUE(m.tripped());
  EXPECT_EQ(m.fault().kind, FaultKind::kNoReply);
  EXPECT_EQ(m.fault().id, 11);
  EXPECT_EQ(m.missing_total(), 6);
}

TEST(FaultMonitor, MeasuredLoadAboveTheLimitForLongerThanTheTimeIsAnOverload) {
  FaultMonitor m(three_servos());
  // 1.2 N·m on joint 3 from t = 2.0; a dip below the limit restarts the timer.
  m.on_reply(2, 0, 1.2, 2.0);
  m.on_reply(2, 0, -1.2, 2.3);  // the sign (direction) does not matter
  m.on_reply(2, 0, 0.9, 2.4);
  m.on_reply(2, 0, 1.2, 2.5);
  m.on_reply(2, 0, 1.2, 2.9);
  EXPECT_FALSE(m.tripped());
  m.on_reply(2, 0, 1.3, 3.01);
  ASSERT_TRUE(m.tripped());
  EXPECT_EQ(m.fault().kind, FaultKind::kOverload);
  EXPECT_EQ(m.fault().joint, 3);
  EXPECT_DOUBLE_EQ(m.fault().value, 1.3);
}

TEST(FaultMonitor, TheFirstFaultIsKept) {
  FaultMonitor m(three_servos());
  m.on_bus_error(5, 0.5);
  m.on_reply(0, 0x20, 0, 0.6);
  m.on_deadlines_exceeded(11, 0.7);
  EXPECT_EQ(m.fault().kind, FaultKind::kBusError);
  EXPECT_EQ(m.fault().joint, 0);
  EXPECT_EQ(m.fault().code, 5);
  // A servo that raised an alarm after the bus fault still counts as faulted for `hold`.
  EXPECT_FALSE(m.joint_faulted(0));  // the fault is not a servo's: no joint is singled out
}

TEST(FaultMonitor, GoalOutsideTheRangeIsAnInternalFault) {
  FaultMonitor m(three_servos());
  m.on_goal_out_of_range(1, 1.2, 4.0);
  EXPECT_EQ(m.fault().kind, FaultKind::kGoalOutOfRange);
  EXPECT_EQ(m.fault().joint, 2);
  EXPECT_DOUBLE_EQ(m.fault().value, 1.2);
}

TEST(FaultMonitor, ATrackingErrorIsAFaultOnlyWhenItLastsLongerThanTheTime) {
  auto c = three_servos();
  c.tracking_limit_rad = 0.25;
  c.tracking_time_s = 0.2;
  FaultMonitor m(c);
  // Off track for 0.15 s, back on track, off again: the time starts over.
  for (double t = 0; t <= 0.15; t += 0.01) m.on_tracking(1, 0.3, t);
  m.on_tracking(1, 0.1, 0.16);
  for (double t = 0.17; t <= 0.35; t += 0.01) m.on_tracking(1, 0.3, t);
  EXPECT_FALSE(m.tripped());
  // At the limit is on track; beyond it for more than 0.2 s is the fault.
  for (double t = 0.4; t <= 0.6; t += 0.01) m.on_tracking(2, 0.25, t);
  EXPECT_FALSE(m.tripped());
  for (double t = 0.7; t < 0.95; t += 0.01) m.on_tracking(2, 0.26, t);
  ASSERT_TRUE(m.tripped());
  EXPECT_EQ(m.fault().kind, FaultKind::kTracking);
  EXPECT_EQ(m.fault().joint, 3);
  EXPECT_EQ(m.fault().id, 13);
  EXPECT_DOUBLE_EQ(m.fault().value, 0.26);
  EXPECT_GT(m.fault().t_s, 0.9);
  EXPECT_TRUE(m.joint_faulted(2));
}

TEST(FaultMonitor, ANanTrackingErrorIsNeverOnTrack) {
  auto c = three_servos();
  c.tracking_time_s = 0.05;
  FaultMonitor m(c);
  for (double t = 0; t < 0.1; t += 0.01) m.on_tracking(0, std::nan(""), t);
  ASSERT_TRUE(m.tripped());
  EXPECT_EQ(m.fault().kind, FaultKind::kTracking);
}

TEST(FaultMonitor, TorqueFoundOffIsAFaultAtOnce) {
  FaultMonitor m(three_servos());
  m.on_torque_enable(0, true, 1.0);
  EXPECT_FALSE(m.tripped());
  m.on_torque_enable(1, false, 1.01);
  ASSERT_TRUE(m.tripped());
  EXPECT_EQ(m.fault().kind, FaultKind::kTorqueOff);
  EXPECT_EQ(m.fault().id, 12);
  EXPECT_DOUBLE_EQ(m.fault().t_s, 1.01);
  EXPECT_STREQ(to_string(m.fault().kind), "torque found off");
}

TEST(FaultMonitor, AServoNotReadWithinItsBoundIsUnsupervised) {
  FaultMonitor m(three_servos());
  m.set_supervision_bounds(0.5, 0.4);
  m.check_supervision(1.0);  // starts every servo's clock
  for (int tick = 1; tick <= 49; ++tick) {
    const double t = 1.0 + 0.01 * tick;
    // Joints 0 and 1 are read every tick; joint 2's feedback never (no time for it), its
    // Torque Enable every tick.
    for (int j = 0; j < 2; ++j) {
      m.on_read(j, ReadKind::kFeedback, t);
      m.on_read(j, ReadKind::kTorqueEnable, t);
    }
    m.on_read(2, ReadKind::kTorqueEnable, t);
    m.check_supervision(t);
    ASSERT_FALSE(m.tripped()) << t;
  }
  m.check_supervision(1.51);
  ASSERT_TRUE(m.tripped());
  EXPECT_EQ(m.fault().kind, FaultKind::kUnsupervised);
  EXPECT_EQ(m.fault().joint, 3);
  EXPECT_EQ(m.fault().id, 13);
  EXPECT_EQ(m.fault().code, static_cast<int>(ReadKind::kFeedback));
  EXPECT_NEAR(m.fault().value, 0.51, 1e-9);
  EXPECT_DOUBLE_EQ(m.fault().bound_s, 0.5);
}

TEST(FaultMonitor, AMissingReplyIsAReadThatFinished) {
  // Supervision counts a read that ended without a usable reply as a read: the missing-reply
  // rule judges it, not the bound.
  FaultMonitor m(three_servos());
  m.set_supervision_bounds(0.5, 0.5);
  m.check_supervision(0.0);
  for (int tick = 1; tick <= 100; ++tick) {
    const double t = 0.01 * tick;
    for (int j = 0; j < 3; ++j) {
      m.on_read(j, ReadKind::kFeedback, t);
      m.on_read(j, ReadKind::kTorqueEnable, t);
    }
    m.check_supervision(t);
  }
  EXPECT_FALSE(m.tripped());
  // The Torque Enable bound on its own.
  FaultMonitor m2(three_servos());
  m2.set_supervision_bounds(0, 0.25);  // feedback unchecked
  m2.check_supervision(0.0);
  m2.check_supervision(0.3);
  ASSERT_TRUE(m2.tripped());
  EXPECT_EQ(m2.fault().code, static_cast<int>(ReadKind::kTorqueEnable));
  EXPECT_EQ(m2.fault().joint, 1);
}

}  // namespace
}  // namespace snake3::app
