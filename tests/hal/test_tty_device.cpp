// What the TTY backends find out about a device, against fake sysfs and procfs trees in a
// temporary directory: a USB adapter's latency timer (lowered to 1 ms when writable, else
// reported as extra latency with how to lower it), the kind of link from the device's name and
// its sysfs device, and the PID holding a port's lock.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "snake3/hal/tty_device.hpp"

namespace snake3::hal::tty {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

struct FakeSystem : ::testing::Test {
  fs::path root;
  SystemPaths sys;
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root = fs::temp_directory_path() /
           ("snake3-sys-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(root);
    fs::create_directories(root / "sys");
    fs::create_directories(root / "proc");
    sys.sysfs = (root / "sys").string();
    sys.proc = (root / "proc").string();
  }
  void TearDown() override { fs::remove_all(root); }

  // <sysfs>/bus/usb-serial/devices/<tty>/latency_timer holding `ms`.
  fs::path latency_timer(const std::string& tty, const std::string& ms) {
    const fs::path dir = root / "sys/bus/usb-serial/devices" / tty;
    fs::create_directories(dir);
    std::ofstream(dir / "latency_timer") << ms << "\n";
    return dir / "latency_timer";
  }
  static long read_ms(const fs::path& p) {
    long v = -1;
    std::ifstream(p) >> v;
    return v;
  }
  // <sysfs>/class/tty/<tty>/device -> <sysfs>/devices/<device>
  void tty_device(const std::string& tty, const std::string& device) {
    const fs::path target = root / "sys/devices" / device;
    fs::create_directories(target);
    fs::create_directories(root / "sys/class/tty" / tty);
    fs::create_directory_symlink(target, root / "sys/class/tty" / tty / "device");
  }
};

TEST_F(FakeSystem, AnFtdiLatencyTimerAbove1MsIsLoweredAndSaysSo) {
  const auto file = latency_timer("ttyUSB0", "16");
  const PortInfo info = usb_adapter_info("ttyUSB0", sys);
  EXPECT_EQ(info.kind, PortKind::kUsbSerial);
  EXPECT_EQ(read_ms(file), 1) << "the timer was not lowered";
  EXPECT_EQ(info.extra_latency, 1ms);  // what the adapter still holds a reply
  EXPECT_NE(info.note.find("lowered from 16 ms to 1 ms"), std::string::npos) << info.note;
  EXPECT_NE(info.note.find(file.string()), std::string::npos) << info.note;
}

TEST_F(FakeSystem, ALatencyTimerAlreadyAt1MsIsLeftAlone) {
  const auto file = latency_timer("ttyUSB3", "1");
  const auto before = fs::last_write_time(file);
  const PortInfo info = usb_adapter_info("ttyUSB3", sys);
  EXPECT_EQ(info.extra_latency, 1ms);
  EXPECT_EQ(read_ms(file), 1);
  EXPECT_EQ(fs::last_write_time(file), before);
  EXPECT_EQ(info.note.find("lowered"), std::string::npos) << info.note;
}

// A timer that cannot be lowered goes into the reply deadline, and the note says how to lower
// it. The file no one may write, root included (root ignores the mode bits of an ordinary
// file): a read-only sysctl holding a number, behind the latency timer's name.
TEST_F(FakeSystem, ALatencyTimerThatCannotBeLoweredIsAddedAndExplained) {
  const fs::path sysctl = "/proc/sys/kernel/cap_last_cap";
  long held = -1;
  std::ifstream(sysctl) >> held;
  ASSERT_GT(held, 1) << "needs " << sysctl << " (a read-only number)";
  const fs::path dir = root / "sys/bus/usb-serial/devices/ttyUSB1";
  fs::create_directories(dir);
  fs::create_symlink(sysctl, dir / "latency_timer");
  const PortInfo info = usb_adapter_info("ttyUSB1", sys);
  EXPECT_EQ(info.kind, PortKind::kUsbSerial);
  EXPECT_EQ(info.extra_latency, std::chrono::milliseconds{held});
  EXPECT_NE(info.note.find("not writable"), std::string::npos) << info.note;
  EXPECT_NE(info.note.find("echo 1 > " + (dir / "latency_timer").string()), std::string::npos)
      << info.note;
  EXPECT_NE(info.note.find("99-snake3-serial.rules"), std::string::npos) << info.note;
}

TEST_F(FakeSystem, AnAdapterWithoutALatencyTimerAddsNothing) {
  const PortInfo acm = usb_adapter_info("ttyACM0", sys);
  EXPECT_EQ(acm.kind, PortKind::kUsbSerial);
  EXPECT_EQ(acm.extra_latency, 0ms);
  EXPECT_NE(acm.note.find("CDC-ACM"), std::string::npos) << acm.note;
  const PortInfo other = usb_adapter_info("ttyUSB7", sys);
  EXPECT_EQ(other.extra_latency, 0ms);
  EXPECT_NE(other.note.find("no latency timer"), std::string::npos) << other.note;
}

TEST_F(FakeSystem, TheKindComesFromTheNameOrTheSysfsDevice) {
  EXPECT_EQ(classify_device("/dev/ttyUSB0", sys), PortKind::kUsbSerial);
  EXPECT_EQ(classify_device("/dev/ttyACM1", sys), PortKind::kUsbSerial);
  EXPECT_EQ(classify_device("/dev/ttySAC1", sys), PortKind::kNativeUart);
  EXPECT_EQ(classify_device("/dev/ttyS0", sys), PortKind::kNativeUart);
  EXPECT_EQ(classify_device("/dev/ttyAMA0", sys), PortKind::kNativeUart);
  EXPECT_EQ(classify_device("/dev/tty1", sys), PortKind::kOtherTerminal);
  // A USB adapter under a name of its own driver, known by where its device sits.
  tty_device("ttyXRUSB0", "pci0000:00/0000:00:14.0/usb1/1-2/1-2:1.0");
  EXPECT_EQ(classify_device("/dev/ttyXRUSB0", sys), PortKind::kUsbSerial);
  // A UART of a driver with an unknown name: a platform device.
  tty_device("ttyFOO0", "platform/50000000.serial");
  EXPECT_EQ(classify_device("/dev/ttyFOO0", sys), PortKind::kNativeUart);
  // A ttyS whose device is on USB is still a USB adapter.
  tty_device("ttyS9", "pci0000:00/usb2/2-1/2-1:1.0");
  EXPECT_EQ(classify_device("/dev/ttyS9", sys), PortKind::kUsbSerial);
}

TEST_F(FakeSystem, TheHolderOfALockIsReadFromProcLocksByDeviceAndInode) {
  const fs::path dev = root / "device";
  std::ofstream(dev) << "";
  struct stat st {};
  ASSERT_EQ(::stat(dev.c_str(), &st), 0);
  EXPECT_EQ(lock_holder(dev.string(), sys), 0);  // no locks file
  char key[64];
  std::snprintf(key, sizeof key, "%02x:%02x:%lu", major(st.st_dev), minor(st.st_dev),
                static_cast<unsigned long>(st.st_ino));
  std::ofstream(root / "proc/locks") << "1: POSIX  ADVISORY  WRITE 11 00:01:2 0 EOF\n"
                                     << "2: FLOCK  ADVISORY  WRITE 4242 " << key << " 0 EOF\n";
  EXPECT_EQ(lock_holder(dev.string(), sys), 4242);
}

TEST(LockHolder, TheRealProcLocksNamesThisProcess) {
  const fs::path file = fs::temp_directory_path() / ("snake3-lock-" + std::to_string(::getpid()));
  std::ofstream(file) << "";
  const int fd = ::open(file.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  EXPECT_EQ(lock_holder(file.string(), SystemPaths{}), 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  EXPECT_EQ(lock_holder(file.string(), SystemPaths{}), ::getpid());
  ::close(fd);
  EXPECT_EQ(lock_holder(file.string(), SystemPaths{}), 0);
  fs::remove(file);
}

}  // namespace
}  // namespace snake3::hal::tty
