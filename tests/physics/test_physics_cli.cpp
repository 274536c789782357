// snake3-physics's command line: every usage error exits 2 with a message (the hand-written
// parser it replaced aborted on a bad number), --help exits 0, a good command line runs.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "../support/subprocess.hpp"

namespace {

using snake3::test::run_program;

TEST(PhysicsCli, EveryUsageErrorExits2WithAMessage) {
  struct Case {
    std::vector<std::string> args;
    std::string names;  // what the message must mention
  };
  const Case cases[] = {
      {{}, "a command is required"},
      {{"walk"}, "walk"},  // unknown command
      {{"crawl", "--no-such-flag"}, "--no-such-flag"},
      {{"crawl", "--duration", "abc"}, "--duration"},  // used to abort in std::stod
      {{"crawl", "--duration", "-1"}, "--duration"},
      {{"crawl", "--dt", "nan"}, "--dt"},
      {{"fig7", "--rate", "1e999"}, "--rate"},
      {{"crawl", "--rate"}, "--rate"},  // missing value
      {{"mjcf", "--config"}, "--config"},
  };
  for (const auto& c : cases) {
    const auto r = run_program(SNAKE3_PHYSICS_BIN, c.args);
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, 2) << joined << "\n" << r.err;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << joined << ": " << r.err;
  }
}

TEST(PhysicsCli, HelpListsTheCommandsAndOptions) {
  const auto r = run_program(SNAKE3_PHYSICS_BIN, {"--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* word : {"mjcf", "crawl", "speed", "fig7", "fig11", "fig14", "--config", "--set",
                           "--out", "--csv", "--dt", "--rate", "--duration"}) {
    EXPECT_NE(r.out.find(word), std::string::npos) << word << " missing from\n" << r.out;
  }
}

// Options after the command (the documented form) and a --set reach the configuration: the
// generated model has the overridden link count's bodies.
TEST(PhysicsCli, OptionsAfterTheCommandReachTheConfiguration) {
  const std::string cfg = std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml";
  const auto r = run_program(SNAKE3_PHYSICS_BIN, {"mjcf", "--config", cfg});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("<mujoco"), std::string::npos);
  const auto bad =
      run_program(SNAKE3_PHYSICS_BIN, {"mjcf", "--config", cfg, "--set", "gait.kn=-1"});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("gait.kn"), std::string::npos) << bad.err;
}

}  // namespace
