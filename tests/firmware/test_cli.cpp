// The command line of build/bin/snake3 in process: run_cli() with every real subcommand (help,
// usage errors) and with a probe subcommand that records what the connection flags parsed to.
#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"

namespace snake3::app {
namespace {

struct Run {
  int code = -1;
  std::string out, err;
};

Run cli(std::vector<std::string> args, std::span<const AddCommand> cmds = commands()) {
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  Run r;
  r.code = run_cli(args, cmds, "test");
  r.out = ::testing::internal::GetCapturedStdout();
  r.err = ::testing::internal::GetCapturedStderr();
  return r;
}

// `snake3 probe` with the connection flags and an ID list: its action records what they held.
ConnectionFlags g_seen;
std::string g_ids;
int g_runs = 0;
Action add_probe(CLI::App& parent) {
  auto& cmd = add_subcommand(parent, "probe", "records its flags", "[flags]");
  auto f = std::make_shared<ConnectionFlags>();
  add_connection_flags(cmd, *f);
  auto ids = std::make_shared<std::string>();
  cmd.add_option("--ids", *ids)->check(id_list(0, 253));
  return [f, ids] {
    g_seen = *f;
    g_ids = *ids;
    ++g_runs;
    return kExitOk;
  };
}
constexpr std::array<AddCommand, 1> kProbe{add_probe};

TEST(Cli, ParsesValuesInlineValuesBooleansAndRepeats) {
  g_runs = 0;
  const auto r = cli({"probe", "--port", "/dev/x", "--set=a=1", "--set", "b=2", "--sim",
                      "--baud=57600", "-v", "--ids", "1-3,7"},
                     kProbe);
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_EQ(g_runs, 1);
  EXPECT_EQ(g_seen.port, "/dev/x");
  EXPECT_EQ(g_seen.sets, (std::vector<std::string>{"a=1", "b=2"}));
  EXPECT_TRUE(g_seen.sim);
  EXPECT_FALSE(g_seen.realtime);
  EXPECT_EQ(g_seen.baud, 57600U);
  EXPECT_EQ(g_ids, "1-3,7");
}

// Every usage error: exit 2, the action never runs, and the message names the flag.
TEST(Cli, UsageErrorsAreExit2NamingTheFlag) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"probe", "--bogus"}, "--bogus"},                    // unknown flag
      {{"probe", "--port"}, "--port"},                      // missing value
      {{"probe", "--baud", "fast"}, "--baud"},              // not a number
      {{"probe", "--baud", "0"}, "--baud"},                 // out of range
      {{"probe", "--baud", "115200.5"}, "--baud"},          // not an integer
      {{"probe", "--ids", "1-300"}, "--ids"},               // an ID list out of range
      {{"probe", "--ids", "3-1"}, "--ids"},                 // a malformed ID list
      {{"probe", "--port", "a", "--port", "b"}, "--port"},  // given twice
      {{"probe", "--sim=1"}, "sim"},                        // a flag takes no value
      {{"probe", "stray"}, "stray"},                        // a stray positional
      {{"nonsense"}, "nonsense"},                           // an unknown command
  };
  for (const auto& [args, named] : cases) {
    g_runs = 0;
    const auto r = cli(args, kProbe);
    std::string cmd;
    for (const auto& a : args) cmd += a + " ";
    EXPECT_EQ(r.code, kExitUsage) << cmd;
    EXPECT_EQ(g_runs, 0) << cmd;
    EXPECT_NE(r.err.find(named), std::string::npos) << cmd << "\nstderr: " << r.err;
  }
}

TEST(Cli, TheRealCommandsRefuseBadNumbersBeforeRunning) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"scan", "--port", "/nonexistent", "--ids", "254"}, "--ids"},
      {{"scan", "--port", "/nonexistent", "--margin-us", "-5"}, "--margin-us"},
      {{"scan", "--ids", "1-8"}, "--port"},
      {{"set-id", "--sim", "--from", "1", "--to", "254"}, "--to"},
      {{"set-id", "--sim", "--from", "x", "--to", "2"}, "--from"},
      {{"set-baud", "--sim", "--to", "fast"}, "--to"},
      {{"set-baud", "--sim", "--to", "2000000"}, "--to: 2000000 bps: the AX-12 runs at most"},
      {{"run", "--sim", "--duration", "nan"}, "--duration"},
      {{"run", "--sim", "--duration", "0"}, "--duration"},
      {{"run", "--sim", "--on-fault", "explode"}, "--on-fault"},
      {{"plan", "--rate", "-1"}, "--rate"},
  };
  for (const auto& [args, named] : cases) {
    const auto r = cli(args);
    std::string cmd;
    for (const auto& a : args) cmd += a + " ";
    EXPECT_EQ(r.code, kExitUsage) << cmd;
    EXPECT_NE(r.err.find(named), std::string::npos) << cmd << "\nstderr: " << r.err;
    EXPECT_NE(r.err.find("see snake3 " + args[0] + " --help"), std::string::npos) << r.err;
  }
}

TEST(Cli, HelpAtTheTopAndPerCommandExits0AndListsTheFlags) {
  const auto top = cli({"--help"});
  EXPECT_EQ(top.code, kExitOk);
  for (const char* name :
       {"calibrate", "plan", "relax", "run", "scan", "set-baud", "set-id", "tune"}) {
    EXPECT_NE(top.out.find(name), std::string::npos) << name;
  }
  EXPECT_NE(top.out.find("exit codes: 0 done, 2 usage/config error"), std::string::npos);
  const std::vector<std::pair<std::string, std::vector<std::string>>> flags = {
    {"run",
     {"--config", "--set", "--sim", "--sim-chain", "--realtime", "--port", "--baud", "--duration",
      "--rate", "--telemetry", "--on-fault", "--no-rt", "--no-plan-check"}},
    {"scan", {"--port", "--baud", "--ids", "--all-bauds", "--echo", "--margin-us"}},
    {"set-id", {"--from", "--to", "--sim", "--port"}},
    {"set-baud", {"--to", "--recover", "--sim", "--port", "--baud"}},
    {"calibrate", {"--yes", "--write", "--config"}},
    {"relax", {"--sim", "--port", "--config"}},
    {"plan", {"--config", "--set", "--rate", "--csv", "--plot", "--plot-joints"}},
#if SNAKE3_WITH_TUNE
    {"tune",
     {"--config", "--set", "--objective", "--evals", "--budget-s", "--jobs", "--seed", "--out",
      "--csv", "--plot"}},
#else
    // The board's build: the command says it is a host tool, with no flags of its own.
    {"tune", {"host tool"}},
#endif
  };
  for (const auto& [cmd, names] : flags) {
    for (const char* h : {"--help", "-h"}) {
      const auto r = cli({cmd, h});
      EXPECT_EQ(r.code, kExitOk) << cmd;
      EXPECT_EQ(r.out.rfind("usage: snake3 " + cmd + " ", 0), 0U) << r.out;
      for (const auto& n : names) EXPECT_NE(r.out.find(n), std::string::npos) << cmd << " " << n;
    }
  }
  const auto none = cli({});
  EXPECT_EQ(none.code, kExitUsage);
  EXPECT_NE(none.out.find("usage: snake3"), std::string::npos);
  const auto v = cli({"--version"});
  EXPECT_EQ(v.code, kExitOk);
  EXPECT_EQ(v.out, "snake3 test\n");
}

TEST(Cli, IdListsAcceptRangesAndRejectJunk) {
  EXPECT_EQ(parse_id_list("1-3,7,5-5", 0, 253), (std::vector<int>{1, 2, 3, 5, 7}));
  EXPECT_EQ(parse_id_list("8,1-2,2", 0, 253), (std::vector<int>{1, 2, 8}));
  EXPECT_FALSE(parse_id_list("", 0, 253));
  EXPECT_FALSE(parse_id_list("3-1", 0, 253));
  EXPECT_FALSE(parse_id_list("1,", 0, 253));
  EXPECT_FALSE(parse_id_list("254", 0, 253));
  EXPECT_FALSE(parse_id_list("a-b", 0, 253));
  EXPECT_FALSE(parse_id_list("1.5", 0, 253));
}

}  // namespace
}  // namespace snake3::app
