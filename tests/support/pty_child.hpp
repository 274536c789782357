#pragma once
// The real binaries as child processes, for the tests that run build/bin/snake3 against
// build/bin/dxl-sim over a pty: a child with its output in files (killed if it outlives the
// test), dxl-sim on a pty, waiting for a line of a child's log, and one snake3 run to its end.
// The test's target defines SNAKE3_BIN, DXL_SIM_BIN and SNAKE3_SOURCE_DIR
// (snake3_add_binary_test in tests/firmware/CMakeLists.txt).
//
// Not in namespace snake3: test_conformance_cli.cpp names its runner `snake3()`.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "temp_files.hpp"

extern char** environ;

namespace snake3_test {

inline const std::string kSnake3 = SNAKE3_BIN;
inline const std::string kDxlSim = DXL_SIM_BIN;
// The shipped configuration.
inline const std::string kConfig = std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml";
// A pty on a shared, loaded host wakes a reader milliseconds late at times: the runs over one
// lift the missed-deadline budget (each test sets its own reply margin and stall bound).
inline const std::string kLatenessBudget = "loop.missed_deadline_budget=100000";

// How often a child's exit and its log are polled.
inline constexpr std::chrono::milliseconds kChildPoll{5};
inline constexpr std::chrono::milliseconds kLogPoll{2};
// How long dxl-sim may take to print its pty (start-up on a loaded host or under qemu).
inline constexpr std::chrono::milliseconds kPtyWait{5000};
// How long dxl-sim has to end after SIGINT before it is killed.
inline constexpr std::chrono::milliseconds kSimStopWait{3000};
// A snake3 run's limit when its test names none.
inline constexpr std::chrono::milliseconds kRunTimeout{60000};

// Under qemu-arm (SNAKE3_UNDER_QEMU: the cross build's tests) both ends are emulated and a
// run's start-up (the planner's check in soft float) takes several times as long: a run's limit
// and the times a fault is scheduled at are scaled by this.
inline int emulation_factor() {
  return std::getenv("SNAKE3_UNDER_QEMU") != nullptr ? 4 : 1;
}

// A child process with stderr in a file and stdout in a file, or (out_fd >= 0) on that fd;
// killed if still running at destruction.
struct Child {
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  pid_t pid = -1;
  std::string out, err;

  Child(const std::vector<std::string>& argv, const std::string& tag, int out_fd = -1)
      : out(tmp(tag + ".out")), err(tmp(tag + ".err")) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (out_fd >= 0) {
      posix_spawn_file_actions_adddup2(&fa, out_fd, 1);
    } else {
      posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    }
    posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
  }
  // Exit code, 128 + signal when killed by one, or -1 if it had to be killed at the deadline
  // (nothing may hang).
  int wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(kChildPoll);
    }
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    pid = -1;
    return -1;
  }
  void signal(int sig) const { kill(pid, sig); }
  [[nodiscard]] bool running() const { return pid > 0 && ::kill(pid, 0) == 0; }
  ~Child() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    std::filesystem::remove(out);
    std::filesystem::remove(err);
  }
};

// dxl-sim on a pty: the slave path is its first stdout line, `started` the time it was seen;
// SIGINT at the end. Built in place (guaranteed elision): a moved-from Child would kill the
// daemon.
struct DxlSim {
  Child child;
  std::string pty;
  std::chrono::steady_clock::time_point started;

  static std::vector<std::string> argv_of(std::vector<std::string> flags) {
    flags.insert(flags.begin(), kDxlSim);
    return flags;
  }
  explicit DxlSim(std::vector<std::string> flags, const std::string& tag = "dxl-sim")
      : child(argv_of(std::move(flags)), tag) {
    const auto end = std::chrono::steady_clock::now() + kPtyWait;
    while (pty.empty()) {
      const auto s = slurp(child.out);
      if (auto nl = s.find('\n'); nl != std::string::npos) {
        pty = s.substr(0, nl);
      } else if (std::chrono::steady_clock::now() >= end) {
        break;
      } else {
        std::this_thread::sleep_for(kChildPoll);
      }
    }
    started = std::chrono::steady_clock::now();
    EXPECT_FALSE(pty.empty()) << "dxl-sim gave no pty: " << slurp(child.err);
  }
  ~DxlSim() {
    if (child.pid > 0) {
      child.signal(SIGINT);
      (void)child.wait(kSimStopWait);
    }
  }
};

// The time `c`'s stderr was first seen to hold `text`; nullopt at the timeout, or once `c` has
// exited without writing it (the exit status is left to Child::wait).
inline std::optional<std::chrono::steady_clock::time_point> wait_for_log(
    const Child& c, const std::string& text, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (slurp(c.err).find(text) != std::string::npos) return std::chrono::steady_clock::now();
    siginfo_t si{};
    if (c.pid > 0 &&
        waitid(P_PID, static_cast<id_t>(c.pid), &si, WEXITED | WNOHANG | WNOWAIT) == 0 &&
        si.si_pid == c.pid) {
      if (slurp(c.err).find(text) != std::string::npos) return std::chrono::steady_clock::now();
      return std::nullopt;
    }
    std::this_thread::sleep_for(kLogPoll);
  }
  return std::nullopt;
}

// One snake3 run to its end: exit code (as Child::wait gives it), stdout and stderr.
struct Outcome {
  int code;
  std::string out, err;
};

inline Outcome run_snake3(const std::vector<std::string>& args,
                          std::chrono::milliseconds timeout = kRunTimeout) {
  std::vector<std::string> argv{kSnake3};
  argv.insert(argv.end(), args.begin(), args.end());
  static int n = 0;
  Child c(argv, "snake3-" + std::to_string(++n));
  const int code = c.wait(timeout * emulation_factor());
  return {code, slurp(c.out), slurp(c.err)};
}

}  // namespace snake3_test
