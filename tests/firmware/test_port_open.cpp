// The real build/bin/snake3 as a subprocess on ports it must refuse: a path that is not a
// terminal (/dev/null, a regular file, a directory) and a port another snake3 holds (a running
// `snake3 run` on build/bin/dxl-sim's pty) are exit 5 with one line naming the path, never an
// abort; the holder's run is unaffected.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/pty_child.hpp"

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using namespace snake3_test;

// A pty on a shared, loaded host wakes a reader milliseconds late at times.
const std::string kPtyMargin = "bus.reply_margin_us=20000";

// The largest |goal - position| of any joint in a telemetry file, in rad.
double peak_tracking_error(const std::string& csv, std::size_t joints) {
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);  // header: t, goal1..N, pos1..N, ...
  double peak = 0.0;
  while (std::getline(f, line)) {
    std::vector<double> v;
    std::stringstream s(line);
    // An empty cell is a joint not read that tick.
    for (std::string cell; std::getline(s, cell, ',');) {
      v.push_back(cell.empty() ? std::nan("") : std::atof(cell.c_str()));
    }
    if (v.size() < 1 + 2 * joints) continue;
    for (std::size_t j = 0; j < joints; ++j) {
      const double e = std::abs(v[1 + j] - v[1 + joints + j]);
      if (!std::isnan(e)) peak = std::max(peak, e);
    }
  }
  return peak;
}

TEST(PortOpen, APathThatIsNotATerminalIsExit5NamingIt) {
  const fs::path dir = tmp("dir");
  fs::create_directories(dir);
  const fs::path file = dir / "plain-file";
  std::ofstream(file) << "not a tty\n";
  for (const std::string& path : {std::string("/dev/null"), file.string(), dir.string()}) {
    const auto relax = run_snake3({"relax", "--port", path});
    EXPECT_EQ(relax.code, 5) << path << "\n" << relax.err;
    EXPECT_NE(relax.err.find("snake3 relax: " + path + " is not a terminal"), std::string::npos)
        << relax.err;
    const auto scan = run_snake3({"scan", "--port", path, "--ids", "1"});
    EXPECT_EQ(scan.code, 5) << path << "\n" << scan.err;
    EXPECT_NE(scan.err.find("snake3 scan: " + path + " is not a terminal"), std::string::npos)
        << scan.err;
  }
  const auto run = run_snake3({"run", "--config", kConfig, "--port", "/dev/null", "--no-rt"});
  EXPECT_EQ(run.code, 5) << run.err;
  EXPECT_NE(run.err.find("snake3 run: /dev/null is not a terminal"), std::string::npos) << run.err;
  fs::remove_all(dir);
}

TEST(PortOpen, AMissingDeviceIsExit5NamingIt) {
  const auto r = run_snake3({"relax", "--port", "/dev/ttyUSB-snake3-missing"});
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_NE(r.err.find("snake3 relax: cannot open /dev/ttyUSB-snake3-missing"), std::string::npos)
      << r.err;
}

// `snake3 relax` (torque off) and `snake3 scan` on the port a running gait holds are refused,
// naming the holder; the gait runs on to its end, every joint still tracking its goal.
TEST(PortOpen, ASecondSnake3OnAHeldPortIsExit5PortBusyAndTheRunGoesOn) {
  DxlSim sim({"--ids", "1-8", "--wire-timing"});
  ASSERT_FALSE(sim.pty.empty());
  const auto csv = tmp("held.csv");
  // The holder's start-up has no retries: a reply margin that a loaded host's scheduler does
  // not exceed, so that it is the port being held that this test sees fail, nothing else. For
  // the same reason its lateness budget and stall bound are lifted (the second snake3 starting
  // beside it on a loaded host can keep its loop away for 0.1 s).
  Child run({kSnake3, "run", "--config", kConfig, "--port", sim.pty, "--set",
             "bus.reply_margin_us=200000", "--set", kLatenessBudget, "--set", "loop.max_stall_s=10",
             "--duration", "6", "--telemetry", csv, "--no-rt"},
            "run");
  ASSERT_TRUE(wait_for_log(run, "approach to the first pose", 120s)) << slurp(run.err);
  EXPECT_NE(slurp(run.err).find("port " + sim.pty + ": pseudo-terminal"), std::string::npos)
      << slurp(run.err);
  const std::string busy = "port busy (held by PID " + std::to_string(run.pid) + ")";
  const auto relax = run_snake3({"relax", "--port", sim.pty});
  EXPECT_EQ(relax.code, 5) << relax.err;
  EXPECT_NE(relax.err.find("snake3 relax: " + sim.pty + ": " + busy), std::string::npos)
      << relax.err;
  const auto scan = run_snake3({"scan", "--port", sim.pty, "--ids", "1-8"});
  EXPECT_EQ(scan.code, 5) << scan.err;
  EXPECT_NE(scan.err.find(busy), std::string::npos) << scan.err;
  const auto second =
      run_snake3({"run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin, "--no-rt"});
  EXPECT_EQ(second.code, 5) << second.err;
  EXPECT_NE(second.err.find(busy), std::string::npos) << second.err;

  EXPECT_EQ(run.wait(120s), 0) << slurp(run.err);
  EXPECT_NE(slurp(run.out).find("finished"), std::string::npos) << slurp(run.out);
  const double peak = peak_tracking_error(csv, 8);
  EXPECT_GT(peak, 0.0);
  EXPECT_LT(peak, 0.5) << "a joint lost its goal: was the torque turned off under the run?";
  fs::remove(csv);
  // Once the run has ended the port is free again.
  const auto after = run_snake3({"scan", "--port", sim.pty, "--ids", "1-8"});
  EXPECT_EQ(after.code, 0) << after.err;
}

}  // namespace
