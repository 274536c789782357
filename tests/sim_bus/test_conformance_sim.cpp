// The conformance suite's vectors (conformance/, snake3/conformance/vectors.hpp: every vector
// of the reference through dxl::Bus, bytes checked exactly) against the in-process chain and
// against dxl-sim over a pty. The servo model shares no code with the driver, so passing here
// means two independent readings of the manual agree.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>

#include "pty_port.hpp"
#include "raw_master.hpp"
#include "snake3/conformance/vectors.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim {
namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

// IDs 0..3: every vector addresses one of them (or broadcast).
ChainConfig vector_chain() {
  return ChainConfig::with_ids({0, 1, 2, 3});
}

class InProcess : public ::testing::TestWithParam<bool> {};

TEST_P(InProcess, EveryVectorOverTheVirtualBus) {
  const bool echo = GetParam();
  ChainConfig cfg = vector_chain();
  cfg.echo = echo;
  VirtualBus bus(cfg);
  ASSERT_TRUE(bus.port().open("sim:", 1'000'000));
  conformance::RunOptions opt;
  opt.allow_motion = true;
  opt.allow_eeprom = true;
  opt.echo = echo;
  // Each vector meets factory-fresh servos (the set-ID and reset vectors renumber them).
  opt.before_vector = [&bus](const conformance::Vector&) { bus.chain().refit_servos(); };
  const auto report = conformance::run_on_port(bus.port(), bus.clock(), opt);
  EXPECT_TRUE(report.failures.empty()) << join(report.failures);
  EXPECT_EQ(report.ran.size(), 12U);
}

INSTANTIATE_TEST_SUITE_P(Wiring, InProcess, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? std::string("echo") : std::string("plain");
                         });

class OverPty : public ::testing::TestWithParam<bool> {};

// Byte-level checks pass on the first attempt, every time: the driver waits for each reply as
// long as a byte-level check needs (RunOptions::reply_margin 20 ms, the pty margin of the
// firmware's pty tests), so a host that wakes late cannot turn a vector into a failure, and
// nothing is retried or skipped. The timing of replies is the timing checks' business
// (conformance/checks.hpp: measured, with a stated tolerance).
TEST_P(OverPty, EveryVectorOverDxlSim) {
  const bool echo = GetParam();
  test::MonoClock clock;
  test::PtyPort port(clock);
  std::unique_ptr<test::DxlSim> sim;
  // A fresh daemon for each vector: factory-new servos, as in the in-process run.
  const auto restart = [&] {
    port.close();
    if (sim) {
      EXPECT_EQ(sim->stop(), 0);
    }
    sim.reset();
    std::vector<std::string> args{"--ids", "0-3"};
    if (echo) args.emplace_back("--echo");
    sim = std::make_unique<test::DxlSim>(args);
    ASSERT_TRUE(port.open(sim->path(), 1'000'000));
    // Warm the new process up (its first packet pays for page faults), then forget the bytes:
    // the daemon's start, not a check.
    for (std::uint8_t id = 0; id < 4; ++id) {
      (void)test::transact(port, clock, test::packet(id, 0x01), std::chrono::milliseconds(50));
    }
    clock.sleep_until(clock.now() + std::chrono::milliseconds(20));
    (void)port.flush_input();
  };
  conformance::RunOptions opt;
  opt.allow_motion = true;
  opt.allow_eeprom = true;
  opt.echo = echo;
  opt.reply_margin = std::chrono::milliseconds(20);
  opt.before_vector = [&](const conformance::Vector&) { restart(); };
  const auto report = conformance::run_on_port(port, clock, opt);
  EXPECT_TRUE(report.failures.empty()) << join(report.failures);
  EXPECT_EQ(report.ran.size(), 12U);
  port.close();
  EXPECT_EQ(sim->stop(), 0);
}

INSTANTIATE_TEST_SUITE_P(Wiring, OverPty, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? std::string("echo") : std::string("plain");
                         });

}  // namespace
}  // namespace snake3::sim
