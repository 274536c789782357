// Ax12Servo: every instruction, every error reply, status return levels, lock, wheel mode,
// angle limits, motion at moving speed, and alarms with Alarm Shutdown — spoken to in raw
// Protocol 1.0 bytes over the in-process bus.
#include <gtest/gtest.h>

#include "raw_master.hpp"
#include "snake3/sim/ax12_servo.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim {
namespace {

using namespace std::chrono_literals;
using test::Bytes;
using test::packet;

class Servo : public ::testing::Test {
 protected:
  explicit Servo(std::vector<int> ids = {1}) : bus_(ChainConfig::with_ids(ids)) {
    EXPECT_TRUE(bus_.port().open("sim:", 1'000'000));
  }
  Bytes tx(const Bytes& b) { return test::transact(bus_.port(), bus_.clock(), b); }
  Bytes write(std::uint8_t id, std::uint8_t addr, Bytes data) {
    data.insert(data.begin(), addr);
    return tx(packet(id, inst::kWrite, data));
  }
  Bytes write16(std::uint8_t id, std::uint8_t addr, std::uint16_t v) {
    return write(id, addr,
                 {static_cast<std::uint8_t>(v & 0xFF), static_cast<std::uint8_t>(v >> 8)});
  }
  Bytes read(std::uint8_t id, std::uint8_t addr, std::uint8_t n) {
    return tx(packet(id, inst::kRead, {addr, n}));
  }
  // Error byte of a reply, -1 if none came.
  static int error_of(const Bytes& r) { return r.size() >= 6 ? r[4] : -1; }
  std::uint16_t reg(std::uint8_t addr, std::uint8_t id = 1) { return bus_.servo(id)->reg(addr); }
  void run_for(hal::Nanos d) { bus_.clock().sleep_until(bus_.clock().now() + d); }

  VirtualBus bus_;
};

TEST_F(Servo, FactoryDefaultsMatchTheReference) {
  const Bytes r = read(1, 0, 50);
  ASSERT_EQ(r.size(), 56U);
  const auto at = [&](int a) { return r[5 + static_cast<std::size_t>(a)]; };
  EXPECT_EQ(at(0) | at(1) << 8, 12);  // model number
  EXPECT_EQ(at(3), 1);
  EXPECT_EQ(at(4), 1);
  EXPECT_EQ(at(5), 250);
  EXPECT_EQ(at(6) | at(7) << 8, 0);
  EXPECT_EQ(at(8) | at(9) << 8, 1023);
  EXPECT_EQ(at(11), 70);
  EXPECT_EQ(at(12), 60);
  EXPECT_EQ(at(13), 140);
  EXPECT_EQ(at(14) | at(15) << 8, 1023);
  EXPECT_EQ(at(16), 2);
  EXPECT_EQ(at(17), 36);
  EXPECT_EQ(at(18), 36);
  EXPECT_EQ(at(24), 0);
  EXPECT_EQ(at(26), 1);
  EXPECT_EQ(at(28), 32);
  EXPECT_EQ(at(34) | at(35) << 8, 1023);                  // Torque Limit = Max Torque at power-on
  EXPECT_EQ(at(30) | at(31) << 8, at(36) | at(37) << 8);  // goal = present at power-on
  EXPECT_EQ(at(44), 0);
  EXPECT_EQ(at(46), 0);
  EXPECT_EQ(at(47), 0);
  EXPECT_EQ(at(48) | at(49) << 8, 32);
}

TEST_F(Servo, UnknownInstructionIsAnInstructionError) {
  EXPECT_EQ(error_of(tx(packet(1, 0x07))), 0x40);
  EXPECT_EQ(error_of(tx(packet(1, 0x92, {0x00}))), 0x40);  // BULK_READ: MX only
}

TEST_F(Servo, ActionWithNothingRegisteredIsAnInstructionError) {
  EXPECT_EQ(error_of(tx(packet(1, inst::kAction))), 0x40);
}

TEST_F(Servo, BadChecksumGetsAChecksumErrorAndIsNotExecuted) {
  Bytes p = packet(1, inst::kWrite, {25, 1});
  p.back() = static_cast<std::uint8_t>(p.back() + 1);
  EXPECT_EQ(error_of(tx(p)), 0x10);
  EXPECT_EQ(reg(25), 0);
}

TEST_F(Servo, RangeErrors) {
  EXPECT_EQ(error_of(write16(1, 30, 1024)), 0x08);  // value out of range
  EXPECT_EQ(error_of(write(1, 16, {3})), 0x08);     // status return level 0..2
  EXPECT_EQ(error_of(write(1, 36, {0})), 0x08);     // read-only register
  EXPECT_EQ(error_of(write(1, 10, {0})), 0x08);     // reserved address
  EXPECT_EQ(error_of(write(1, 49, {0, 0})), 0x08);  // past the table
  EXPECT_EQ(error_of(read(1, 50, 1)), 0x08);        // address out of range
  EXPECT_EQ(error_of(read(1, 45, 6)), 0x08);        // runs past 49
  EXPECT_EQ(error_of(write16(1, 48, 31)), 0x08);    // punch 32..1023
  EXPECT_EQ(reg(48), 32);
}

TEST_F(Servo, AWriteIsAllOrNothing) {
  // Goal 600 is fine, speed 2000 is not (joint mode): neither is applied.
  EXPECT_EQ(error_of(write(1, 30, {0x58, 0x02, 0xD0, 0x07})), 0x08);
  EXPECT_EQ(reg(30), 512);
  EXPECT_EQ(reg(32), 0);
}

TEST_F(Servo, ReadReturnsLittleEndianRegisters) {
  write16(1, 30, 0x0123);
  const Bytes r = read(1, 30, 2);
  ASSERT_EQ(r.size(), 8U);
  EXPECT_EQ(r[5], 0x23);
  EXPECT_EQ(r[6], 0x01);
}

TEST_F(Servo, StatusReturnLevels) {
  write(1, 16, {1});  // ping + read
  EXPECT_EQ(error_of(write(1, 25, {1})), -1);
  EXPECT_EQ(reg(25), 1);  // executed though silent
  EXPECT_EQ(read(1, 25, 1).size(), 7U);
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))), 0);
  bus_.servo(1)->poke(16, 0);  // ping only
  EXPECT_TRUE(read(1, 25, 1).empty());
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))), 0);
  bus_.servo(1)->poke(16, 2);
  EXPECT_EQ(error_of(write(1, 25, {0})), 0);
}

TEST_F(Servo, BroadcastExecutesButNeverReplies) {
  EXPECT_TRUE(tx(packet(kBroadcast, inst::kPing)).empty());
  EXPECT_TRUE(tx(packet(kBroadcast, inst::kWrite, {25, 1})).empty());
  EXPECT_EQ(reg(25), 1);
  EXPECT_TRUE(tx(packet(kBroadcast, inst::kRead, {0, 2})).empty());
}

TEST_F(Servo, SyncWriteToOneIdIsAnInstructionError) {
  EXPECT_EQ(error_of(tx(packet(1, inst::kSyncWrite, {25, 1, 1, 1}))), 0x40);
  EXPECT_EQ(reg(25), 0);
}

TEST_F(Servo, RegWriteIsHeldUntilAction) {
  EXPECT_EQ(error_of(tx(packet(1, inst::kRegWrite, {25, 1}))), 0);
  EXPECT_EQ(reg(25), 0);
  EXPECT_EQ(reg(44), 1);
  EXPECT_EQ(error_of(tx(packet(1, inst::kAction))), 0);
  EXPECT_EQ(reg(25), 1);
  EXPECT_EQ(reg(44), 0);
  EXPECT_EQ(error_of(tx(packet(1, inst::kAction))), 0x40);  // consumed
}

TEST_F(Servo, ResetRestoresFactoryDefaultsAndIdOne) {
  write(1, 3, {7});
  write(7, 5, {0});
  write(7, 16, {1});
  write(7, 47, {1});
  EXPECT_EQ(error_of(tx(packet(7, inst::kReset))), -1);  // level 1: no reply to RESET
  ASSERT_NE(bus_.servo(1), nullptr);
  EXPECT_EQ(reg(5), 250);
  EXPECT_EQ(reg(16), 2);
  EXPECT_EQ(reg(47), 0);
}

TEST(WornEeprom, AWriteIsAcknowledgedAndDoesNotTakeAResetStillDoes) {
  ChainConfig cfg = ChainConfig::with_ids({1});
  cfg.faults.worn_eeprom = {{1, 5}};
  VirtualBus bus(cfg);
  ASSERT_TRUE(bus.port().open("sim:", 1'000'000));
  const auto tx = [&](const Bytes& b) { return test::transact(bus.port(), bus.clock(), b); };
  const Bytes w = tx(packet(1, inst::kWrite, {5, 10, 20}));  // Return Delay and CW limit (lo)
  ASSERT_EQ(w.size(), 6U);
  EXPECT_EQ(w[4], 0);                         // acknowledged
  EXPECT_EQ(bus.servo(1)->reg(5), 250);       // the worn cell kept its value
  EXPECT_EQ(bus.servo(1)->reg(6), 20);        // its neighbour took the write
  (void)tx(packet(1, inst::kWrite, {3, 4}));  // the ID cell is not worn
  ASSERT_NE(bus.servo(4), nullptr);
  EXPECT_EQ(tx(packet(4, inst::kReset)).size(), 6U);
  ASSERT_NE(bus.servo(1), nullptr);
  EXPECT_EQ(bus.servo(1)->reg(6), 0);               // factory again
  EXPECT_FALSE(bus.servo(1)->set_worn_eeprom(24));  // RAM has no worn cells
}

TEST_F(Servo, ReplyToAnIdWriteComesFromTheOldId) {
  const Bytes r = write(1, 3, {9});
  ASSERT_EQ(r.size(), 6U);
  EXPECT_EQ(r[2], 1);
  EXPECT_EQ(error_of(tx(packet(9, inst::kPing))), 0);
}

TEST_F(Servo, LockRejectsEepromButNotRam) {
  EXPECT_EQ(error_of(write(1, 47, {1})), 0);
  EXPECT_EQ(error_of(write(1, 6, {1, 0})), 0x08);
  EXPECT_EQ(error_of(write(1, 47, {0})), 0x08);  // only 1 can be written
  EXPECT_EQ(error_of(write(1, 25, {1})), 0);
  EXPECT_EQ(reg(47), 1);
}

TEST_F(Servo, AngleLimitErrorAndTheServoStopsAtTheLimit) {
  write16(1, 6, 300);
  write16(1, 8, 700);
  write(1, 24, {1});
  const Bytes r = write16(1, 30, 900);
  EXPECT_EQ(error_of(r), 0x02);
  run_for(2s);
  EXPECT_EQ(reg(36), 700);
  EXPECT_EQ(reg(46), 0);
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))), 0x02);  // holds while the goal is outside
  EXPECT_EQ(error_of(write16(1, 30, 400)), 0);
  run_for(1s);
  EXPECT_EQ(reg(36), 400);
}

TEST_F(Servo, MovesAtMovingSpeed) {
  write(1, 24, {1});
  write16(1, 32, 100);  // 11.1 rpm = 66.6 °/s = 227 units/s
  write16(1, 30, 712);
  const hal::Nanos t0 = bus_.clock().now();
  run_for(500ms);
  const double expected = 512 + 0.5 * 100 * 0.111 * 6 * 1023 / 300;
  EXPECT_NEAR(reg(36), expected, 2.0);
  EXPECT_EQ(reg(46), 1);
  EXPECT_EQ(reg(38), 100);  // present speed, CCW
  bus_.clock().sleep_until(t0 + 2s);
  EXPECT_EQ(reg(36), 712);
  EXPECT_EQ(reg(46), 0);
  EXPECT_EQ(reg(38), 0);
  write16(1, 30, 612);
  run_for(100ms);
  EXPECT_EQ(reg(38), 100 | 0x400);  // bit 10: CW
}

TEST_F(Servo, SpeedZeroIsTopSpeedOf114Rpm) {
  write(1, 24, {1});
  write16(1, 30, 1000);
  run_for(100ms);
  const double units_per_s = 114.0 * 6 * 1023 / 300;  // ≈ 2332
  EXPECT_NEAR(reg(36), 512 + 0.1 * units_per_s, 3.0);
}

TEST_F(Servo, TorqueOffStaysPut) {
  write16(1, 30, 900);
  run_for(1s);
  EXPECT_EQ(reg(36), 512);
  EXPECT_EQ(reg(46), 0);
}

TEST_F(Servo, WheelModeTurnsEndlesslyBothWays) {
  write(1, 6, {0, 0, 0, 0});
  write(1, 24, {1});
  EXPECT_EQ(error_of(write16(1, 32, 0x400 | 500)), 0);  // CW at 500 units; >1023 ok in wheel
  run_for(300ms);
  EXPECT_EQ(reg(38), 0x400 | 500);
  EXPECT_EQ(reg(46), 1);
  run_for(5s);  // many turns: position stays in 0..1023
  EXPECT_LE(reg(36), 1023);
  write16(1, 32, 300);
  run_for(10ms);
  EXPECT_EQ(reg(38), 300);
}

TEST_F(Servo, VoltageErrorHoldsWhileTheCauseHolds) {
  bus_.raise_alarm(1, AlarmKind::kVoltage, bus_.clock().now());
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))), 0x01);
  EXPECT_LT(reg(42), reg(12));
  bus_.servo(1)->force_alarm(AlarmKind::kVoltage, false);
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))), 0);
}

TEST_F(Servo, OverheatingShutsTorqueDownByDefault) {
  write(1, 24, {1});
  bus_.raise_alarm(1, AlarmKind::kOverheat, bus_.clock().now() + 10ms);
  run_for(20ms);
  EXPECT_EQ(reg(24), 0);
  EXPECT_EQ(reg(34), 0);
  EXPECT_GT(reg(43), reg(11));
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))), 0x04);
  EXPECT_TRUE(bus_.servo(1)->alarm_led_on());
}

TEST_F(Servo, StuckServoOverloadsAndAlarmShutdownCutsTorque) {
  write(1, 24, {1});
  write16(1, 32, 200);
  bus_.stick(1, bus_.clock().now());
  write16(1, 30, 900);
  run_for(1s);
  EXPECT_EQ(reg(24), 0);  // torque cut
  EXPECT_EQ(reg(34), 0);  // Torque Limit forced to 0
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))) & 0x20, 0x20);
  EXPECT_EQ(bus_.servo(1)->shutdowns(), 1U);
  // Overload latched until Torque Limit is written non-zero (e-manual recovery).
  run_for(1s);
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))) & 0x20, 0x20);
  bus_.servo(1)->set_stuck(false);
  write16(1, 34, 1023);
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))) & 0x20, 0);
  write(1, 24, {1});
  run_for(3s);
  EXPECT_EQ(reg(36), 900);
}

TEST_F(Servo, LoadAboveTorqueLimitIsOverload) {
  write(1, 18, {0});  // no shutdown: the bit follows the cause
  write(1, 24, {1});
  write16(1, 34, 100);  // 0.147 N·m capacity
  write16(1, 30, 1000);
  run_for(50ms);
  // Friction at top speed (~0.24 N·m) exceeds 10 % of the torque: overload, and the servo stalls.
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))) & 0x20, 0x20);
  EXPECT_EQ(reg(24), 1);
}

TEST_F(Servo, PresentLoadFollowsTheLoadModel) {
  struct Constant final : LoadModel {
    void loads(hal::Nanos, std::span<const JointState> c, std::span<double> out) override {
      for (std::size_t i = 0; i < c.size(); ++i) out[i] = c[i].torque_on ? -0.75 : 0.0;
    }
  } model;
  bus_.set_load_model(&model);
  write(1, 24, {1});
  run_for(10ms);
  EXPECT_EQ(reg(40), 0x400 | 512);  // 50 % CW
  write(1, 24, {0});
  run_for(10ms);
  EXPECT_EQ(reg(40), 0);
}

TEST_F(Servo, GaitTorqueAboveStallOverloadsLikeARealServo) {
  struct Heavy final : LoadModel {
    void loads(hal::Nanos, std::span<const JointState> c, std::span<double> out) override {
      for (std::size_t i = 0; i < c.size(); ++i) out[i] = c[i].torque_on ? 1.7 : 0.0;
    }
  } model;
  bus_.set_load_model(&model);
  write(1, 24, {1});
  run_for(10ms);
  EXPECT_EQ(reg(24), 0);
  EXPECT_EQ(bus_.servo(1)->shutdowns(), 1U);
}

TEST_F(Servo, ReturnDelayIsHonoured) {
  write(1, 5, {100});  // 200 µs
  write(1, 16, {1});
  const hal::Nanos t0 = bus_.clock().now();
  const Bytes r = tx(packet(1, inst::kPing));
  ASSERT_EQ(r.size(), 6U);
  // 6 bytes out + 200 µs + 6 bytes back at 1 Mbps = 320 µs.
  EXPECT_EQ(bus_.clock().now() - t0, 320us);
}

TEST_F(Servo, ReturnDelayZeroAnswersIn20us) {
  write(1, 5, {0});
  const hal::Nanos t0 = bus_.clock().now();
  ASSERT_EQ(tx(packet(1, inst::kPing)).size(), 6U);
  EXPECT_EQ(bus_.clock().now() - t0, 140us);
}

TEST_F(Servo, EepromWithTorqueOnIsRefusedWhenTheOptionSaysSo) {
  ChainConfig cfg = ChainConfig::with_ids({1});
  cfg.servo_options.eeprom_requires_torque_off = true;
  VirtualBus bus(cfg);
  ASSERT_TRUE(bus.port().open("sim:", 1'000'000));
  test::transact(bus.port(), bus.clock(), packet(1, inst::kWrite, {24, 1}));
  const Bytes r = test::transact(bus.port(), bus.clock(), packet(1, inst::kWrite, {5, 0}));
  EXPECT_EQ(error_of(r), 0x08);
}

class TwoServos : public Servo {
 protected:
  TwoServos() : Servo({1, 2}) {}
};

TEST_F(TwoServos, ServoWhoseBaudNoLongerMatchesGoesSilent) {
  EXPECT_EQ(error_of(write(2, 4, {34})), 0);  // 57 142 bps; the reply still at the old rate
  EXPECT_EQ(error_of(tx(packet(2, inst::kPing))), -1);
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))), 0);
  ASSERT_TRUE(bus_.port().set_baud(57'600));  // +0.8 %: within tolerance
  EXPECT_EQ(error_of(tx(packet(2, inst::kPing))), 0);
  EXPECT_EQ(error_of(tx(packet(1, inst::kPing))), -1);
}

TEST_F(TwoServos, BroadcastSyncWriteMovesBoth) {
  write(kBroadcast, 24, {1});
  tx(packet(kBroadcast, inst::kSyncWrite, {30, 2, 1, 0x00, 0x03, 2, 0x00, 0x01}));
  run_for(1s);
  EXPECT_EQ(reg(36, 1), 0x300);
  EXPECT_EQ(reg(36, 2), 0x100);
}

TEST_F(TwoServos, TwoServosWithOneIdCollide) {
  write(2, 3, {1});
  const Bytes r = tx(packet(1, inst::kPing));
  // Both answer at once: the master sees one packet's worth of mangled bytes (or a valid one
  // only if the bytes happen to agree, as identical replies do).
  EXPECT_GT(bus_.chain().stats().collisions, 0U);
  EXPECT_EQ(r, test::hex("FF FF 01 02 00 FC"));
}

}  // namespace
}  // namespace snake3::sim
