// dxl-sim over its pseudo-terminal: started as a subprocess, spoken to with plain termios.
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "../support/subprocess.hpp"
#include "pty_port.hpp"
#include "raw_master.hpp"

namespace snake3::sim::test {
namespace {

using namespace std::chrono_literals;

Bytes tx(PtyPort& port, MonoClock& clock, const Bytes& b,
         std::chrono::microseconds timeout = 100ms) {
  return transact(port, clock, b, timeout);
}

std::string temp_path(const char* stem) {
  return std::string("/tmp/") + stem + "." + std::to_string(getpid());
}

TEST(DxlSim, PrintsTheSlavePathServesAndExitsCleanlyRemovingItsLink) {
  const std::string link = temp_path("dxl-sim-link");
  DxlSim sim({"--ids", "1-3", "--link", link});
  ASSERT_EQ(sim.path().rfind("/dev/pts/", 0), 0U) << sim.path();
  char target[256] = {};
  ASSERT_GT(readlink(link.c_str(), target, sizeof target - 1), 0);
  EXPECT_EQ(std::string(target), sim.path());

  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(link, 1'000'000));
  EXPECT_EQ(tx(port, clock, hex("FF FF 01 02 01 FB")), hex("FF FF 01 02 00 FC"));
  EXPECT_EQ(tx(port, clock, hex("FF FF 01 04 02 2B 01 CC")), hex("FF FF 01 03 00 20 DB"));
  EXPECT_TRUE(tx(port, clock, packet(4, 0x01), 50ms).empty());  // not on the chain
  EXPECT_TRUE(tx(port, clock, packet(0xFE, 0x01), 50ms).empty());
  EXPECT_EQ(tx(port, clock, packet(3, 0x01)), hex("FF FF 03 02 00 FA"));
  EXPECT_EQ(sim.stop(), 0);
  struct stat st {};
  EXPECT_NE(lstat(link.c_str(), &st), 0);
}

TEST(DxlSim, NeverEchoesUnlessAsked) {
  DxlSim sim({"--ids", "1"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  ASSERT_TRUE(port.write(packet(0xFE, 0x03, {25, 1})));
  std::uint8_t buf[16];
  EXPECT_EQ(port.read(buf, clock.now() + 50ms).value_or(99), 0U);
  EXPECT_EQ(sim.stop(), 0);
}

TEST(DxlSim, EchoSendsTheInstructionBackFirst) {
  DxlSim sim({"--ids", "1", "--echo"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  const Bytes ping = hex("FF FF 01 02 01 FB");
  ASSERT_TRUE(port.write(ping));
  Bytes got;
  std::uint8_t buf[32];
  const auto deadline = clock.now() + 200ms;
  while (got.size() < 12) {
    auto r = port.read(buf, deadline);
    if (!r || *r == 0) break;
    got.insert(got.end(), buf, buf + *r);
  }
  EXPECT_EQ(got, hex("FF FF 01 02 01 FB FF FF 01 02 00 FC"));
  EXPECT_EQ(sim.stop(), 0);
}

TEST(DxlSim, WireTimingHoldsTheReplyForItsReturnDelay) {
  DxlSim sim({"--ids", "1", "--wire-timing", "--baud", "207"});  // 9615 bps: 1.04 ms a byte
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 9600));
  const auto t0 = clock.now();
  EXPECT_EQ(tx(port, clock, hex("FF FF 01 02 01 FB"), 200ms), hex("FF FF 01 02 00 FC"));
  // 500 µs return delay + 6 bytes at 9615 bps (6.24 ms) at least.
  EXPECT_GE(clock.now() - t0, 6700us);
  EXPECT_EQ(sim.stop(), 0);
}

TEST(DxlSim, ServoWhoseBaudNoLongerMatchesGoesSilent) {
  DxlSim sim({"--ids", "1-2"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  EXPECT_EQ(tx(port, clock, packet(2, 0x03, {4, 34})), hex("FF FF 02 02 00 FB"));
  EXPECT_TRUE(tx(port, clock, packet(2, 0x01), 50ms).empty());
  EXPECT_EQ(tx(port, clock, packet(1, 0x01)), hex("FF FF 01 02 00 FC"));
  EXPECT_EQ(sim.stop(), 0);
}

TEST(DxlSim, LogsEveryPacketDecodedOneLineEach) {
  const std::string log = temp_path("dxl-sim-log");
  {
    DxlSim sim({"--ids", "1", "--log", log});
    MonoClock clock;
    PtyPort port(clock);
    ASSERT_TRUE(port.open(sim.path(), 1'000'000));
    tx(port, clock, hex("FF FF 01 04 02 2B 01 CC"));
    EXPECT_EQ(sim.stop(), 0);
  }
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_NE(text.find("in  FF FF 01 04 02 2B 01 CC"), std::string::npos) << text;
  EXPECT_NE(text.find("READ id=1 addr=43 n=1"), std::string::npos) << text;
  EXPECT_NE(text.find("out FF FF 01 03 00 20 DB"), std::string::npos) << text;
  unlink(log.c_str());
}

TEST(DxlSim, SilentAtATime) {
  DxlSim sim({"--ids", "1", "--silent", "1@0.3"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  EXPECT_EQ(tx(port, clock, packet(1, 0x01)), hex("FF FF 01 02 00 FC"));
  clock.sleep_until(clock.now() + 400ms);
  EXPECT_TRUE(tx(port, clock, packet(1, 0x01), 50ms).empty());
  EXPECT_EQ(sim.stop(), 0);
}

TEST(DxlSim, AlarmAtATimeShowsInTheErrorByte) {
  DxlSim sim({"--ids", "1", "--alarm", "1:voltage@0.1"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  clock.sleep_until(clock.now() + 200ms);
  EXPECT_EQ(tx(port, clock, packet(1, 0x01)), hex("FF FF 01 02 01 FB"));
  EXPECT_EQ(sim.stop(), 0);
}

TEST(DxlSim, DropEverythingWithProbabilityOne) {
  DxlSim sim({"--ids", "1", "--drop", "1"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  EXPECT_TRUE(tx(port, clock, packet(1, 0x01), 50ms).empty());
  EXPECT_EQ(sim.stop(), 0);
}

TEST(DxlSim, VanishClosesThePty) {
  DxlSim sim({"--ids", "1", "--vanish-at", "0.2"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  EXPECT_EQ(tx(port, clock, packet(1, 0x01)), hex("FF FF 01 02 00 FC"));
  clock.sleep_until(clock.now() + 300ms);
  std::uint8_t buf[8];
  auto r = port.read(buf, clock.now() + 100ms);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error(), hal::SerialError::kDisconnected);
  EXPECT_EQ(sim.stop(), 0);
}

// --torque-off-at / --brownout-at: the servo answers READ Torque Enable with 0 after T (the
// firmware's supervision reads exactly this); a brown-out also resets the LED written before.
TEST(DxlSim, TorqueOffAndBrownoutAtATime) {
  DxlSim sim({"--ids", "1-3", "--torque-off-at", "2@0.3", "--brownout-at", "3:0.3"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  ASSERT_TRUE(port.write(packet(0xFE, 0x03, {25, 1})));  // LED on (broadcast: no reply)
  ASSERT_TRUE(port.write(packet(0xFE, 0x03, {24, 1})));  // torque on
  clock.sleep_until(clock.now() + 20ms);
  EXPECT_EQ(tx(port, clock, packet(2, 0x02, {24, 2})), hex("FF FF 02 04 00 01 01 F7"));
  EXPECT_EQ(tx(port, clock, packet(3, 0x02, {24, 2})), hex("FF FF 03 04 00 01 01 F6"));
  clock.sleep_until(clock.now() + 400ms);
  EXPECT_EQ(tx(port, clock, packet(1, 0x02, {24, 2})), hex("FF FF 01 04 00 01 01 F8"));
  EXPECT_EQ(tx(port, clock, packet(2, 0x02, {24, 2})), hex("FF FF 02 04 00 00 01 F8"));
  EXPECT_EQ(tx(port, clock, packet(3, 0x02, {24, 2})), hex("FF FF 03 04 00 00 00 F8"));
  EXPECT_EQ(sim.stop(), 0);
}

TEST(DxlSim, ConfigFileDescribesTheChain) {
  const std::string cfg = temp_path("dxl-sim-chain") + ".yaml";
  {
    std::ofstream out(cfg);
    out << "ids: 1-2\nservos:\n  - {id: 5, registers: {present_temperature: 41}}\n";
  }
  DxlSim sim({"--config", cfg});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_TRUE(port.open(sim.path(), 1'000'000));
  EXPECT_EQ(tx(port, clock, packet(5, 0x02, {43, 1})), hex("FF FF 05 03 00 29 CE"));
  EXPECT_EQ(tx(port, clock, packet(2, 0x01)), hex("FF FF 02 02 00 FB"));
  EXPECT_EQ(sim.stop(), 0);
  unlink(cfg.c_str());
}

// Whether this process may ask for SCHED_FIFO (root or CAP_SYS_NICE), tried in a child.
bool may_use_fifo() {
  const pid_t pid = fork();
  if (pid == 0) {
    sched_param sp{};
    sp.sched_priority = 1;
    _exit(sched_setscheduler(0, SCHED_FIFO, &sp) == 0 ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(DxlSim, AsksForRealTimePriorityAndLogsWhatItGot) {
  const bool fifo = may_use_fifo();
  const std::string log = temp_path("dxl-sim-rt-log");
  {
    DxlSim sim({"--ids", "1", "--rt-priority", "30", "--log", log});
    ASSERT_FALSE(sim.path().empty());
    EXPECT_EQ(sched_getscheduler(sim.pid()), fifo ? SCHED_FIFO : SCHED_OTHER);
    sched_param sp{};
    ASSERT_EQ(sched_getparam(sim.pid(), &sp), 0);
    EXPECT_EQ(sp.sched_priority, fifo ? 30 : 0);
    EXPECT_EQ(sim.stop(), 0);
  }
  const std::string text = read_file(log);
  EXPECT_NE(text.find(fifo ? "realtime: SCHED_FIFO priority 30\n"
                           : "realtime: SCHED_FIFO priority 30 refused ("),
            std::string::npos)
      << text;
  unlink(log.c_str());

  // --rt-priority 0: asks nothing.
  {
    DxlSim sim({"--ids", "1", "--rt-priority", "0", "--log", log});
    ASSERT_FALSE(sim.path().empty());
    EXPECT_EQ(sched_getscheduler(sim.pid()), SCHED_OTHER);
    EXPECT_EQ(sim.stop(), 0);
  }
  EXPECT_NE(read_file(log).find("realtime: normal priority (--rt-priority 0)"), std::string::npos);
  unlink(log.c_str());
}

TEST(DxlSim, BadOptionsAreUsageErrors) {
  DxlSim sim({"--drop", "2"});
  EXPECT_TRUE(sim.path().empty());
  EXPECT_EQ(sim.stop(), 2);
}

// Every usage error exits 2 before a pty is opened (nothing on stdout) and names the flag.
TEST(DxlSim, EveryUsageErrorExits2WithAMessageNamingTheFlag) {
  struct Case {
    std::vector<std::string> args;
    std::string names;  // what the message must mention
  };
  const Case cases[] = {
      {{"--no-such-flag"}, "--no-such-flag"},
      {{"--seed", "abc"}, "--seed"},
      {{"--seed", "-1"}, "--seed"},
      {{"--seed", "1.5"}, "--seed"},
      {{"--ids"}, "--ids"},  // missing value
      {{"--ids", "1-x"}, "--ids"},
      {{"--drop", "2"}, "--drop"},  // not a probability
      {{"--drop", "nan"}, "--drop"},
      {{"--corrupt", "-0.1"}, "--corrupt"},
      {{"--delay-us", "5ms"}, "--delay-us"},
      {{"--master-baud", "0"}, "--master-baud"},
      {{"--baud", "300000"}, "--baud"},   // no AX-12 rate within 3 %
      {{"--silent", "3"}, "--silent"},    // ID@T expected
      {{"--stuck", "300@1"}, "--stuck"},  // not a servo ID
      {{"--alarm", "2:melt@1"}, "--alarm"},
      {{"--vanish-at", "-1"}, "--vanish-at"},
      {{"--vanish-at", "inf"}, "--vanish-at"},
      {{"--torque-off-at", "2"}, "--torque-off-at"},
      {{"--brownout-at", "x@1"}, "--brownout-at"},
      {{"--brownout-at", "1@-2"}, "--brownout-at"},
      {{"--rt-priority", "100"}, "--rt-priority"},
      {{"--rt-priority", "-1"}, "--rt-priority"},
      {{"stray"}, "stray"},  // no positional arguments
  };
  for (const auto& c : cases) {
    const auto r = snake3::test::run_program(DXL_SIM_PATH, c.args);
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, 2) << joined << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << joined << ": printed " << r.out;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << joined << ": " << r.err;
  }
}

TEST(DxlSim, HelpListsEveryFlagAndExits0) {
  const auto r = snake3::test::run_program(DXL_SIM_PATH, {"--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* flag : {"--ids",
                           "--baud",
                           "--master-baud",
                           "--config",
                           "--physics",
                           "--link",
                           "--echo",
                           "--wire-timing",
                           "--log",
                           "--seed",
                           "--drop",
                           "--corrupt",
                           "--corrupt-replies",
                           "--delay-us",
                           "--silent",
                           "--stuck",
                           "--alarm",
                           "--vanish-at",
                           "--torque-off-at",
                           "--brownout-at",
                           "--rt-priority",
                           "--follow-line-rate"}) {
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag << " missing from\n" << r.out;
  }
}

// The forms the hand-written parser took stay: --flag=value, and a bps --baud that sets the
// master's rate too.
TEST(DxlSim, FlagEqualsValueAndBaudInBpsStillWork) {
  DxlSim sim({"--ids=1", "--baud=57600"});
  MonoClock clock;
  PtyPort port(clock);
  ASSERT_FALSE(sim.path().empty());
  ASSERT_TRUE(port.open(sim.path(), 57600));
  EXPECT_EQ(tx(port, clock, packet(1, 0x02, {4, 1}), 200ms), hex("FF FF 01 03 00 22 D9"));
  EXPECT_EQ(sim.stop(), 0);
}

}  // namespace
}  // namespace snake3::sim::test
