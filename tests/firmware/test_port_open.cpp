// The real build/bin/snake3 as a subprocess on ports it must refuse: a path that is not a
// terminal (/dev/null, a regular file, a directory) and a port another snake3 holds (a running
// `snake3 run` on build/bin/dxl-sim's pty) are exit 5 with one line naming the path, never an
// abort; the holder's run is unaffected.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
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

extern char** environ;

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kSnake3 = SNAKE3_BIN;
const std::string kDxlSim = DXL_SIM_BIN;
const std::string kConfig = std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml";
// A pty on a shared, loaded host wakes a reader milliseconds late at times.
const std::string kPtyMargin = "bus.reply_margin_us=20000";
const std::string kLatenessBudget = "loop.missed_deadline_budget=100000";

std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / ("snake3-port-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// A child process with stdout and stderr in files.
struct Child {
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  pid_t pid = -1;
  std::string out, err;

  Child(const std::vector<std::string>& argv, const std::string& tag)
      : out(tmp(tag + ".out")), err(tmp(tag + ".err")) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
  }
  // Exit code (128 + signal when killed by one), or -1 when it had to be killed at the timeout.
  int wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(10ms);
    }
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    pid = -1;
    return -1;
  }
  ~Child() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    fs::remove(out);
    fs::remove(err);
  }
};

// True once `c`'s stderr holds `text`; false at the timeout or when `c` has exited without it
// (the exit status is left to Child::wait).
bool wait_for_log(const Child& c, const std::string& text, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (slurp(c.err).find(text) != std::string::npos) return true;
    siginfo_t si{};
    if (waitid(P_PID, static_cast<id_t>(c.pid), &si, WEXITED | WNOHANG | WNOWAIT) == 0 &&
        si.si_pid == c.pid) {
      return slurp(c.err).find(text) != std::string::npos;
    }
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

struct Outcome {
  int code;
  std::string out, err;
};

Outcome run_snake3(const std::vector<std::string>& args, std::chrono::milliseconds timeout = 30s) {
  std::vector<std::string> argv{kSnake3};
  argv.insert(argv.end(), args.begin(), args.end());
  static int n = 0;
  Child c(argv, "snake3-" + std::to_string(++n));
  const int code = c.wait(timeout);
  return {code, slurp(c.out), slurp(c.err)};
}

// dxl-sim on a pty: the slave path is its first stdout line.
struct DxlSim {
  Child child;
  std::string pty;
  explicit DxlSim(const std::vector<std::string>& flags)
      : child(
            [&] {
              std::vector<std::string> argv{kDxlSim};
              argv.insert(argv.end(), flags.begin(), flags.end());
              return argv;
            }(),
            "dxl-sim") {
    for (int i = 0; i < 300 && pty.empty(); ++i) {
      std::this_thread::sleep_for(10ms);
      const auto s = slurp(child.out);
      if (auto nl = s.find('\n'); nl != std::string::npos) pty = s.substr(0, nl);
    }
    EXPECT_FALSE(pty.empty()) << "dxl-sim gave no pty: " << slurp(child.err);
  }
  ~DxlSim() {
    if (child.pid > 0) {
      kill(child.pid, SIGINT);
      (void)child.wait(3s);
    }
  }
};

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
  // not exceed, so that it is the port being held that this test sees fail, nothing else.
  Child run({kSnake3, "run", "--config", kConfig, "--port", sim.pty, "--set",
             "bus.reply_margin_us=200000", "--set", kLatenessBudget, "--duration", "6",
             "--telemetry", csv, "--no-rt"},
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
