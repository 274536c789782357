// LinuxSerialPort over a real pty pair (posix_openpt): data both ways, a read that waits out
// its deadline without burning CPU, every AX rate (termios constants, termios2 for the rest),
// and a vanished peer.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <string>
#include <vector>

#include "../../hal/src/posix/custom_baud.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/linux_serial_port.hpp"

namespace snake3::hal {
namespace {

using namespace std::chrono_literals;

// The master side of a pty; the test plays the far end of the wire on it.
struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) return;
    slave = ::ptsname(master);
  }
  ~Pty() { close_master(); }
  void close_master() {
    if (master >= 0) ::close(master);
    master = -1;
  }
  std::vector<std::uint8_t> read_master(std::size_t n) {
    std::vector<std::uint8_t> got;
    std::array<std::uint8_t, 256> buf{};
    for (int i = 0; i < 100 && got.size() < n; ++i) {
      const ssize_t r = ::read(master, buf.data(), buf.size());
      if (r > 0) got.insert(got.end(), buf.begin(), buf.begin() + r);
    }
    return got;
  }
};

Nanos cpu_time() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return std::chrono::seconds{u.ru_utime.tv_sec + u.ru_stime.tv_sec} +
         std::chrono::microseconds{u.ru_utime.tv_usec + u.ru_stime.tv_usec};
}

struct LinuxSerialPortTest : ::testing::Test {
  Pty pty;
  LinuxSerialPort port;
  LinuxClock clock;
  void SetUp() override {
    ASSERT_GE(pty.master, 0);
    ASSERT_TRUE(port.open(pty.slave, 1'000'000));
  }
};

TEST_F(LinuxSerialPortTest, BytesFlowBothWaysUnchanged) {
  // Raw mode: 0xFF, CR, LF, ^C and ^S pass untouched in both directions.
  const std::vector<std::uint8_t> out{0xFF, 0xFF, 0x01, 0x0D, 0x0A, 0x03, 0x13, 0x11, 0x00};
  auto w = port.write(out);
  ASSERT_TRUE(w);
  EXPECT_EQ(*w, out.size());
  ASSERT_TRUE(port.drain_output());
  EXPECT_EQ(pty.read_master(out.size()), out);

  ASSERT_EQ(::write(pty.master, out.data(), out.size()), static_cast<ssize_t>(out.size()));
  std::vector<std::uint8_t> in;
  std::array<std::uint8_t, 64> buf{};
  const Nanos deadline = clock.now() + 1s;
  while (in.size() < out.size()) {
    auto r = port.read(buf, deadline);
    ASSERT_TRUE(r);
    ASSERT_GT(*r, 0U) << "deadline passed with " << in.size() << " bytes";
    in.insert(in.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(*r));
  }
  EXPECT_EQ(in, out);
}

TEST_F(LinuxSerialPortTest, AReadWithNothingReturnsZeroAtTheDeadlineWithoutBurningCpu) {
  std::array<std::uint8_t, 16> buf{};
  const Nanos cpu0 = cpu_time();
  const Nanos t0 = clock.now();
  auto r = port.read(buf, t0 + 200ms);
  const Nanos waited = clock.now() - t0;
  const Nanos cpu = cpu_time() - cpu0;
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 0U);
  EXPECT_GE(waited, 200ms);
  EXPECT_LT(waited, 400ms);
  EXPECT_LT(cpu, 20ms) << "a blocked read must sleep, not poll";
}

TEST_F(LinuxSerialPortTest, ASubMillisecondDeadlineIsHonoured) {
  // The best of 20 waits (a loaded CI machine may preempt any single one): never early, and
  // not rounded up to poll()'s whole milliseconds.
  std::array<std::uint8_t, 16> buf{};
  Nanos best = 1s;
  for (int i = 0; i < 20; ++i) {
    const Nanos t0 = clock.now();
    auto r = port.read(buf, t0 + 300us);
    const Nanos waited = clock.now() - t0;
    ASSERT_TRUE(r);
    EXPECT_EQ(*r, 0U);
    EXPECT_GE(waited, 300us);
    best = std::min(best, waited);
  }
  EXPECT_LT(best, 1ms);
}

TEST_F(LinuxSerialPortTest, APastDeadlineStillReturnsBytesAlreadyThere) {
  const std::array<std::uint8_t, 3> b{1, 2, 3};
  ASSERT_EQ(::write(pty.master, b.data(), b.size()), 3);
  ::usleep(20'000);
  std::array<std::uint8_t, 16> buf{};
  auto r = port.read(buf, clock.now() - 1ms);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 3U);
}

TEST_F(LinuxSerialPortTest, FlushInputDropsWhatWasReceived) {
  const std::array<std::uint8_t, 3> b{1, 2, 3};
  ASSERT_EQ(::write(pty.master, b.data(), b.size()), 3);
  ::usleep(20'000);
  ASSERT_TRUE(port.flush_input());
  std::array<std::uint8_t, 16> buf{};
  auto r = port.read(buf, clock.now() + 20ms);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 0U);
}

// qemu-user 7.2 does not translate TCGETS2/TCSETS2: custom rates cannot be set under it.
bool under_qemu() {
  return std::getenv("SNAKE3_UNDER_QEMU") != nullptr;
}

TEST_F(LinuxSerialPortTest, EveryAxRateTermiosCanSetIsAccepted) {
  for (std::uint32_t b : {1'000'000U, 500'000U, 115'200U, 57'600U, 19'200U, 9'600U}) {
    EXPECT_TRUE(port.set_baud(b)) << b;
    EXPECT_EQ(port.baud(), b);
  }
  // Out of any UART's range: refused as a value, the old rate kept.
  for (std::uint32_t b : {0U, 49U, 4'000'001U, 10'000'000U}) {
    const auto s = port.set_baud(b);
    ASSERT_FALSE(s) << b;
    EXPECT_EQ(s.error(), SerialError::kBadBaud);
  }
  EXPECT_EQ(port.baud(), 9'600U);
  EXPECT_TRUE(LinuxSerialPort::supported_baud(1'000'000));
  EXPECT_TRUE(LinuxSerialPort::supported_baud(200'000));
  EXPECT_FALSE(LinuxSerialPort::supported_baud(5'000'000));
}

// The AX-12 rates without a termios B-constant go through termios2 (BOTHER): the tty then
// holds the number itself (read back with TCGETS2), and bytes still flow.
TEST_F(LinuxSerialPortTest, AxRatesWithoutATermiosConstantAreSetThroughTermios2) {
  if (under_qemu()) GTEST_SKIP() << "qemu-user 7.2 has no TCSETS2";
  for (std::uint32_t b : {400'000U, 250'000U, 200'000U, 117'647U}) {
    ASSERT_TRUE(port.set_baud(b)) << b;
    EXPECT_EQ(port.baud(), b);
    const int fd = ::open(pty.slave.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    ASSERT_GE(fd, 0);
    EXPECT_EQ(custom_baud::get(fd), b) << "the tty does not hold the rate";
    ::close(fd);
  }
  // Back to a constant rate, then bytes both ways at a custom one.
  ASSERT_TRUE(port.set_baud(1'000'000));
  ASSERT_TRUE(port.set_baud(200'000));
  const std::array<std::uint8_t, 4> out{0xFF, 0xFF, 0x01, 0x02};
  ASSERT_TRUE(port.write(out));
  EXPECT_EQ(pty.read_master(out.size()), std::vector<std::uint8_t>(out.begin(), out.end()));
  port.close();
  Pty other;
  ASSERT_TRUE(port.open(other.slave, 200'000));
  EXPECT_EQ(port.baud(), 200'000U);
}

TEST_F(LinuxSerialPortTest, ClosingTheMasterIsDisconnectedNeverAHang) {
  pty.close_master();
  std::array<std::uint8_t, 16> buf{};
  const Nanos t0 = clock.now();
  auto r = port.read(buf, t0 + 2s);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), SerialError::kDisconnected);
  EXPECT_LT(clock.now() - t0, 500ms);  // at once, not at the deadline
  // And it stays a clean error for every call after.
  const std::array<std::uint8_t, 1> one{0xFF};
  EXPECT_EQ(port.write(one).error(), SerialError::kDisconnected);
  EXPECT_EQ(port.read(buf, clock.now() + 1ms).error(), SerialError::kDisconnected);
  port.close();
  EXPECT_FALSE(port.is_open());
}

TEST(LinuxSerialPort, OpeningAMissingDeviceOrABadRateFailsAsAValue) {
  LinuxSerialPort port;
  auto s = port.open("/dev/does-not-exist-snake3", 1'000'000);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error(), SerialError::kOpenFailed);
  EXPECT_FALSE(port.is_open());
  Pty pty;
  s = port.open(pty.slave, 5'000'000);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error(), SerialError::kBadBaud);
  std::array<std::uint8_t, 4> buf{};
  EXPECT_EQ(port.read(buf, Nanos{0}).error(), SerialError::kNotOpen);
  EXPECT_EQ(port.write(buf).error(), SerialError::kNotOpen);
  EXPECT_EQ(port.flush_input().error(), SerialError::kNotOpen);
}

}  // namespace
}  // namespace snake3::hal
