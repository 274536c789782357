// Files and flags that are not what they seem, through run_cli() in process with the real
// subcommands: an empty value for any option, a telemetry file that is an input of the run or
// is being written by another run, a --set naming no key, calibrate without a confirmation or
// on a symbolic link, a configuration that is a device or far too large, absurd gait numbers.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/temp_files.hpp"
#include "cli/cli.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"

namespace snake3::app {
namespace {

namespace fs = std::filesystem;
using snake3_test::slurp;
using snake3_test::tmp;

struct CliRun {
  int code = -1;
  std::string out, err;
};

CliRun cli(std::vector<std::string> args) {
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  CliRun r;
  r.code = run_cli(args, commands(), "test");
  r.out = ::testing::internal::GetCapturedStdout();
  r.err = ::testing::internal::GetCapturedStderr();
  return r;
}

std::string shipped() {
  return std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml";
}

std::string copy_of_shipped(const std::string& name) {
  const std::string p = tmp(name);
  fs::copy_file(shipped(), p, fs::copy_options::overwrite_existing);
  return p;
}

// Standard input replaced for the scope (restored after).
class StdinFrom {
 public:
  explicit StdinFrom(int fd) : saved_(::dup(STDIN_FILENO)) {
    ::dup2(fd, STDIN_FILENO);
    std::clearerr(stdin);
    std::cin.clear();
  }
  ~StdinFrom() {
    ::dup2(saved_, STDIN_FILENO);
    ::close(saved_);
    std::clearerr(stdin);
    std::cin.clear();
  }
  StdinFrom(const StdinFrom&) = delete;
  StdinFrom& operator=(const StdinFrom&) = delete;

 private:
  int saved_;
};

std::string joined(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += "'" + a + "' ";
  return s;
}

// A script's unset variable (`--telemetry "$LOG"`) must not silently drop the option.
TEST(CliEdges, AnEmptyValueOfAnyOptionIsExit2NamingIt) {
  const std::string cfg = shipped();
  const std::vector<std::vector<std::string>> cases = {
      {"run", "--config", cfg, "--sim", "--telemetry", ""},
      {"run", "--config", cfg, "--sim", "--rate", ""},
      {"run", "--config", cfg, "--sim", "--http", ""},
      {"run", "--config", cfg, "--sim", "--sim-chain", ""},
      {"run", "--config", cfg, "--sim", "--on-fault", ""},
      {"run", "--config", cfg, "--sim", "--duration", ""},
      {"run", "--config", "", "--sim"},
      {"run", "--config", cfg, "--sim", "--set", ""},
      {"run", "--config", cfg, "--port", ""},
      {"run", "--config", cfg, "--port", "/dev/null", "--baud", ""},
      {"plan", "--config", cfg, "--csv", ""},
      {"plan", "--config", cfg, "--plot", ""},
      {"plan", "--config", cfg, "--rate", ""},
      {"scan", "--port", ""},
      {"calibrate", "--config", cfg, "--sim", "--sim-chain", ""},
  };
  for (const auto& args : cases) {
    const CliRun r = cli(args);
    EXPECT_EQ(r.code, kExitUsage) << joined(args);
    // The option named is the one given empty.
    std::string opt;
    for (std::size_t i = 0; i + 1 < args.size(); ++i) {
      if (args[i + 1].empty()) opt = args[i];
    }
    EXPECT_NE(r.err.find(opt), std::string::npos) << joined(args) << "\n" << r.err;
  }
}

// Never write over an input of the run: the configuration, a hard link to it, a symbolic link
// to it, the --sim-chain file. Nothing is written to it (compared byte for byte).
TEST(CliEdges, TelemetryOntoAnInputOfTheRunIsRefused) {
  const std::string cfg = copy_of_shipped("input.yaml");
  const std::string hard = tmp("hard.yaml");
  const std::string soft = tmp("soft.yaml");
  const std::string chain = tmp("chain.yaml");
  fs::remove(hard);
  fs::remove(soft);
  fs::create_hard_link(cfg, hard);
  fs::create_symlink(cfg, soft);
  std::ofstream(chain) << "ids: 1-8\n";
  const std::string before = slurp(cfg);
  const std::string chain_before = slurp(chain);
  for (const std::string& out : {cfg, hard, soft}) {
    const CliRun r = cli({"run", "--config", cfg, "--sim", "--duration", "5", "--telemetry", out});
    EXPECT_EQ(r.code, kExitUsage) << out << "\n" << r.err << r.out;
    EXPECT_NE((r.err + r.out).find("telemetry"), std::string::npos) << r.err << r.out;
    EXPECT_EQ(slurp(cfg), before) << out;
  }
  {
    const CliRun r = cli({"run", "--config", hard, "--sim", "--duration", "5", "--telemetry", cfg});
    EXPECT_EQ(r.code, kExitUsage) << r.err << r.out;
    EXPECT_NE((r.err + r.out).find("is the configuration (--config)"), std::string::npos)
        << r.err << r.out;
  }
  {
    const CliRun r = cli({"run", "--config", cfg, "--sim", "--sim-chain", chain, "--duration", "5",
                          "--telemetry", chain});
    EXPECT_EQ(r.code, kExitUsage) << r.err << r.out;
    EXPECT_NE((r.err + r.out).find("is the simulated chain (--sim-chain)"), std::string::npos)
        << r.err << r.out;
    EXPECT_EQ(slurp(chain), chain_before);
  }
  EXPECT_EQ(slurp(cfg), before);
  for (const auto& p : {cfg, hard, soft, chain}) fs::remove(p);
}

// A second run given the telemetry file another run holds: refused naming the holder's PID,
// and the first run's rows untouched. (The holder here is this process's own lock, taken as a
// run takes it: flock on the open file.)
TEST(CliEdges, ATelemetryFileHeldByAnotherRunIsRefusedNamingThePid) {
  const std::string csv = tmp("two.csv");
  const int fd = ::open(csv.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::write(fd, "rows of the first run\n", 22), 22);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const CliRun r =
      cli({"run", "--config", shipped(), "--sim", "--duration", "5", "--telemetry", csv});
  EXPECT_EQ(r.code, kExitUsage) << r.err << r.out;
  EXPECT_NE(
      (r.err + r.out).find("being written by another run (PID " + std::to_string(::getpid()) + ")"),
      std::string::npos)
      << r.err << r.out;
  EXPECT_EQ(slurp(csv), "rows of the first run\n");
  ::close(fd);
  // Once the holder is gone the file is the run's.
  const CliRun ok =
      cli({"run", "--config", shipped(), "--sim", "--duration", "5", "--telemetry", csv});
  EXPECT_EQ(ok.code, kExitOk) << ok.err << ok.out;
  EXPECT_EQ(slurp(csv).rfind("t,goal1", 0), 0U);
  fs::remove(csv);
}

// The --set is named with its text, not the configuration file.
TEST(CliEdges, ABadSetIsBlamedOnTheSet) {
  for (const char* text : {"unknown.key=1", "servos[0].id=5"}) {
    const std::string set = text;
    const CliRun r = cli({"plan", "--config", shipped(), "--set", set});
    EXPECT_EQ(r.code, kExitUsage) << set;
    EXPECT_NE(r.err.find("--set " + set + ":"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("fum-snake3.yaml"), std::string::npos) << r.err;
  }
}

// Absurd numbers: exit 2 naming the key, at once (no planner spinning for minutes).
TEST(CliEdges, AbsurdGaitNumbersAreExit2NamingTheKeyAtOnce) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const char* kn : {"1e20", "1e300", "1e6", "1e8", "1e15"}) {
    const CliRun p = cli({"plan", "--config", shipped(), "--set", std::string("gait.kn=") + kn});
    EXPECT_EQ(p.code, kExitUsage) << kn << p.out;
    EXPECT_NE(p.err.find("gait.kn"), std::string::npos) << p.err;
    EXPECT_EQ(p.out.find("all respected"), std::string::npos) << p.out;
    const CliRun r =
        cli({"run", "--config", shipped(), "--sim", "--set", std::string("gait.kn=") + kn});
    EXPECT_EQ(r.code, kExitUsage) << kn;
    EXPECT_NE(r.err.find("gait.kn"), std::string::npos) << r.err;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
}

// Not a configuration at all: refused at once (the board has 64 MB).
TEST(CliEdges, DevicesAsConfigurationOrChainAreRefusedAtOnce) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const char* dev : {"/dev/zero", "/dev/urandom"}) {
    const CliRun p = cli({"plan", "--config", dev});
    EXPECT_EQ(p.code, kExitUsage) << dev;
    EXPECT_NE(p.err.find("not a regular file"), std::string::npos) << p.err;
    const CliRun r = cli({"run", "--config", shipped(), "--sim", "--sim-chain", dev});
    EXPECT_EQ(r.code, kExitUsage) << dev;
    EXPECT_NE(r.err.find("--sim-chain"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << r.err;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

// calibrate --write without --yes: the straight pose needs a person at a terminal. Standard
// input not a terminal: refused before the bus. A terminal at end of input (^D): refused.
TEST(CliEdges, CalibrateWithoutConfirmationWritesNothing) {
  const std::string cfg = copy_of_shipped("calibrate.yaml");
  const std::string chain = tmp("calibrate-chain.yaml");
  std::ofstream(chain) << "ids: 1-8\nservos:\n  - {id: 2, registers: {present_position: 530}}\n";
  const std::string before = slurp(cfg);
  {
    const int null = ::open("/dev/null", O_RDONLY);
    StdinFrom in(null);
    ::close(null);
    const CliRun r = cli({"calibrate", "--config", cfg, "--sim", "--sim-chain", chain, "--write"});
    EXPECT_EQ(r.code, kExitUsage) << r.err << r.out;
    EXPECT_NE(r.err.find("needs a terminal"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(cfg), before);
    // Without --write, end of input is no Enter either.
    const CliRun p = cli({"calibrate", "--config", cfg, "--sim", "--sim-chain", chain});
    EXPECT_EQ(p.code, kExitUsage) << p.err << p.out;
    EXPECT_NE(p.err.find("ended before Enter"), std::string::npos) << p.err;
    EXPECT_EQ(p.out.find("servos:"), std::string::npos) << p.out;
  }
  {
    // A terminal whose user pressed ^D.
    const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
    ASSERT_GE(master, 0);
    ASSERT_EQ(::grantpt(master), 0);
    ASSERT_EQ(::unlockpt(master), 0);
    const int slave = ::open(::ptsname(master), O_RDWR | O_NOCTTY);
    ASSERT_GE(slave, 0);
    ASSERT_EQ(::write(master, "\x04", 1), 1);
    StdinFrom in(slave);
    const CliRun r = cli({"calibrate", "--config", cfg, "--sim", "--sim-chain", chain, "--write"});
    EXPECT_EQ(r.code, kExitUsage) << r.err << r.out;
    EXPECT_NE(r.err.find("ended before Enter"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(cfg), before);
    ::close(slave);
    ::close(master);
  }
  fs::remove(cfg);
  fs::remove(chain);
}

// --write through a symbolic link: the target changes (atomically, beside it), the link stays,
// and the log names the file that changed.
TEST(CliEdges, CalibrateWriteThroughASymlinkChangesTheTarget) {
  const std::string target = copy_of_shipped("target.yaml");
  const std::string link = tmp("link.yaml");
  const std::string chain = tmp("link-chain.yaml");
  fs::remove(link);
  fs::create_symlink(target, link);
  std::ofstream(chain) << "ids: 1-8\nservos:\n  - {id: 2, registers: {present_position: 530}}\n";
  const CliRun r =
      cli({"calibrate", "--config", link, "--sim", "--sim-chain", chain, "--yes", "--write"});
  EXPECT_EQ(r.code, kExitOk) << r.err << r.out;
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(fs::read_symlink(link), target);
  EXPECT_NE(slurp(target).find("  - {id: 2, offset: 18, direction: 1}"), std::string::npos);
  EXPECT_NE(
      (r.err + r.out)
          .find("offsets written to " + fs::canonical(target).string() + " (the target of " + link),
      std::string::npos)
      << r.err << r.out;
  for (const auto& e : fs::directory_iterator(fs::path(target).parent_path())) {
    EXPECT_EQ(e.path().string().rfind(target + ".", 0), std::string::npos) << e.path();
  }
  for (const auto& p : {target, link, chain}) fs::remove(p);
}

// The real binary: SIGINT or SIGTERM while it plans a long gait (a 600 s paper profile, seconds
// of checking) ends it at once with the usual message of a stop during start-up, exit 0.
TEST(CliEdges, TheRealBinaryStopsPromptlyOnASignalDuringPlanning) {
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::string out = tmp("plan-signal.out");
    const std::string err = tmp("plan-signal.err");
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(o, STDOUT_FILENO);
      ::dup2(e, STDERR_FILENO);
      const std::string cfg = shipped();
      ::execl(SNAKE3_BIN, SNAKE3_BIN, "run", "--config", cfg.c_str(), "--sim", "--set",
              "gait.profile=paper", "--set", "gait.duration=600", "--set", "gait.accel=0.001",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    // Until it logs that it plans (its handlers are installed before), then the signal.
    const auto start = std::chrono::steady_clock::now();
    while (slurp(err).find("planning: checking") == std::string::npos &&
           std::chrono::steady_clock::now() - start < std::chrono::seconds(10)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ::kill(pid, sig);
    const auto signalled = std::chrono::steady_clock::now();
    int status = 0;
    pid_t done = 0;
    while ((done = ::waitpid(pid, &status, WNOHANG)) == 0 &&
           std::chrono::steady_clock::now() - signalled < std::chrono::seconds(5)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
    if (done == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
    }
    ASSERT_EQ(done, pid) << "still planning 5 s after signal " << sig << "\n" << slurp(err);
    ASSERT_TRUE(WIFEXITED(status)) << sig;
    EXPECT_EQ(WEXITSTATUS(status), kExitOk) << slurp(err);
    EXPECT_LT(took, 1.0) << sig;
    EXPECT_NE(slurp(out).find("stopped by signal during start-up, torque never enabled"),
              std::string::npos)
        << slurp(out) << slurp(err);
    EXPECT_NE(slurp(err).find("planning stopped by a signal"), std::string::npos) << slurp(err);
    fs::remove(out);
    fs::remove(err);
  }
}

}  // namespace
}  // namespace snake3::app
