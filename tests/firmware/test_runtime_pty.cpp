// The runtime's contracts with the real binaries over a pty against dxl-sim: a servo that goes
// limp or resets mid-gait stops the run (exit 3 within 0.5 s, naming it), and a SIGKILL leaves
// a telemetry file of whole rows that reaches to within a batch (100 ms) of the kill.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/pty_child.hpp"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using namespace snake3_test;

// A pty on a shared, loaded host wakes a reader milliseconds late at times.
// A floor well above a pty's scheduling and still inside a tick's read window (a floor longer than
// the window would leave no read that can start: every servo unsupervised).
const std::string kPtyMargin = "bus.reply_margin_us=5000";
// For the same reason a tick may start more than the default loop.max_stall_s (0.1 s) after its
// slot: the stall bound is lifted with the budget (tests/firmware/test_signals_pty.cpp tests it).
const std::string kStallBound = "loop.max_stall_s=10";

double since(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

TEST(RuntimePty, ALimpAndAResetServoMidGaitAreExit3Within05sNamingTheServo) {
  // Both cases at once, each on its own daemon: 8 s after the daemon started, servo 3 gets its
  // torque turned off (as another program would) on one, servo 6 resets on the other.
  constexpr double kAtS = 8.0;
  DxlSim limp({"--ids", "1-8", "--wire-timing", "--torque-off-at", "3@8"}, "limp-sim");
  DxlSim reset({"--ids", "1-8", "--wire-timing", "--brownout-at", "6@8"}, "reset-sim");
  auto run = [](const std::string& pty, const std::string& tag) {
    return std::make_unique<Child>(
        std::vector<std::string>{kSnake3, "run", "--config", kConfig, "--port", pty, "--set",
                                 kPtyMargin, "--set", kLatenessBudget, "--set", kStallBound,
                                 "--duration", "30", "--no-rt"},
        tag);
  };
  auto a = run(limp.pty, "limp");
  auto b = run(reset.pty, "reset");
  for (auto* c : {a.get(), b.get()}) {
    ASSERT_TRUE(wait_for_log(*c, "approach to the first pose", 6s)) << slurp(c->err);
  }
  struct Case {
    Child* c;
    const DxlSim* sim;
    int id;
  };
  for (const Case& k : {Case{a.get(), &limp, 3}, Case{b.get(), &reset, 6}}) {
    const auto seen = wait_for_log(*k.c, "fault: ", 15s);
    ASSERT_TRUE(seen) << slurp(k.c->err);
    // From the injection (the daemon's clock starts no later than `started`) to the fault.
    EXPECT_LE(since(k.sim->started, *seen) - kAtS, 0.5) << slurp(k.c->err);
    EXPECT_EQ(k.c->wait(10s), 3) << slurp(k.c->err);
    const auto err = slurp(k.c->err);
    EXPECT_NE(err.find("fault: servo " + std::to_string(k.id) + " (joint " + std::to_string(k.id) +
                       "): torque found off"),
              std::string::npos)
        << err;
    const auto out = slurp(k.c->out);
    EXPECT_NE(out.find("outcome         fault (exit 3)"), std::string::npos) << out;
    EXPECT_NE(out.find("final state     read back: torque on servo"), std::string::npos) << out;
    EXPECT_NE(out.find("off servo " + std::to_string(k.id)), std::string::npos) << out;
  }
}

TEST(RuntimePty, ASigkillLeavesWholeRowsUpToWithinABatchOfTheKill) {
  DxlSim sim({"--ids", "1-8", "--wire-timing"}, "kill-sim");
  const auto csv = tmp("kill.csv");
  Child c(
      {kSnake3, "run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin, "--set",
       kLatenessBudget, "--set", kStallBound, "--duration", "30", "--no-rt", "--telemetry", csv},
      "kill");
  const auto begun = wait_for_log(c, "approach to the first pose: ", 6s);
  ASSERT_TRUE(begun) << slurp(c.err);
  // "approach to the first pose: A s at ...": the gait starts A s (and a tick) after the log.
  const auto err = slurp(c.err);
  const auto at = err.find("approach to the first pose: ") + 28;
  const double approach_s = std::stod(err.substr(at));
  constexpr double kKillAtGaitS = 2.9;
  std::this_thread::sleep_until(
      *begun + std::chrono::duration_cast<Clock::duration>(
                   std::chrono::duration<double>(approach_s + 0.01 + kKillAtGaitS)));
  ASSERT_TRUE(c.running()) << slurp(c.err);
  ::kill(c.pid, SIGKILL);
  EXPECT_EQ(c.wait(5s), 128 + SIGKILL);
  const auto text = slurp(csv);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "a torn last row";
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  const auto fields = std::count(line.begin(), line.end(), ',');
  double last_t = -1e9;
  int rows = 0;
  while (std::getline(in, line)) {
    ASSERT_EQ(std::count(line.begin(), line.end(), ','), fields) << "row " << rows << ": " << line;
    last_t = std::stod(line);
    ++rows;
  }
  EXPECT_GT(rows, 100);
  // At most one batch (100 ms) lost, plus the kill's own latency and the log's slack.
  EXPECT_GE(last_t, kKillAtGaitS - 0.1 - 0.05) << rows << " rows";
  EXPECT_LE(last_t, kKillAtGaitS + 0.05);
  std::filesystem::remove(csv);
}

// Responders slower than a bare servo (a chain behind another program, a loaded host): every
// reply 0.7 ms and 3 ms late. With the shipped configuration (no margin raised) the bus learns
// the latency at start-up, the wire budget counts it (3 ms: round-robin feedback, 1 servo a
// tick) and the run completes: goals every tick, every servo read at least once a second.
TEST(RuntimePty, ResponderLate07msAnd3msWithTheShippedConfigCompleteWithRoundRobinFeedback) {
  if (std::getenv("SNAKE3_UNDER_QEMU") != nullptr) {
    GTEST_SKIP() << "both ends emulated: replies are not 0.7 ms late but tens of ms";
  }
  if (std::getenv("SNAKE3_UNDER_SANITIZER") != nullptr) {
    // A tick of the instrumented firmware against an instrumented responder costs several
    // times its real bus time; the timing is the plain build's test.
    GTEST_SKIP() << "ASan/UBSan build: the 0.7 ms responder's ticks overrun the period";
  }
  for (const int delay_us : {700, 3000}) {
    const std::string tag = "late" + std::to_string(delay_us);
    const auto csv = tmp(tag + ".csv");
    int rc = -1;
    std::string err, out;
    for (int attempt = 0; attempt < 2; ++attempt) {
      DxlSim sim({"--ids", "1-8", "--wire-timing", "--delay-us", std::to_string(delay_us)},
                 tag + "-sim");
      Child c({kSnake3, "run", "--config", kConfig, "--port", sim.pty, "--duration", "4",
               "--telemetry", csv},
              tag);
      rc = c.wait(60s);
      err = slurp(c.err);
      out = slurp(c.out);
      // The responder is another process on a pty, paced by the host's scheduler: one stall of
      // tens of milliseconds there trips the loop's missed-deadline budget (the loop doing its
      // job). Such a run is tried once more; any other outcome, or a second stall, is final.
      if (rc == 3 && err.find("missed-deadline budget exceeded") != std::string::npos) {
        std::fprintf(stderr, "%d us: the loop missed its deadlines (attempt %d)\n", delay_us,
                     attempt + 1);
        continue;
      }
      break;
    }
    ASSERT_EQ(rc, 0) << delay_us << "\n" << err << out;
    EXPECT_NE(err.find("link: reply latency median"), std::string::npos) << err;
    if (delay_us == 3000) {
      EXPECT_NE(err.find("round-robin"), std::string::npos) << err;
    }
    EXPECT_NE(out.find("link            reply latency median"), std::string::npos);
    // Rows: t, goal1..8, pos1..8, ...; a pos field is empty when that servo was not read.
    std::istringstream in(slurp(csv));
    std::string line;
    std::getline(in, line);
    std::vector<double> last_read(8, -1.0);
    std::vector<double> worst_gap(8, 0.0);
    double t = 0;
    int rows = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
      ASSERT_GE(f.size(), 17U) << line;
      t = std::stod(f[0]);
      for (std::size_t j = 0; j < 8; ++j) {
        ASSERT_FALSE(f[1 + j].empty()) << "no goal in row " << rows;
        if (!f[9 + j].empty()) {
          if (last_read[j] >= 0) worst_gap[j] = std::max(worst_gap[j], t - last_read[j]);
          last_read[j] = t;
        }
      }
      ++rows;
    }
    EXPECT_GT(rows, 300) << delay_us;  // the approach and 4 s of gait at 100 Hz
    for (std::size_t j = 0; j < 8; ++j) {
      EXPECT_GE(last_read[j], 0.0) << "servo " << j + 1 << " never read, " << delay_us;
      EXPECT_LE(worst_gap[j], 1.0) << "servo " << j + 1 << ", " << delay_us;
    }
    std::filesystem::remove(csv);
  }
}

}  // namespace
