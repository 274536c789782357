// The published conformance vectors of docs/protocol.md, byte for byte, against the servo
// model through the in-process port.
#include <gtest/gtest.h>

#include "raw_master.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim {
namespace {

using test::hex;
using test::transact;

struct Vector {
  const char* name;
  int servo_id;  // the one servo on the bus
  const char* instruction;
  const char* reply;  // "" = none
};

const Vector kVectors[] = {
    {"ping", 1, "FF FF 01 02 01 FB", "FF FF 01 02 00 FC"},
    {"read_temperature", 1, "FF FF 01 04 02 2B 01 CC", "FF FF 01 03 00 20 DB"},
    {"broadcast_set_id", 5, "FF FF FE 04 03 03 01 F6", ""},
    {"reg_write_goal", 1, "FF FF 01 05 04 1E F4 01 E2", "FF FF 01 02 00 FC"},
    {"broadcast_action", 1, "FF FF FE 02 05 FA", ""},
    {"factory_reset_id0", 0, "FF FF 00 02 06 F7", "FF FF 00 02 00 FD"},
    {"sync_write_2", 0, "FF FF FE 0E 83 1E 04 00 10 00 50 01 01 20 02 60 03 67", ""},
    {"sync_write_4", 0,
     "FF FF FE 18 83 1E 04 00 10 00 50 01 01 20 02 60 03 02 30 00 70 01 03 20 02 80 03 12", ""},
    {"write_voltage_limits", 1, "FF FF 01 05 03 0C 64 AA DC", "FF FF 01 02 00 FC"},
    {"return_delay_2", 0, "FF FF 00 04 03 05 02 F1", "FF FF 00 02 00 FD"},
    {"status_return_level_0", 0, "FF FF 00 04 03 10 00 E8", "FF FF 00 02 00 FD"},
    {"lock", 0, "FF FF 00 04 03 2F 01 C8", "FF FF 00 02 00 FD"},
};

class PublishedVectors : public ::testing::TestWithParam<Vector> {};

TEST_P(PublishedVectors, ReplyIsByteForByte) {
  const Vector& v = GetParam();
  VirtualBus bus(ChainConfig::with_ids({v.servo_id}));
  ASSERT_TRUE(bus.port().open("sim:", 1'000'000));
  const auto got = transact(bus.port(), bus.clock(), hex(v.instruction));
  EXPECT_EQ(got, hex(v.reply)) << v.name;
}

INSTANTIATE_TEST_SUITE_P(Manual, PublishedVectors, ::testing::ValuesIn(kVectors),
                         [](const ::testing::TestParamInfo<Vector>& p) {
                           return std::string(p.param.name);
                         });

class VectorEffects : public ::testing::Test {
 protected:
  void open(std::vector<int> ids) {
    bus_ = std::make_unique<VirtualBus>(ChainConfig::with_ids(ids));
    ASSERT_TRUE(bus_->port().open("sim:", 1'000'000));
  }
  test::Bytes send(const char* h) { return transact(bus_->port(), bus_->clock(), hex(h)); }
  std::unique_ptr<VirtualBus> bus_;
};

TEST_F(VectorEffects, BroadcastSetIdRenamesEveryServo) {
  open({5});
  EXPECT_TRUE(send("FF FF FE 04 03 03 01 F6").empty());
  ASSERT_NE(bus_->servo(1), nullptr);
  EXPECT_EQ(bus_->servo(5), nullptr);
}

TEST_F(VectorEffects, RegWriteThenBroadcastActionMovesTheGoal) {
  open({1});
  send("FF FF 01 05 04 1E F4 01 E2");
  EXPECT_EQ(bus_->servo(1)->reg(44), 1);  // Registered
  EXPECT_EQ(bus_->servo(1)->reg(30), 512);
  EXPECT_TRUE(send("FF FF FE 02 05 FA").empty());
  EXPECT_EQ(bus_->servo(1)->reg(30), 500);
  EXPECT_EQ(bus_->servo(1)->reg(44), 0);
}

TEST_F(VectorEffects, SyncWriteSetsEachServosOwnEntry) {
  open({0, 1, 2, 3});
  send("FF FF FE 18 83 1E 04 00 10 00 50 01 01 20 02 60 03 02 30 00 70 01 03 20 02 80 03 12");
  const std::uint16_t goal[] = {0x010, 0x220, 0x030, 0x220};
  const std::uint16_t speed[] = {0x150, 0x360, 0x170, 0x380};
  for (std::uint8_t id = 0; id < 4; ++id) {
    EXPECT_EQ(bus_->servo(id)->reg(30), goal[id]) << int{id};
    EXPECT_EQ(bus_->servo(id)->reg(32), speed[id]) << int{id};
  }
}

TEST_F(VectorEffects, FactoryResetPutsIdBackToOne) {
  open({0});
  send("FF FF 00 04 03 05 02 F1");
  send("FF FF 00 02 06 F7");
  ASSERT_NE(bus_->servo(1), nullptr);
  EXPECT_EQ(bus_->servo(1)->reg(5), 250);
}

TEST_F(VectorEffects, VoltageLimitsAreWritten) {
  open({1});
  send("FF FF 01 05 03 0C 64 AA DC");
  EXPECT_EQ(bus_->servo(1)->reg(12), 100);
  EXPECT_EQ(bus_->servo(1)->reg(13), 170);
}

TEST_F(VectorEffects, LevelZeroSilencesWritesButNotPing) {
  open({0});
  send("FF FF 00 04 03 10 00 E8");
  EXPECT_TRUE(send("FF FF 00 04 03 05 02 F1").empty());
  EXPECT_EQ(send("FF FF 00 02 01 FC"), hex("FF FF 00 02 00 FD"));
}

TEST_F(VectorEffects, LockMakesALaterEepromWriteARangeError) {
  open({0});
  send("FF FF 00 04 03 2F 01 C8");
  EXPECT_EQ(send("FF FF 00 04 03 05 02 F1"), hex("FF FF 00 02 08 F5"));
  EXPECT_EQ(bus_->servo(0)->reg(5), 250);  // unchanged
}

TEST_F(VectorEffects, OverloadAndOverheatingStatusIsTheManualsBytes) {
  open({1});
  // Torque on and holding; the overload cause and a high temperature from the fault calls.
  send("FF FF 01 04 03 18 01 DE");
  bus_->servo(1)->poke(18, 0);  // no shutdown, so both causes hold and show together
  bus_->raise_alarm(1, AlarmKind::kOverload, bus_->clock().now());
  bus_->raise_alarm(1, AlarmKind::kOverheat, bus_->clock().now());
  EXPECT_EQ(send("FF FF 01 02 01 FB"), hex("FF FF 01 02 24 D8"));
}

}  // namespace
}  // namespace snake3::sim
