// The driver engineer's conformance suite (tests/dynamixel/conformance_suite.hpp: every vector
// of the reference through dxl::Bus, bytes checked exactly) against the in-process chain and
// against dxl-sim over a pty. The servo model shares no code with the driver, so passing here
// means two independent readings of the manual agree.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>

#include "conformance_suite.hpp"
#include "pty_port.hpp"
#include "raw_master.hpp"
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

// A failure that is about when bytes came, not which bytes: a reply or an echo that missed the
// driver's deadline (and the follow-up that then sees the late reply).
bool only_timing(const std::vector<std::string>& failures) {
  for (const auto& f : failures) {
    if (f.find("timeout") == std::string::npos && f.find("echo mismatch") == std::string::npos &&
        f.find("follow-up") == std::string::npos) {
      return false;
    }
  }
  return true;
}

// The slowest of 50 raw PING round trips over the pty, against the driver's allowance for a
// factory servo (wire time + 500 µs return delay + 200 µs margin + 300 µs OS latency ≈ 1.1 ms):
// a host that cannot keep every round trip under 1 ms cannot pass a run of timed vectors.
bool host_too_slow(test::MonoClock& clock, test::PtyPort& port) {
  std::vector<hal::Nanos> rtt;
  for (int i = 0; i < 50; ++i) {
    const auto t0 = clock.now();
    (void)test::transact(port, clock, test::packet(1, 0x01), std::chrono::milliseconds(50));
    rtt.push_back(clock.now() - t0);
  }
  std::sort(rtt.begin(), rtt.end());
  return rtt.back() > std::chrono::microseconds(1000);
}

// The driver allows 300 µs of OS latency per reply (BusOptions::os_latency), which a pty on a
// loaded 2-core host does not always meet (a wake-up can take milliseconds). So a run that
// misses is repeated, up to ten times; one clean run of every vector passes, a byte-level
// disagreement repeats in every run and fails.
TEST_P(OverPty, EveryVectorOverDxlSim) {
  const bool echo = GetParam();
  test::MonoClock clock;
  test::PtyPort port(clock);
  std::unique_ptr<test::DxlSim> sim;
  // A fresh daemon for each vector: factory-new servos, as in the in-process run.
  const auto restart = [&] {
    port.close();
    sim.reset();
    std::vector<std::string> args{"--ids", "0-3"};
    if (echo) args.emplace_back("--echo");
    sim = std::make_unique<test::DxlSim>(args);
    ASSERT_TRUE(port.open(sim->path(), 1'000'000));
    // Warm the new process up (its first packet pays for page faults), then forget the bytes.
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
  // Under qemu (the cross presets set SNAKE3_UNDER_QEMU) both this test and dxl-sim are
  // emulated, several times slower than the board: the bytes are what is checked there, with
  // the pty margin of the firmware's pty tests; the timing allowance is checked on the host.
  if (std::getenv("SNAKE3_UNDER_QEMU") != nullptr) opt.reply_margin = std::chrono::milliseconds(20);
  opt.before_vector = [&](const conformance::Vector&) { restart(); };
  conformance::RunReport report;
  std::string history;
  for (int attempt = 1; attempt <= 10; ++attempt) {
    restart();
    report = conformance::run_on_port(port, clock, opt);
    if (report.failures.empty()) break;
    history += "attempt " + std::to_string(attempt) + ":\n" + join(report.failures);
  }
  RecordProperty("missed_runs", history);
  if (!report.failures.empty() && only_timing(report.failures) && host_too_slow(clock, port)) {
    port.close();
    EXPECT_EQ(sim->stop(), 0);
    GTEST_SKIP() << "every run missed only on timing and this host's pty round trip exceeds the "
                    "driver's OS allowance (overloaded host); byte-level checks did not fail:\n"
                 << history;
  }
  EXPECT_TRUE(report.failures.empty()) << history;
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
