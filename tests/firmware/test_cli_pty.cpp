// The real build/bin/snake3 as a subprocess: configuration and flag errors (exit 2 naming the
// key or flag), and runs against build/bin/dxl-sim over a pty: the gait (exit 0, telemetry),
// a missing servo (exit 5 naming it), a limit-breaking gait (exit 4, no goal ever on the wire:
// dxl-sim --log), SIGINT (rest, exit 0), a silent servo and a vanishing bus (exit 3). With
// MuJoCo, `--sim` on sim.backend: physics (travel, CoM telemetry, determinism, overload).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/pty_child.hpp"

namespace {

using namespace std::chrono_literals;
using namespace snake3_test;

// A pty on a shared, loaded host wakes a reader milliseconds late at times: a reply margin for
// it (as for a USB adapter's latency timer), not for a real UART.
const std::string kPtyMargin = "bus.reply_margin_us=20000";
// For the same reason a tick may start more than the default loop.max_stall_s (0.1 s) after its
// slot: the stall bound is lifted with the budget (tests/firmware/test_signals_pty.cpp tests it).
const std::string kStallBound = "loop.max_stall_s=10";

struct BadInput {
  std::vector<std::string> args;
  std::string named;  // the message must name this key or flag
};

TEST(CliErrors, BadConfigurationsAndFlagsAreExit2NamingTheKey) {
  const std::vector<BadInput> cases = {
      {{"run", "--config", kConfig, "--sim", "--set", "gait.alpha=abc"}, "gait.alpha"},
      {{"run", "--config", kConfig, "--sim", "--set", "loop.bogus=1"}, "loop.bogus"},
      {{"run", "--config", kConfig, "--sim", "--set", "servos.3.id=1"}, "servos"},
      {{"run", "--config", kConfig, "--sim", "--rate", "abc"}, "loop.rate_hz"},
      {{"run", "--config", kConfig, "--sim", "--rate", "0"}, "loop.rate_hz"},
      {{"run", "--config", kConfig, "--sim", "--on-fault", "explode"}, "--on-fault"},
      {{"run", "--config", kConfig, "--sim", "--duration", "-1"}, "--duration"},
      {{"run", "--config", kConfig, "--sim", "--bogus"}, "--bogus"},
      {{"run", "--config", kConfig}, "--sim"},
      {{"run", "--config", kConfig, "--sim", "--port", "/dev/null"}, "--port"},
      {{"run", "--sim"}, "--config"},
      {{"run", "--config", "/nonexistent.yaml", "--sim"}, "/nonexistent.yaml"},
      {{"set-baud", "--config", kConfig, "--sim", "--to", "300000"}, "--to"},
      {{"set-id", "--sim", "--from", "1"}, "--to"},
      {{"nonsense"}, "nonsense"},
  };
  for (const auto& c : cases) {
    const auto r = run_snake3(c.args, 20s);
    std::string cmd;
    for (const auto& a : c.args) cmd += a + " ";
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << cmd << "\nstderr: " << r.err;
  }
}

TEST(CliErrors, EveryCommandHasHelp) {
  for (const char* cmd : {"run", "relax", "set-id", "set-baud", "calibrate", "scan", "plan"}) {
    const auto r = run_snake3({cmd, "--help"}, 10s);
    EXPECT_EQ(r.code, 0) << cmd;
    EXPECT_NE(r.out.find("usage: snake3"), std::string::npos) << cmd << ": " << r.out;
  }
  const auto v = run_snake3({"--version"}, 10s);
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("snake3 ", 0), 0U);
}

TEST(CliSim, TheMainJobRunsTheGaitAndPrintsTheSummary) {
  const auto csv = tmp("main.csv");
  const auto r = run_snake3({"run", "--config", kConfig, "--sim", "--telemetry", csv}, 60s);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* field :
       {"duration", "loop rate", "lateness", "peak goal", "peak predicted", "peak measured",
        "packets", "timeouts", "checksum errors", "bus time/tick", "telemetry"}) {
    EXPECT_NE(r.out.find(field), std::string::npos) << field << "\n" << r.out;
  }
  EXPECT_NE(r.out.find(csv), std::string::npos);
  EXPECT_GT(std::count(std::istreambuf_iterator<char>(std::ifstream(csv).rdbuf()), {}, '\n'), 2000);
  std::filesystem::remove(csv);
}

// The simple backend's servos carry the planner's inverse dynamics of the body: 0.6 kg links at
// the shipped gait are refused for torque (exit 4), and run anyway they overload a servo (its
// Overload bit among the fault rules): exit 3, as on the physics backend.
TEST(CliSim, ARefusedGaitRunWithNoPlanCheckOverloadsTheSimpleBackendAndIsExit3) {
  const std::vector<std::string> gait = {
      "run", "--config", kConfig, "--sim", "--set", "robot.link_mass=0.6", "--duration", "8"};
  const auto refused = run_snake3(gait, 60s);
  EXPECT_EQ(refused.code, 4) << refused.err;
  auto unchecked = gait;
  unchecked.emplace_back("--no-plan-check");
  const auto r = run_snake3(unchecked, 60s);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("overload"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("fault (exit 3)"), std::string::npos) << r.out;
}

// dxl-sim with --wire-timing holds each reply for its return delay and wire time. A shared,
// loaded test host (ctest -j, sanitizers) misses 10 ms deadlines at times: the lateness budget is
// raised here, the fault rules for it have their own tests (test_faults_sim).
TEST(CliPty, TheGaitRunsOverAPtyAgainstDxlSim) {
  DxlSim sim({"--ids", "1-8", "--wire-timing"}, "sim-gait");
  const auto csv = tmp("pty.csv");
  const auto r = run_snake3(
      {"run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin, "--set", kLatenessBudget,
       "--set", kStallBound, "--duration", "4", "--telemetry", csv, "--no-rt"},
      60s);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("finished"), std::string::npos) << r.out;
  std::ifstream f(csv);
  std::string line;
  int rows = -1;
  while (std::getline(f, line)) ++rows;
  // 4 s at 100 Hz is 400 ticks; a loaded host skips late ticks (absolute deadlines, no
  // catch-up burst), so only "most of them" is asserted here: rates are benchmarks' business.
  EXPECT_GE(rows, 200);
  std::filesystem::remove(csv);
}

TEST(CliPty, AMissingServoIsExit5NamingIt) {
  DxlSim sim({"--ids", "1-7"}, "sim-missing");
  const auto r = run_snake3(
      {"run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin, "--no-rt"}, 30s);
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_NE(r.err.find("servo 8 did not answer"), std::string::npos) << r.err;
}

TEST(CliPty, ALimitBreakingGaitIsExit4AndNoGoalIsEverSent) {
  const auto log = tmp("refused.log");
  {
    DxlSim sim({"--ids", "1-8", "--log", log}, "sim-refused");
    const auto r = run_snake3({"run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin,
                               "--no-rt", "--set", "gait.alpha=1.2"},
                              30s);
    EXPECT_EQ(r.code, 4) << r.err;
    EXPECT_NE(r.err.find("reduce gait.alpha"), std::string::npos) << r.err;
  }
  // The gait is planned before the bus is touched: the refusal comes before the first byte.
  const auto text = slurp(log);
  EXPECT_EQ(text.find("PING"), std::string::npos) << text;
  EXPECT_EQ(text.find("SYNC_WRITE"), std::string::npos) << text;
  EXPECT_EQ(text.find("addr=30"), std::string::npos) << "a goal write reached the bus";
  std::filesystem::remove(log);
}

TEST(CliPty, SigintBringsTheGaitToRestAndExits0) {
  DxlSim sim({"--ids", "1-8", "--wire-timing"}, "sim-sigint");
  Child c({kSnake3, "run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin, "--set",
           kLatenessBudget, "--set", kStallBound, "--duration", "60", "--no-rt"},
          "snake3-sigint");
  // Start-up (planning 60 s of gait) takes seconds under qemu: signal once the loop runs.
  ASSERT_TRUE(wait_for_log(c, "approach to the first pose", 120s)) << slurp(c.err);
  std::this_thread::sleep_for(1s);
  c.signal(SIGINT);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(c.wait(10s), 0) << slurp(c.err);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  EXPECT_NE(slurp(c.out).find("stopped by signal"), std::string::npos) << slurp(c.out);
}

// A stop signal during start-up (here: once the gait is planned, while the servos are pinged and
// configured) ends the run there with exit 0, and torque is never enabled (no write of 1 to
// Torque Enable, address 24, reaches the bus).
TEST(CliPty, SigintDuringStartUpExits0AndNeverEnablesTorque) {
  const auto log = tmp("sigint-startup.log");
  {
    // Replies 8 ms late: the servos' start-up takes about a second, so the signal lands in it.
    DxlSim sim({"--ids", "1-8", "--log", log, "--delay-us", "8000"}, "sim-sigint-startup");
    Child c({kSnake3, "run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin, "--set",
             kLatenessBudget, "--set", kStallBound, "--duration", "200", "--no-rt"},
            "snake3-sigint-startup");
    ASSERT_TRUE(wait_for_log(c, "gait planned", 60s)) << slurp(c.err);
    c.signal(SIGINT);
    EXPECT_EQ(c.wait(120s), 0) << slurp(c.err);
    EXPECT_NE(slurp(c.out).find("stopped by signal during start-up"), std::string::npos)
        << slurp(c.out) << slurp(c.err);
    EXPECT_EQ(slurp(c.err).find("torque on"), std::string::npos) << slurp(c.err);
  }
  const auto text = slurp(log);
  // Torque on is one SYNC_WRITE to address 24 (or a WRITE of 01 there): neither is in the log.
  EXPECT_EQ(text.find("addr=24 len="), std::string::npos) << text;
  EXPECT_EQ(text.find("addr=24 data=01"), std::string::npos) << text;
  EXPECT_EQ(text.find("addr=30"), std::string::npos) << "a goal write reached the bus";
  std::filesystem::remove(log);
}

TEST(CliPty, ASilentServoIsExit3NamingItAndTheTime) {
  DxlSim sim({"--ids", "1-8", "--silent", "3@3"}, "sim-silent");
  const auto r = run_snake3({"run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin,
                             "--set", kLatenessBudget, "--set", kStallBound, "--no-rt"},
                            30s);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("servo 3 (joint 3): no reply"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("at t = "), std::string::npos) << r.err;
}

TEST(CliPty, AVanishingBusIsExit3) {
  // Vanishing after the start-up, which takes longer emulated.
  DxlSim sim({"--ids", "1-8", "--vanish-at", std::to_string(3 * emulation_factor())}, "sim-vanish");
  const auto r = run_snake3({"run", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin,
                             "--set", kLatenessBudget, "--set", kStallBound, "--no-rt"},
                            30s);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("fault"), std::string::npos) << r.err;
}

TEST(CliPty, SetBaudMovesEveryServoAndThePort) {
  DxlSim sim({"--ids", "1-8"}, "sim-baud");
  const auto r = run_snake3(
      {"set-baud", "--config", kConfig, "--port", sim.pty, "--set", kPtyMargin, "--to", "57600"},
      90s);
  // dxl-sim's bus rate is fixed at start (a pty has no line rate): after the change the servos
  // hear a 1 Mbps master no more, so the verification pings fail and say where they are.
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("at 57600 bps (new): servo none"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not found at either rate: servo 1, 2, 3, 4, 5, 6, 7, 8"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("snake3 set-baud --recover --to 57600"), std::string::npos) << r.err;
}

// The board profile's migration: a factory chain (1 Mbps) moved to configs/mini2440.yaml's rate
// with set-baud, against dxl-sim following the rate snake3 sets on its pty, as servos on a wire
// hear only the rate the master talks at. Before, nothing answers at the profile's rate; after,
// every servo answers there and none at 1 Mbps; the profile's own run finds the whole chain.
TEST(CliPty, SetBaudMovesAFactoryChainToTheMini2440ProfilesRate) {
  if (std::getenv("SNAKE3_UNDER_QEMU") != nullptr) {
    // 285 714 bps is a termios2 rate, which qemu-user does not pass on to the host's pty.
    GTEST_SKIP() << "qemu-user: no termios2 rates (the system test runs the profile's rate)";
  }
  const std::string profile = std::string(SNAKE3_SOURCE_DIR) + "/configs/mini2440.yaml";
  const std::string margin = "20000";
  DxlSim sim({"--ids", "1-8", "--follow-line-rate"}, "sim-mini2440");
  auto scan_at = [&](const char* bps) {
    return run_snake3(
        {"scan", "--port", sim.pty, "--baud", bps, "--ids", "1-8", "--margin-us", margin}, 30s);
  };
  const std::string eight =
      "id 1 model 12 firmware 24\nid 2 model 12 firmware 24\nid 3 model 12 firmware 24\n"
      "id 4 model 12 firmware 24\nid 5 model 12 firmware 24\nid 6 model 12 firmware 24\n"
      "id 7 model 12 firmware 24\nid 8 model 12 firmware 24\n";
  const auto before = scan_at("285714");
  EXPECT_EQ(before.code, 0) << before.err;
  EXPECT_EQ(before.out, "") << before.out;

  const auto r = run_snake3({"set-baud", "--config", profile, "--port", sim.pty, "--baud",
                             "1000000", "--set", kPtyMargin, "--to", "285714"},
                            90s);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("8 servos and the port now at 285714 bps (AX register 6, servo rate 285714 "
                       "bps, +0.0 %)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("baud: requested 1000000, driver reports 1000000"), std::string::npos)
      << r.err;

  const auto at_new = scan_at("285714");
  EXPECT_EQ(at_new.code, 0) << at_new.err;
  EXPECT_EQ(at_new.out, eight) << at_new.err;
  const auto at_old = scan_at("1000000");
  EXPECT_EQ(at_old.code, 0) << at_old.err;
  EXPECT_EQ(at_old.out, "") << at_old.out;
  // --recover finds servos already at the target, which is no documented AX-12 rate.
  const auto again = run_snake3({"set-baud", "--config", profile, "--port", sim.pty, "--set",
                                 kPtyMargin, "--recover", "--to", "285714"},
                                90s);
  EXPECT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("8 servos and the port now at 285714 bps"), std::string::npos)
      << again.out;

  // The profile itself (bus.baud 285714, no --baud): the start-up finds all eight and runs.
  const auto run =
      run_snake3({"run", "--config", profile, "--port", sim.pty, "--set", kPtyMargin, "--set",
                  kLatenessBudget, "--set", "gait.ramp=0.25", "--duration", "1", "--no-rt"},
                 90s);
  EXPECT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find("baud: requested 285714, driver reports 285714"), std::string::npos)
      << run.err;
}

// The in-process chain is one set up for the configuration it runs: with the board profile its
// servos are at 285 714 bps, so `--sim` runs the profile as it runs the robot file.
TEST(CliSim, TheMini2440ProfileRunsOnTheSimulatedChain) {
  const std::string profile = std::string(SNAKE3_SOURCE_DIR) + "/configs/mini2440.yaml";
  const auto r = run_snake3(
      {"run", "--config", profile, "--sim", "--duration", "1", "--set", "gait.ramp=0.25"}, 60s);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("finished"), std::string::npos) << r.out;
}

// The commands themselves on the in-process chain with lost replies (a --sim chain file): at
// 50 % loss set-id onto an ID in use is refused every time, and one onto a free ID succeeds; at
// 20 % loss set-baud moves the whole chain. (The chain's state afterwards is checked in
// test_maintenance_sim, which runs the same logic in process.)
TEST(CliSim, SetIdAndSetBaudUnderReplyLoss) {
  const auto chain = tmp("lossy-chain.yaml");
  for (const char* drop : {"0.5", "0.2"}) {
    {
      std::ofstream c(chain);
      c << "ids: 1-8\nseed: 3\nfaults: {drop: " << drop << "}\n";
    }
    if (std::string(drop) == "0.5") {
      for (int i = 0; i < 3; ++i) {
        const auto taken = run_snake3(
            {"set-id", "--sim", "--sim-chain", chain, "--from", "1", "--to", std::to_string(2 + i)},
            30s);
        EXPECT_EQ(taken.code, 5) << taken.err;
        EXPECT_NE(taken.err.find("already in use"), std::string::npos) << taken.err;
      }
      const auto free_id =
          run_snake3({"set-id", "--sim", "--sim-chain", chain, "--from", "1", "--to", "20"}, 30s);
      EXPECT_EQ(free_id.code, 0) << free_id.err;
      EXPECT_EQ(free_id.out, "servo 1 is now ID 20\n");
    } else {
      const auto r = run_snake3(
          {"set-baud", "--config", kConfig, "--sim", "--sim-chain", chain, "--to", "57600"}, 30s);
      EXPECT_EQ(r.code, 0) << r.err;
      EXPECT_NE(r.out.find("8 servos and the port now at 57600 bps"), std::string::npos) << r.out;
    }
  }
  std::filesystem::remove(chain);
}

// 2 Mbps is beyond the AX-12: refused by the parser (exit 2), before the port is even opened.
TEST(CliPty, SetBaudAbove1MbpsIsRefusedBeforeAnyWrite) {
  const auto log = tmp("baud-2m.log");
  {
    DxlSim sim({"--ids", "1-8", "--log", log}, "sim-baud-2m");
    const auto r =
        run_snake3({"set-baud", "--config", kConfig, "--port", sim.pty, "--to", "2000000"}, 30s);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--to: 2000000 bps: the AX-12 runs at most 1000000 bps"),
              std::string::npos)
        << r.err;
  }
  EXPECT_EQ(slurp(log).find("WRITE"), std::string::npos) << slurp(log);
  std::filesystem::remove(log);
}

// The whole round trip of calibrate --write on a copy of the shipped configuration: servos lying
// off centre (a --sim chain file), the offsets written into the copy with every other line as it
// was, the result loads, and `snake3 plan` plans it.
TEST(CliSim, CalibrateWriteEditsTheConfigurationWhichStillLoadsAndPlans) {
  const auto copy = tmp("calibrate.yaml");
  const auto chain = tmp("calibrate-chain.yaml");
  std::filesystem::copy_file(kConfig, copy, std::filesystem::copy_options::overwrite_existing);
  {
    std::ofstream c(chain);
    c << "ids: 1-8\nservos:\n  - {id: 2, registers: {present_position: 530}}\n"
         "  - {id: 7, registers: {present_position: 489}}\n";
  }
  const auto r = run_snake3(
      {"calibrate", "--config", copy, "--sim", "--sim-chain", chain, "--yes", "--write"}, 30s);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string before = slurp(kConfig), after = slurp(copy);
  std::istringstream a(before), b(after);
  int changed = 0, lines = 0;
  for (std::string la, lb; std::getline(a, la) && std::getline(b, lb); ++lines) {
    if (la == lb) continue;
    ++changed;
    EXPECT_TRUE(lb == "  - {id: 2, offset: 18, direction: 1}" ||
                lb == "  - {id: 7, offset: -23, direction: 1}")
        << lb;
  }
  EXPECT_EQ(changed, 2) << after;
  EXPECT_EQ(std::count(before.begin(), before.end(), '\n'),
            std::count(after.begin(), after.end(), '\n'));
  EXPECT_GT(lines, 50);
  const auto plan = run_snake3({"plan", "--config", copy, "--rate", "250"}, 60s);
  EXPECT_EQ(plan.code, 0) << plan.err;
  // Nothing is left beside it.
  for (const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(copy).parent_path())) {
    EXPECT_EQ(e.path().string().rfind(copy + ".", 0), std::string::npos) << e.path();
  }
  std::filesystem::remove(copy);
  std::filesystem::remove(chain);
}

#if SNAKE3_TEST_PHYSICS
// sim.backend: physics, the real binary: `snake3 run --sim` crawls the MuJoCo body,
// its summary prints the distance and the mean speed, the telemetry ends with the CoM path
// (com_x_m, com_z_m), the same run twice writes the same telemetry, and a gait the planner
// refuses, run with --no-plan-check, overloads the virtual servos: exit 3.
std::vector<std::vector<std::string>> csv_rows(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) fields.push_back(x);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    rows.push_back(std::move(fields));
  }
  return rows;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << "no column " << name;
  return static_cast<std::size_t>(it - header.begin());
}

const std::string kPhysics = "sim.backend=physics";

TEST(CliPhysics, RunOnPhysicsPrintsTravelAndSpeedAndTheTelemetryEndsWithTheCoMPath) {
  const auto csv = tmp("physics.csv");
  const auto r = run_snake3({"run", "--config", kConfig, "--sim", "--set", kPhysics, "--duration",
                             "6", "--telemetry", csv},
                            60s);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("finished"), std::string::npos) << r.out;
  // "physics: CoM travelled 61.3 mm head first in 7.32 s simulated (mean 8.4 mm/s)"
  const auto at = r.out.find("physics: CoM travelled ");
  ASSERT_NE(at, std::string::npos) << r.out;
  double mm = 0, s = 0, mean = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str() + at,
                        "physics: CoM travelled %lf mm head first in %lf s simulated (mean %lf "
                        "mm/s)",
                        &mm, &s, &mean),
            3)
      << r.out;
  EXPECT_GT(mm, 20.0);
  EXPECT_GT(s, 6.0);
  EXPECT_NEAR(mean, mm / s, 0.1);

  const auto rows = csv_rows(csv);
  ASSERT_GT(rows.size(), 600U);
  const auto& h = rows[0];
  ASSERT_GE(h.size(), 4U);
  // The CoM columns come last; every column before them is the simple backend's.
  EXPECT_EQ(h[h.size() - 4], "tick_us");
  EXPECT_EQ(h[h.size() - 3], "late_us");
  EXPECT_EQ(h[h.size() - 2], "com_x_m");
  EXPECT_EQ(h[h.size() - 1], "com_z_m");
  const std::size_t cx = column(h, "com_x_m");
  const double x0 = std::stod(rows[1][cx]), x1 = std::stod(rows.back()[cx]);
  // Head first (+x); the telemetry's travel is the summary's (the approach adds nothing: the
  // body lies still while it straightens, to well under a millimetre).
  EXPECT_GT(x1 - x0, 0.02);
  EXPECT_NEAR((x1 - x0) * 1e3, mm, 1.0);
  std::filesystem::remove(csv);
}

TEST(CliPhysics, TheSameRunTwiceWritesTheSameTelemetry) {
  const auto a = tmp("physics-a.csv"), b = tmp("physics-b.csv");
  for (const auto& csv : {a, b}) {
    const auto r = run_snake3({"run", "--config", kConfig, "--sim", "--set", kPhysics, "--duration",
                               "4", "--telemetry", csv},
                              60s);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const auto ra = csv_rows(a), rb = csv_rows(b);
  ASSERT_EQ(ra.size(), rb.size());
  ASSERT_GT(ra.size(), 400U);
  // Everything but the loop's timing columns (on the simulated clock they agree as well).
  const std::size_t tick = column(ra[0], "tick_us"), late = column(ra[0], "late_us");
  for (std::size_t k = 0; k < ra.size(); ++k) {
    ASSERT_EQ(ra[k].size(), rb[k].size()) << "row " << k;
    for (std::size_t i = 0; i < ra[k].size(); ++i) {
      if (k > 0 && (i == tick || i == late)) continue;
      ASSERT_EQ(ra[k][i], rb[k][i]) << "row " << k << " column " << ra[0][i];
    }
  }
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// 0.6 kg links (a payload) at the shipped gait: the planner refuses it for torque (~4 N·m); the
// physics needs more than 1.5 N·m too, and a virtual AX-12 trips its Overload alarm.
TEST(CliPhysics, ARefusedGaitRunWithNoPlanCheckOverloadsTheServosAndIsExit3) {
  const std::vector<std::string> gait = {"run",        "--config", kConfig, "--sim",
                                         "--set",      kPhysics,   "--set", "robot.link_mass=0.6",
                                         "--duration", "8"};
  const auto refused = run_snake3(gait, 60s);
  EXPECT_EQ(refused.code, 4) << refused.err;
  EXPECT_NE(refused.err.find("N·m"), std::string::npos) << refused.err;
  auto unchecked = gait;
  unchecked.emplace_back("--no-plan-check");
  const auto r = run_snake3(unchecked, 60s);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("--no-plan-check: the planner refuses"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("overload"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("fault (exit 3)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("physics: CoM travelled"), std::string::npos) << r.out;
}

// dxl-sim --physics (the pty daemon with the MuJoCo body, stepped to its monotonic clock) and the
// real firmware over the pty: the one-wave wide-winding gait (refused for stability) that the
// simple backend carries without a fault overloads servo 4 of the physical body: exit 3. The
// simple backend's servos carry the planner's inverse dynamics, which for this gait peak at
// ~0.64 N·m: the planner's body tips onto its next support edge quasi-statically, the physical
// one falls onto a bridge a middle servo cannot hold.
TEST(CliPhysics, OverAPtyThePhysicsDaemonOverloadsARefusedGaitTheSimpleModelCarries) {
  const std::vector<std::string> gait = {
      "--set", "gait.kn=1", "--set", "gait.alpha=1.4", "--duration", "8", "--no-plan-check"};
  std::vector<std::string> simple = {"run", "--config", kConfig, "--sim"};
  simple.insert(simple.end(), gait.begin(), gait.end());
  const auto s = run_snake3(simple, 60s);
  EXPECT_EQ(s.code, 0) << s.err;
  DxlSim sim({"--ids", "1-8", "--physics", kConfig}, "sim-physics");
  std::vector<std::string> pty = {"run",           "--config", kConfig,     "--port",
                                  sim.pty,         "--set",    kPtyMargin,  "--set",
                                  kLatenessBudget, "--set",    kStallBound, "--no-rt"};
  pty.insert(pty.end(), gait.begin(), gait.end());
  const auto r = run_snake3(pty, 60s);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("overload"), std::string::npos) << r.err;
}
#endif

}  // namespace
