// Every TTY backend of this build (TermiosPort always, LibSerialPort with libserial) over a real
// pty pair (posix_openpt), the same tests for each: data both ways, a read that waits out its
// deadline without burning CPU, every AX rate (termios constants, termios2 for the rest), a
// vanished peer; one owner per port (a second open is kBusy naming the holder's PID, also for a
// pty whose slave another program keeps open, as dxl-sim does); a path that is not a terminal
// refused as a value; the kind of link reported.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/ioctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include "../../hal/src/linux/custom_baud.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/termios_port.hpp"
#include "snake3/hal/tty_port.hpp"
#if defined(SNAKE3_HAVE_LIBSERIAL)
#include "snake3/hal/libserial_port.hpp"
#endif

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

#if defined(SNAKE3_HAVE_LIBSERIAL)
using Backends = ::testing::Types<TermiosPort, LibSerialPort>;
static_assert(std::is_same_v<TtyPort, LibSerialPort>);
#else
using Backends = ::testing::Types<TermiosPort>;
static_assert(std::is_same_v<TtyPort, TermiosPort>);
#endif

template <class Port>
struct TtyPortTest : ::testing::Test {
  Pty pty;
  Port port;
  LinuxClock clock;
  void SetUp() override {
    ASSERT_GE(pty.master, 0);
    ASSERT_TRUE(port.open(pty.slave, 1'000'000));
  }
};
TYPED_TEST_SUITE(TtyPortTest, Backends);

template <class Port>
struct TtyPortOpen : ::testing::Test {};
TYPED_TEST_SUITE(TtyPortOpen, Backends);

TYPED_TEST(TtyPortTest, BytesFlowBothWaysUnchanged) {
  // Raw mode: 0xFF, CR, LF, ^C and ^S pass untouched in both directions.
  const std::vector<std::uint8_t> out{0xFF, 0xFF, 0x01, 0x0D, 0x0A, 0x03, 0x13, 0x11, 0x00};
  auto w = this->port.write(out);
  ASSERT_TRUE(w);
  EXPECT_EQ(*w, out.size());
  ASSERT_TRUE(this->port.drain_output());
  EXPECT_EQ(this->pty.read_master(out.size()), out);

  ASSERT_EQ(::write(this->pty.master, out.data(), out.size()), static_cast<ssize_t>(out.size()));
  std::vector<std::uint8_t> in;
  std::array<std::uint8_t, 64> buf{};
  const Nanos deadline = this->clock.now() + 1s;
  while (in.size() < out.size()) {
    auto r = this->port.read(buf, deadline);
    ASSERT_TRUE(r);
    ASSERT_GT(*r, 0U) << "deadline passed with " << in.size() << " bytes";
    in.insert(in.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(*r));
  }
  EXPECT_EQ(in, out);
}

TYPED_TEST(TtyPortTest, AReadWithNothingReturnsZeroAtTheDeadlineWithoutBurningCpu) {
  std::array<std::uint8_t, 16> buf{};
  const Nanos cpu0 = cpu_time();
  const Nanos t0 = this->clock.now();
  auto r = this->port.read(buf, t0 + 200ms);
  const Nanos waited = this->clock.now() - t0;
  const Nanos cpu = cpu_time() - cpu0;
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 0U);
  EXPECT_GE(waited, 200ms);
  EXPECT_LT(waited, 400ms);
  EXPECT_LT(cpu, 20ms) << "a blocked read must sleep, not poll";
}

TYPED_TEST(TtyPortTest, ASubMillisecondDeadlineIsHonoured) {
  // The best of 20 waits (a loaded CI machine may preempt any single one): never early, and
  // not rounded up to poll()'s whole milliseconds.
  std::array<std::uint8_t, 16> buf{};
  Nanos best = 1s;
  for (int i = 0; i < 20; ++i) {
    const Nanos t0 = this->clock.now();
    auto r = this->port.read(buf, t0 + 300us);
    const Nanos waited = this->clock.now() - t0;
    ASSERT_TRUE(r);
    EXPECT_EQ(*r, 0U);
    EXPECT_GE(waited, 300us);
    best = std::min(best, waited);
  }
  EXPECT_LT(best, 1ms);
}

TYPED_TEST(TtyPortTest, APastDeadlineStillReturnsBytesAlreadyThere) {
  const std::array<std::uint8_t, 3> b{1, 2, 3};
  ASSERT_EQ(::write(this->pty.master, b.data(), b.size()), 3);
  ::usleep(20'000);
  std::array<std::uint8_t, 16> buf{};
  auto r = this->port.read(buf, this->clock.now() - 1ms);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 3U);
}

TYPED_TEST(TtyPortTest, FlushInputDropsWhatWasReceived) {
  const std::array<std::uint8_t, 3> b{1, 2, 3};
  ASSERT_EQ(::write(this->pty.master, b.data(), b.size()), 3);
  ::usleep(20'000);
  ASSERT_TRUE(this->port.flush_input());
  std::array<std::uint8_t, 16> buf{};
  auto r = this->port.read(buf, this->clock.now() + 20ms);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 0U);
}

// qemu-user 7.2 does not translate TCGETS2/TCSETS2: custom rates cannot be set under it.
bool under_qemu() {
  return std::getenv("SNAKE3_UNDER_QEMU") != nullptr;
}

TYPED_TEST(TtyPortTest, EveryAxRateTermiosCanSetIsAccepted) {
  for (std::uint32_t b : {1'000'000U, 500'000U, 115'200U, 57'600U, 19'200U, 9'600U}) {
    EXPECT_TRUE(this->port.set_baud(b)) << b;
    EXPECT_EQ(this->port.baud(), b);
  }
  // Out of any UART's range: refused as a value, the old rate kept.
  for (std::uint32_t b : {0U, 49U, 4'000'001U, 10'000'000U}) {
    const auto s = this->port.set_baud(b);
    ASSERT_FALSE(s) << b;
    EXPECT_EQ(s.error(), SerialError::kBadBaud);
  }
  EXPECT_EQ(this->port.baud(), 9'600U);
  EXPECT_TRUE(TypeParam::supported_baud(1'000'000));
  EXPECT_TRUE(TypeParam::supported_baud(200'000));
  EXPECT_FALSE(TypeParam::supported_baud(5'000'000));
}

// The AX-12 rates without a termios B-constant go through termios2 (BOTHER): the tty then
// holds the number itself (read back with TCGETS2), and bytes still flow.
TYPED_TEST(TtyPortTest, AxRatesWithoutATermiosConstantAreSetThroughTermios2) {
  if (under_qemu()) GTEST_SKIP() << "qemu-user 7.2 has no TCSETS2";
  for (std::uint32_t b : {400'000U, 250'000U, 200'000U, 117'647U}) {
    ASSERT_TRUE(this->port.set_baud(b)) << b;
    EXPECT_EQ(this->port.baud(), b);
    const int fd = ::open(this->pty.slave.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    ASSERT_GE(fd, 0);
    EXPECT_EQ(custom_baud::get(fd), b) << "the tty does not hold the rate";
    ::close(fd);
  }
  // Back to a constant rate, then bytes both ways at a custom one.
  ASSERT_TRUE(this->port.set_baud(1'000'000));
  ASSERT_TRUE(this->port.set_baud(200'000));
  const std::array<std::uint8_t, 4> out{0xFF, 0xFF, 0x01, 0x02};
  ASSERT_TRUE(this->port.write(out));
  EXPECT_EQ(this->pty.read_master(out.size()), std::vector<std::uint8_t>(out.begin(), out.end()));
  this->port.close();
  Pty other;
  ASSERT_TRUE(this->port.open(other.slave, 200'000));
  EXPECT_EQ(this->port.baud(), 200'000U);
}

TYPED_TEST(TtyPortTest, ClosingTheMasterIsDisconnectedNeverAHang) {
  this->pty.close_master();
  std::array<std::uint8_t, 16> buf{};
  const Nanos t0 = this->clock.now();
  auto r = this->port.read(buf, t0 + 2s);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), SerialError::kDisconnected);
  EXPECT_LT(this->clock.now() - t0, 500ms);  // at once, not at the deadline
  // And it stays a clean error for every call after.
  const std::array<std::uint8_t, 1> one{0xFF};
  EXPECT_EQ(this->port.write(one).error(), SerialError::kDisconnected);
  EXPECT_EQ(this->port.read(buf, this->clock.now() + 1ms).error(), SerialError::kDisconnected);
  this->port.close();
  EXPECT_FALSE(this->port.is_open());
}

TYPED_TEST(TtyPortOpen, OpeningAMissingDeviceOrABadRateFailsAsAValue) {
  TypeParam port;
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

// /dev/null, a regular file and a directory: kNotATerminal with a message naming the path,
// never an exception or an abort, and the port stays closed.
TYPED_TEST(TtyPortOpen, APathThatIsNotATerminalIsRefusedAsAValue) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("snake3-not-a-tty-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "plain";
  std::ofstream(file) << "not a tty\n";
  for (const std::string& path : {std::string("/dev/null"), file.string(), dir.string()}) {
    TypeParam port;
    const auto s = port.open(path, 1'000'000);
    ASSERT_FALSE(s) << path;
    EXPECT_EQ(s.error(), SerialError::kNotATerminal) << path;
    EXPECT_NE(port.open_error().find(path + " is not a terminal"), std::string::npos)
        << port.open_error();
    EXPECT_FALSE(port.is_open());
    std::array<std::uint8_t, 4> buf{};
    EXPECT_EQ(port.read(buf, Nanos{0}).error(), SerialError::kNotOpen);
  }
  fs::remove_all(dir);
}

// One owner: a second open of a held port (by either backend) is kBusy and names the holder
// (this process); once the first closes, the port opens again.
TYPED_TEST(TtyPortOpen, ASecondOpenOfAHeldPortIsBusyAndNamesTheHolder) {
  Pty pty;
  ASSERT_GE(pty.master, 0);
  TypeParam first;
  ASSERT_TRUE(first.open(pty.slave, 1'000'000));
  TypeParam second;
  TermiosPort other_backend;
  for (SerialPort* p :
       {static_cast<SerialPort*>(&second), static_cast<SerialPort*>(&other_backend)}) {
    const auto s = p->open(pty.slave, 1'000'000);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error(), SerialError::kBusy);
    EXPECT_NE(p->open_error().find("port busy (held by PID " + std::to_string(::getpid()) + ")"),
              std::string::npos)
        << p->open_error();
    EXPECT_FALSE(p->is_open());
  }
  // The holder is unaffected.
  const std::array<std::uint8_t, 2> out{0xFF, 0xFF};
  ASSERT_TRUE(first.write(out));
  EXPECT_EQ(pty.read_master(out.size()), std::vector<std::uint8_t>(out.begin(), out.end()));
  first.close();
  EXPECT_TRUE(second.open(pty.slave, 1'000'000));
}

// dxl-sim holds the master and keeps the slave open (unlocked): the exclusive open of the
// slave works, takes TIOCEXCL while open and gives it back on close (the tty outlives the
// port), and reports a pseudo-terminal, through a symlink (dxl-sim --link) too.
TYPED_TEST(TtyPortOpen, APtyHeldOpenByItsMastersOwnerOpensAndIsReportedAsAPty) {
  Pty pty;
  ASSERT_GE(pty.master, 0);
  const int keeper = ::open(pty.slave.c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(keeper, 0);
  namespace fs = std::filesystem;
  const fs::path link =
      fs::temp_directory_path() / ("snake3-pty-link-" + std::to_string(::getpid()));
  fs::remove(link);
  fs::create_symlink(pty.slave, link);
  for (const std::string& path : {pty.slave, link.string()}) {
    TypeParam port;
    ASSERT_TRUE(port.open(path, 1'000'000)) << path << ": " << port.open_error();
    EXPECT_EQ(port.info().kind, PortKind::kPseudoTerminal);
    EXPECT_EQ(port.info().extra_latency, Nanos{0});
    EXPECT_NE(port.info().note.find("scheduler"), std::string::npos) << port.info().note;
    int excl = 0;
    if (::ioctl(keeper, TIOCGEXCL, &excl) != 0) {
      // qemu-arm's user-mode emulation has no TIOCGEXCL: the flag cannot be read back there
      // (the open above and the second-open refusals are still checked).
      port.close();
      fs::remove(link);
      ::close(keeper);
      GTEST_SKIP() << "TIOCGEXCL cannot be queried here: " << std::strerror(errno);
    }
    EXPECT_EQ(excl, 1);
    port.close();
    ASSERT_EQ(::ioctl(keeper, TIOCGEXCL, &excl), 0);
    EXPECT_EQ(excl, 0) << "TIOCEXCL left set on a tty another program keeps open";
  }
  fs::remove(link);
  ::close(keeper);
}

}  // namespace
}  // namespace snake3::hal
