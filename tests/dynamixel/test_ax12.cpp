// The typed AX-12 view: sizes and byte order from the table, range checks before sending.
#include <gtest/gtest.h>

#include "fake_port.hpp"
#include "snake3/dxl/ax12.hpp"

namespace snake3::dxl {
namespace {

using testing::Bytes;
using testing::FakeClock;
using testing::ScriptedPort;

struct Ax12Test : ::testing::Test {
  FakeClock clock;
  ScriptedPort port{clock};
  hal::NoDirectionPin pin;
  Bus bus{port, clock, pin, BusOptions{}};
  Ax12 servo{bus, 1};
};

TEST_F(Ax12Test, ReadsATwoByteRegisterLittleEndian) {
  // Present Position = 0x01F4 = 500
  port.then_bytes({0xFF, 0xFF, 0x01, 0x04, 0x00, 0xF4, 0x01, 0x05});
  const auto r = servo.read(kPresentPosition);
  ASSERT_TRUE(r) << to_string(r.error());
  EXPECT_EQ(r->value, 500);
  EXPECT_EQ(port.writes.at(0), (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x24, 0x02, 0xD2}));
}

TEST_F(Ax12Test, AReadKeepsTheErrorBitsOfItsReply) {
  port.then_bytes({0xFF, 0xFF, 0x01, 0x03, 0x04, 0x48, 0xAF});  // 72 degC with Overheating
  const auto r = servo.read(kPresentTemperature);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->value, 72);
  EXPECT_TRUE(r->error.overheating());
}

TEST_F(Ax12Test, WritesTheRightNumberOfBytes) {
  port.then_bytes({0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC});
  ASSERT_TRUE(servo.write(kGoalPosition, 500));
  EXPECT_EQ(port.writes.at(0), (Bytes{0xFF, 0xFF, 0x01, 0x05, 0x03, 0x1E, 0xF4, 0x01, 0xE3}));
  port.then_bytes({0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC});
  ASSERT_TRUE(servo.write(kTorqueEnable, 1));
  EXPECT_EQ(port.writes.at(1), (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x03, 0x18, 0x01, 0xDE}));
  port.then_bytes({0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC});
  ASSERT_TRUE(servo.reg_write(kGoalPosition, 500));
  EXPECT_EQ(port.writes.at(2), (Bytes{0xFF, 0xFF, 0x01, 0x05, 0x04, 0x1E, 0xF4, 0x01, 0xE2}));
}

TEST_F(Ax12Test, OutOfRangeAndReadOnlyWritesAreRefusedBeforeSending) {
  EXPECT_EQ(servo.write(kGoalPosition, 1024).error(), BusError::kRefused);
  EXPECT_EQ(servo.write(kStatusReturnLevel, 3).error(), BusError::kRefused);
  EXPECT_EQ(servo.write(kCwComplianceSlope, 0).error(), BusError::kRefused);
  EXPECT_EQ(servo.write(kPunch, 31).error(), BusError::kRefused);
  EXPECT_EQ(servo.write(kId, 254).error(), BusError::kRefused);
  EXPECT_EQ(servo.write(kPresentPosition, 10).error(), BusError::kRefused);
  EXPECT_EQ(servo.reg_write(kModelNumber, 12).error(), BusError::kRefused);
  EXPECT_TRUE(port.writes.empty());
}

TEST_F(Ax12Test, IsAx12ChecksTheModelNumber) {
  port.then_bytes({0xFF, 0xFF, 0x01, 0x04, 0x00, 0x0C, 0x00, 0xEE});
  auto r = servo.is_ax12();
  ASSERT_TRUE(r);
  EXPECT_TRUE(*r);
  port.then_bytes({0xFF, 0xFF, 0x01, 0x04, 0x00, 0x12, 0x00, 0xE8});  // 18: an AX-18
  r = servo.is_ax12();
  ASSERT_TRUE(r);
  EXPECT_FALSE(*r);
}

}  // namespace
}  // namespace snake3::dxl
