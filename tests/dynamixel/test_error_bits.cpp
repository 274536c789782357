// The error byte: seven named bits, all reported.
#include <gtest/gtest.h>

#include "snake3/dxl/error_bits.hpp"

namespace snake3::dxl {
namespace {

TEST(ErrorBits, EachBitHasItsName) {
  EXPECT_TRUE(ErrorBits{0x01}.input_voltage());
  EXPECT_TRUE(ErrorBits{0x02}.angle_limit());
  EXPECT_TRUE(ErrorBits{0x04}.overheating());
  EXPECT_TRUE(ErrorBits{0x08}.range());
  EXPECT_TRUE(ErrorBits{0x10}.checksum());
  EXPECT_TRUE(ErrorBits{0x20}.overload());
  EXPECT_TRUE(ErrorBits{0x40}.instruction());
  EXPECT_TRUE(ErrorBits{0x80}.undefined_bit());
  const ErrorBits one{0x20};
  EXPECT_FALSE(one.overheating() || one.input_voltage() || one.instruction());
}

TEST(ErrorBits, ToStringListsEverySetBitNotJustTheFirst) {
  EXPECT_EQ(ErrorBits{0x00}.to_string(), "none");
  EXPECT_EQ(ErrorBits{0x24}.to_string(), "overheating, overload");
  EXPECT_EQ(ErrorBits{0x7F}.to_string(),
            "input voltage, angle limit, overheating, range, checksum, overload, instruction");
  EXPECT_FALSE(ErrorBits{0}.any());
  EXPECT_TRUE(ErrorBits{0x08}.any());
}

}  // namespace
}  // namespace snake3::dxl
