// SysfsDirectionPin against a directory shaped like /sys/class/gpio (export, gpioN/direction,
// gpioN/value), so the exact file protocol is checked without a board.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "snake3/hal/linux_direction_pin.hpp"

namespace snake3::hal {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::string s;
  std::FILE* f = std::fopen(p.c_str(), "rb");
  if (f == nullptr) return s;
  char buf[64];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  std::fclose(f);
  return s;
}

struct FakeSysfs : ::testing::Test {
  fs::path root;
  void SetUp() override {
    root = fs::temp_directory_path() /
           ("snake3-gpio-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root);
    fs::create_directories(root);
    std::ofstream(root / "export").close();
  }
  void TearDown() override { fs::remove_all(root); }
  void make_gpio(int n) {
    fs::create_directories(root / ("gpio" + std::to_string(n)));
    std::ofstream(root / ("gpio" + std::to_string(n)) / "direction").close();
    std::ofstream(root / ("gpio" + std::to_string(n)) / "value").close();
  }
};

TEST_F(FakeSysfs, OpenMakesTheLineAnOutputAndStartsInRx) {
  make_gpio(161);
  SysfsDirectionPin pin(161, true, root.string());
  ASSERT_TRUE(pin.open());
  EXPECT_EQ(slurp(root / "gpio161" / "direction"), "out");
  EXPECT_EQ(slurp(root / "gpio161" / "value"), "0");
  ASSERT_TRUE(pin.set(Direction::kTx));
  EXPECT_EQ(slurp(root / "gpio161" / "value"), "1");
  ASSERT_TRUE(pin.set(Direction::kRx));
  EXPECT_EQ(slurp(root / "gpio161" / "value"), "0");
}

TEST_F(FakeSysfs, AnActiveLowBufferInvertsTheLevel) {
  make_gpio(7);
  SysfsDirectionPin pin(7, false, root.string());
  ASSERT_TRUE(pin.open());
  EXPECT_EQ(slurp(root / "gpio7" / "value"), "1");
  ASSERT_TRUE(pin.set(Direction::kTx));
  EXPECT_EQ(slurp(root / "gpio7" / "value"), "0");
}

TEST_F(FakeSysfs, AnUnexportedLineIsExportedFirst) {
  SysfsDirectionPin pin(42, true, root.string());
  // The fake kernel does not create gpio42 on export: open fails, but export was written.
  EXPECT_EQ(pin.open().error(), PinError::kOpenFailed);
  EXPECT_EQ(slurp(root / "export"), "42");
  EXPECT_FALSE(pin.is_open());
}

TEST(SysfsDirectionPin, SetOnAClosedPinIsAnError) {
  SysfsDirectionPin pin(1, true, "/nonexistent-gpio-root");
  EXPECT_EQ(pin.set(Direction::kTx).error(), PinError::kIo);
  EXPECT_EQ(pin.open().error(), PinError::kOpenFailed);
}

}  // namespace
}  // namespace snake3::hal
