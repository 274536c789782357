// What reaches a run from outside the loop, with the real build/bin/snake3 against
// build/bin/dxl-sim over a pty: SIGHUP (the SSH connection dropping) in each phase - start-up,
// the approach, the gait, the stop ramp - and the other stop signals mid-gait end the run as
// SIGTERM does (exit 0, the summary, the policy read back); the ignored signals change nothing;
// `--telemetry - | head -c 20000` is a telemetry write failure (exit 3, the summary on stderr);
// SIGSTOP for 2 s then SIGCONT is "loop stalled" (exit 3) and no goal after it jumps;
// `--telemetry -` with stdout to a file holds the CSV alone.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

// A pty on a shared, loaded host wakes a reader milliseconds late at times (see
// test_cli_pty.cpp): a reply margin, a lateness budget and a stall bound (1 s: the SIGSTOP
// below is 2 s) for it.
const std::string kPtyMargin = "bus.reply_margin_us=20000";
// Under qemu both ends are emulated and a tick may take longer than a second: 10 s (the limit).
const std::string kStallBound =
    std::getenv("SNAKE3_UNDER_QEMU") != nullptr ? "loop.max_stall_s=10" : "loop.max_stall_s=1";

// Sleeps until `gait_s` of gait after the "approach to the first pose: A s" line was seen.
bool sleep_into_gait(const Child& c, double gait_s) {
  const auto begun = wait_for_log(c, "approach to the first pose: ", 30s);
  if (!begun) return false;
  const auto err = slurp(c.err);
  const double approach_s = std::stod(err.substr(err.find("approach to the first pose: ") + 28));
  std::this_thread::sleep_until(*begun + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(approach_s + gait_s)));
  return true;
}

std::vector<std::string> run_args(const std::string& pty, const std::string& duration,
                                  std::vector<std::string> extra = {}) {
  std::vector<std::string> a{kSnake3, "run",       "--config", kConfig,      "--port",
                             pty,     "--set",     kPtyMargin, "--set",      kLatenessBudget,
                             "--set", kStallBound, "--no-rt",  "--duration", duration};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

enum class Phase { kStartUp, kApproach, kGait, kRamp };

struct Case {
  int sig;
  Phase phase;
  const char* name;
};

class StopSignalPty : public ::testing::TestWithParam<Case> {};

TEST_P(StopSignalPty, EndsTheRunAsSigtermWithTheSummaryAndThePolicyReadBack) {
  const auto [sig, phase, name] = GetParam();
  const auto chain = tmp(std::string(name) + ".chain.yaml");
  {
    // Off the straight pose: the approach to the gait's first pose takes about a second.
    std::ofstream c(chain);
    c << "ids: 1-8\nservos:\n";
    for (int id = 1; id <= 8; ++id)
      c << "  - {id: " << id << ", registers: {present_position: 600}}\n";
  }
  std::vector<std::string> flags{"--config", chain};
  // Replies 8 ms late during the start-up case: the servos' set-up takes about a second, so the
  // signal lands in it.
  if (phase == Phase::kStartUp) flags.insert(flags.end(), {"--delay-us", "8000"});
  DxlSim sim(flags, std::string(name) + "-sim");
  Child c(run_args(sim.pty, "20"), name);
  switch (phase) {
    case Phase::kStartUp:
      ASSERT_TRUE(wait_for_log(c, "gait planned", 60s)) << slurp(c.err);
      c.signal(sig);
      break;
    case Phase::kApproach:
      ASSERT_TRUE(wait_for_log(c, "approach to the first pose: ", 30s)) << slurp(c.err);
      std::this_thread::sleep_for(200ms);
      c.signal(sig);
      break;
    case Phase::kGait:
      ASSERT_TRUE(sleep_into_gait(c, 1.0)) << slurp(c.err);
      c.signal(sig);
      break;
    case Phase::kRamp:
      ASSERT_TRUE(sleep_into_gait(c, 1.0)) << slurp(c.err);
      c.signal(SIGTERM);
      std::this_thread::sleep_for(300ms);
      c.signal(sig);
      break;
  }
  EXPECT_EQ(c.wait(60s), 0) << slurp(c.err);
  const auto out = slurp(c.out);
  const auto err = slurp(c.err);
  std::filesystem::remove(chain);
  switch (phase) {
    case Phase::kStartUp:
      EXPECT_NE(out.find("stopped by signal during start-up, torque never enabled"),
                std::string::npos)
          << out << err;
      EXPECT_EQ(err.find("torque on"), std::string::npos) << err;
      return;
    case Phase::kApproach:
      EXPECT_NE(out.find("outcome         stopped by signal during the approach, holding"),
                std::string::npos)
          << out << err;
      break;
    case Phase::kGait:
      EXPECT_NE(out.find("outcome         stopped by signal, at rest"), std::string::npos)
          << out << err;
      break;
    case Phase::kRamp:
      EXPECT_NE(out.find("outcome         stopped by a second signal during the stop ramp"),
                std::string::npos)
          << out << err;
      break;
  }
  // hold (the shipped policy): every servo reads back torque on, and the summary names the
  // signal that ended the run.
  EXPECT_NE(out.find("final state     read back: torque on servo 1,2,3,4,5,6,7,8, off none"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("stop signal     SIG"), std::string::npos) << out;
}

INSTANTIATE_TEST_SUITE_P(PhasesAndSignals, StopSignalPty,
                         ::testing::Values(Case{SIGHUP, Phase::kStartUp, "HupInStartUp"},
                                           Case{SIGHUP, Phase::kApproach, "HupInApproach"},
                                           Case{SIGHUP, Phase::kGait, "HupInGait"},
                                           Case{SIGHUP, Phase::kRamp, "HupInStopRamp"},
                                           Case{SIGQUIT, Phase::kGait, "QuitInGait"},
                                           Case{SIGALRM, Phase::kGait, "AlrmInGait"},
                                           Case{SIGXCPU, Phase::kGait, "XcpuInGait"},
                                           Case{SIGPWR, Phase::kGait, "PwrInGait"}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.name);
                         });

TEST(SignalsPty, TheIgnoredSignalsMidGaitChangeNothingAndTheRunFinishes) {
  DxlSim sim({"--ids", "1-8", "--wire-timing"}, "ignored-sim");
  Child c(run_args(sim.pty, "5"), "ignored");
  ASSERT_TRUE(sleep_into_gait(c, 0.5)) << slurp(c.err);
  for (int sig :
       {SIGPIPE, SIGXFSZ, SIGUSR1, SIGUSR2, SIGVTALRM, SIGPROF, SIGIO, SIGRTMIN, SIGRTMAX}) {
    c.signal(sig);
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_EQ(c.wait(30s), 0) << slurp(c.err);
  const auto out = slurp(c.out);
  EXPECT_NE(out.find("outcome         finished (exit 0)"), std::string::npos) << out;
}

// `snake3 run --telemetry - | head -c 20000`: the reader goes after 20000 bytes. SIGPIPE is
// ignored, the write's EPIPE is a telemetry write failure: the policy, exit 3, and the
// summary on stderr (stdout is the broken pipe).
TEST(SignalsPty, ATelemetryPipeWhoseReaderGoesIsExit3WithTheSummaryOnStderr) {
  DxlSim sim({"--ids", "1-8", "--wire-timing"}, "pipe-sim");
  int fds[2];
  // Close-on-exec: the child holds only its stdout end, or the read end it inherited would keep
  // the pipe open after ours goes.
  ASSERT_EQ(::pipe2(fds, O_CLOEXEC), 0);
  Child c(run_args(sim.pty, "20", {"--telemetry", "-"}), "pipe", fds[1]);
  ::close(fds[1]);
  std::size_t got = 0;
  char buf[4096];
  while (got < 20000) {
    const ssize_t n = ::read(fds[0], buf, std::min(sizeof buf, 20000 - got));
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fds[0]);
  EXPECT_EQ(got, 20000U);
  EXPECT_EQ(c.wait(30s), 3) << slurp(c.err);
  const auto err = slurp(c.err);
  EXPECT_NE(err.find("writing standard output (--telemetry -) failed: Broken pipe"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("outcome         fault (exit 3)"), std::string::npos) << err;
  EXPECT_NE(err.find("final state     read back: torque on servo 1,2,3,4,5,6,7,8"),
            std::string::npos)
      << err;
}

// SIGSTOP for 2 s mid-gait, then SIGCONT: the loop finds its clock 2 s on, does not resume the
// trajectory there, and faults (exit 3, "loop stalled for 2.0 s"). No goal commanded after the
// stop is further from the one before than a normal tick's step (the telemetry's goal columns).
TEST(SignalsPty, ASigstopOf2sMidGaitIsALoopStallFaultAndNoGoalJumps) {
  if (std::getenv("SNAKE3_UNDER_QEMU") != nullptr) {
    GTEST_SKIP() << "both ends emulated: an ordinary tick may outlast the 0.3 s stall bound";
  }
  const auto csv = tmp("stall.csv");
  DxlSim sim({"--ids", "1-8", "--wire-timing"}, "stall-sim");
  // The stall bound at 0.3 s here (1 s elsewhere in this file): what may jump is at most 0.3 s
  // of the gait (47 deg/s at most: 0.25 rad), a spurious stall of a loaded host is rarer.
  Child c(run_args(sim.pty, "20", {"--telemetry", csv, "--set", "loop.max_stall_s=0.3"}), "stall");
  ASSERT_TRUE(sleep_into_gait(c, 2.0)) << slurp(c.err);
  c.signal(SIGSTOP);
  std::this_thread::sleep_for(2s);
  c.signal(SIGCONT);
  EXPECT_EQ(c.wait(30s), 3) << slurp(c.err);
  const auto out = slurp(c.out);
  const auto err = slurp(c.err);
  EXPECT_NE(err.find("loop stalled for 2."), std::string::npos) << err;
  EXPECT_NE(out.find("outcome         fault (exit 3)"), std::string::npos) << out;
  EXPECT_NE(out.find("final state     read back: torque on servo 1,2,3,4,5,6,7,8"),
            std::string::npos)
      << out;
  std::istringstream in(slurp(csv));
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  std::vector<double> prev;
  double worst = 0;
  int rows = 0;
  for (; std::getline(in, line); ++rows) {
    std::vector<double> goals;
    std::istringstream f(line);
    std::string field;
    std::getline(f, field, ',');  // t
    for (int j = 0; j < 8 && std::getline(f, field, ','); ++j) goals.push_back(std::stod(field));
    for (std::size_t j = 0; j < prev.size() && j < goals.size(); ++j) {
      worst = std::max(worst, std::abs(goals[j] - prev[j]));
    }
    prev = goals;
  }
  EXPECT_GT(rows, 100);
  // A normal step is under 1.8 deg (0.031 rad); the 2 s stall's jump used to be 71.6 deg
  // (1.25 rad). Slots skipped by an ordinary late tick (under the stall bound) may add some.
  EXPECT_LT(worst, 0.3) << "a goal jumped " << worst << " rad";
  std::filesystem::remove(csv);
}

// `--telemetry -` with stdout to a file: the CSV alone there (every line the header's width),
// the summary on stderr.
TEST(SignalsPty, TelemetryToStdoutHoldsTheCsvAloneAndTheSummaryGoesToStderr) {
  Child c({kSnake3, "run", "--config", kConfig, "--sim", "--duration", "5", "--telemetry", "-"},
          "stdout-csv");
  EXPECT_EQ(c.wait(60s), 0) << slurp(c.err);
  const auto out = slurp(c.out);
  const auto err = slurp(c.err);
  std::istringstream in(out);
  std::string header;
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_EQ(header.rfind("t,goal1,", 0), 0U) << header;
  const auto width = std::count(header.begin(), header.end(), ',');
  int rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    ASSERT_EQ(std::count(line.begin(), line.end(), ','), width) << "not a CSV row: " << line;
  }
  EXPECT_GT(rows, 200);
  EXPECT_EQ(out.find("=="), std::string::npos);
  EXPECT_NE(err.find("== snake3 run"), std::string::npos) << err;
  EXPECT_NE(err.find("telemetry       - (" + std::to_string(rows) + " rows)"), std::string::npos)
      << err;
  // Simulated time as fast as the CPU: no lateness to speak of, and the summary says so.
  EXPECT_NE(err.find("lateness        not measured: simulated time"), std::string::npos) << err;
}

// --sim --realtime frozen for 1 s (SIGSTOP, SIGCONT): simulated time stood still, so lateness
// on it would say 0; the summary reports the pacing against the wall clock instead.
TEST(SignalsPty, RealtimeSimReportsItsPacingAgainstTheWallClockThroughAFreeze) {
  Child c(
      {kSnake3, "run", "--config", kConfig, "--sim", "--realtime", "--no-rt", "--duration", "4"},
      "paced");
  ASSERT_TRUE(sleep_into_gait(c, 0.5)) << slurp(c.err);
  c.signal(SIGSTOP);
  std::this_thread::sleep_for(1s);
  c.signal(SIGCONT);
  EXPECT_EQ(c.wait(30s), 0) << slurp(c.err);
  const auto out = slurp(c.out);
  const auto at = out.find("lateness        against the wall clock (--realtime): worst ");
  ASSERT_NE(at, std::string::npos) << out;
  const double worst_us = std::stod(out.substr(at + 59));
  EXPECT_GE(worst_us, 900000) << out;
  EXPECT_LT(worst_us, 10e6) << out;
}

}  // namespace
