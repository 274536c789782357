// The AX-12 control table: consistent with itself and with the reference file.
#include <gtest/gtest.h>

#include "snake3/dxl/control_table.hpp"

namespace snake3::dxl {
namespace {

TEST(ControlTable, AddressesAscendWithoutOverlapAndStayInsideTheTable) {
  unsigned next_free = 0;
  for (const auto& r : kAx12Table) {
    EXPECT_GE(r.address, next_free) << r.name;
    EXPECT_TRUE(r.size == 1 || r.size == 2) << r.name;
    next_free = r.address + r.size;
  }
  EXPECT_LE(next_free, kAx12TableSize);
}

TEST(ControlTable, EepromIsZeroToEighteenRamFromTwentyFour) {
  for (const auto& r : kAx12Table) {
    if (r.area == Area::kEeprom) {
      EXPECT_LE(r.last_address(), 18) << r.name;
    } else {
      EXPECT_GE(r.address, 24) << r.name;
    }
  }
}

TEST(ControlTable, ReservedAndCalibrationAddressesHaveNoRegister) {
  for (int a : {10, 19, 20, 21, 22, 23, 45}) {
    EXPECT_EQ(find_register(static_cast<std::uint8_t>(a)), nullptr) << a;
  }
  EXPECT_EQ(find_register(std::uint8_t{31}), nullptr);  // high byte of Goal Position
}

TEST(ControlTable, DefaultsLieInsideTheirRanges) {
  for (const auto& r : kAx12Table) {
    EXPECT_LE(r.min, r.max) << r.name;
    if (r.has_default) {
      EXPECT_TRUE(r.in_range(r.default_value)) << r.name;
    }
    if (r.size == 1) {
      EXPECT_LE(r.max, 255) << r.name;
    }
  }
}

TEST(ControlTable, KeyFactsFromTheReference) {
  EXPECT_EQ(kModelNumber.default_value, kAx12ModelNumber);
  EXPECT_EQ(kGoalPosition.address, 30);
  EXPECT_EQ(kGoalPosition.max, 1023);
  EXPECT_EQ(kMovingSpeed.address, 32);
  EXPECT_EQ(kPresentPosition.address, 36);
  EXPECT_FALSE(kPresentPosition.writable());
  EXPECT_EQ(kStatusReturnLevel.address, 16);
  EXPECT_EQ(kStatusReturnLevel.default_value, 2);
  EXPECT_EQ(kReturnDelayTime.default_value, 250);
  EXPECT_EQ(kAlarmShutdown.default_value, 0x24);
  EXPECT_EQ(kCwComplianceSlope.min, 1);
  EXPECT_EQ(kPunch.min, 32);
  EXPECT_EQ(kLowestLimitVoltage.min, 50);
  EXPECT_EQ(kLock.address, 47);
}

TEST(ControlTable, LookUpByAddressAndByName) {
  ASSERT_NE(find_register(std::uint8_t{30}), nullptr);
  EXPECT_EQ(find_register(std::uint8_t{30})->name, "Goal Position");
  ASSERT_NE(find_register("Present Load"), nullptr);
  EXPECT_EQ(find_register("Present Load")->address, 40);
  EXPECT_EQ(find_register("No Such Register"), nullptr);
  static_assert(find_register(std::uint8_t{43})->size == 1);
}

}  // namespace
}  // namespace snake3::dxl
