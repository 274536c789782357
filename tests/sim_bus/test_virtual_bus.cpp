// VirtualBus / VirtualPort: the in-process transport. Wire time, return delay, the simulated
// clock advanced by reads, echo, and every fault, deterministic with a seed.
#include <gtest/gtest.h>

#include "raw_master.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim {
namespace {

using namespace std::chrono_literals;
using test::Bytes;
using test::hex;
using test::packet;

std::unique_ptr<VirtualBus> make_bus(ChainConfig cfg) {
  auto bus = std::make_unique<VirtualBus>(cfg);
  EXPECT_TRUE(bus->port().open("sim:", cfg.bus_baud));
  return bus;
}

Bytes tx(VirtualBus& b, const Bytes& out, std::chrono::microseconds timeout = 5ms) {
  return test::transact(b.port(), b.clock(), out, timeout);
}

TEST(VirtualPort, ClosedPortRefusesIo) {
  VirtualBus bus(ChainConfig::with_ids({1}));
  std::uint8_t buf[4];
  EXPECT_EQ(bus.port().write(buf).error(), hal::SerialError::kNotOpen);
  EXPECT_EQ(bus.port().read(buf, 1ms).error(), hal::SerialError::kNotOpen);
  EXPECT_FALSE(bus.port().is_open());
  ASSERT_TRUE(bus.port().open("sim:", 1'000'000));
  EXPECT_TRUE(bus.port().is_open());
  EXPECT_EQ(bus.port().set_baud(0).error(), hal::SerialError::kBadBaud);
}

TEST(VirtualPort, WriteTakesWireTimeAndDrainWaitsForIt) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  const Bytes sync(48, 0x00);  // the size of an 8-servo goal+speed SYNC_WRITE
  ASSERT_TRUE(bus->port().write(sync));
  EXPECT_EQ(bus->clock().now(), 0ns);  // write() queues, like a UART driver
  ASSERT_TRUE(bus->port().drain_output());
  EXPECT_EQ(bus->clock().now(), 480us);  // 48 bytes x 10 bits at 1 Mbps
}

TEST(VirtualPort, ABackToBackWriteQueuesBehindTheFirst) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  ASSERT_TRUE(bus->port().write(Bytes(10, 0)));
  ASSERT_TRUE(bus->port().write(Bytes(10, 0)));
  EXPECT_EQ(bus->virtual_port().tx_busy_until(), 200us);
}

TEST(VirtualPort, ReadAdvancesTimeToTheFirstReplyByte) {
  auto cfg = ChainConfig::with_ids({1});
  cfg.servos[0].registers = {{reg::kReturnDelayTime, 0}};
  auto bus = make_bus(cfg);
  ASSERT_TRUE(bus->port().write(packet(1, inst::kPing)));
  std::uint8_t b[16];
  auto r = bus->port().read(b, 10ms);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 1U);
  // 6 bytes out (60 µs) + 20 µs latency + the first byte (10 µs).
  EXPECT_EQ(bus->clock().now(), 90us);
  EXPECT_EQ(b[0], 0xFF);
}

TEST(VirtualPort, ReadReturnsZeroAtTheDeadlineWhenNothingComes) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  ASSERT_TRUE(bus->port().write(packet(9, inst::kPing)));
  std::uint8_t b[16];
  auto r = bus->port().read(b, 3ms);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 0U);
  EXPECT_EQ(bus->clock().now(), 3ms);
}

TEST(VirtualPort, FlushInputDiscardsWhatArrived) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  ASSERT_TRUE(bus->port().write(packet(1, inst::kPing)));
  bus->clock().sleep_until(5ms);
  ASSERT_TRUE(bus->port().flush_input());
  std::uint8_t b[16];
  EXPECT_EQ(bus->port().read(b, 6ms).value_or(99), 0U);
}

TEST(VirtualPort, EchoModeHearsItsOwnBytesFirst) {
  auto cfg = ChainConfig::with_ids({1});
  cfg.echo = true;
  auto bus = make_bus(cfg);
  const Bytes ping = packet(1, inst::kPing);
  ASSERT_TRUE(bus->port().write(ping));
  Bytes got;
  std::uint8_t b[32];
  while (got.size() < 12) {
    auto r = bus->port().read(b, 5ms);
    if (!r || *r == 0) break;
    got.insert(got.end(), b, b + *r);
  }
  EXPECT_EQ(got, hex("FF FF 01 02 01 FB FF FF 01 02 00 FC"));
}

TEST(VirtualBus, SleepingOnTheClockMovesTheServos) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  tx(*bus, packet(1, inst::kWrite, {24, 1}));
  tx(*bus, packet(1, inst::kWrite, {30, 0x00, 0x03}));
  bus->clock().sleep_until(1s);
  EXPECT_EQ(bus->servo(1)->reg(reg::kPresentPosition), 0x300);
}

TEST(VirtualBus, EightServoTickFitsTheWireBudget) {
  // One SYNC_WRITE + eight READ(36, 6) at return delay 0: about 2.3 ms (reference budget).
  auto cfg = ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
  for (auto& s : cfg.servos) s.registers = {{reg::kReturnDelayTime, 0}};
  auto bus = make_bus(cfg);
  Bytes sync_params{30, 4};
  for (std::uint8_t id = 1; id <= 8; ++id) {
    for (std::uint8_t x : {id, std::uint8_t{0}, std::uint8_t{2}, std::uint8_t{0}, std::uint8_t{1}})
      sync_params.push_back(x);
  }
  const auto t0 = bus->clock().now();
  ASSERT_TRUE(bus->port().write(packet(kBroadcast, inst::kSyncWrite, sync_params)));
  for (std::uint8_t id = 1; id <= 8; ++id) {
    EXPECT_EQ(tx(*bus, packet(id, inst::kRead, {36, 6})).size(), 12U);
  }
  const auto dt = bus->clock().now() - t0;
  EXPECT_EQ(dt, 480us + 8 * 220us);
}

TEST(VirtualBus, ReplyDelayFaultAddsToTheReturnDelay) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  bus->delay_replies(2ms);
  const auto t0 = bus->clock().now();
  EXPECT_EQ(tx(*bus, packet(1, inst::kPing), 5ms).size(), 6U);
  EXPECT_EQ(bus->clock().now() - t0, 60us + 500us + 2ms + 60us);
}

TEST(VirtualBus, SilentAtATime) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  bus->silence(1, 10ms);
  EXPECT_EQ(tx(*bus, packet(1, inst::kPing)).size(), 6U);
  bus->clock().sleep_until(10ms);
  EXPECT_TRUE(tx(*bus, packet(1, inst::kPing)).empty());
}

TEST(VirtualBus, StuckServoStopsMoving) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  tx(*bus, packet(1, inst::kWrite, {18, 0}));  // no shutdown: watch it stay
  tx(*bus, packet(1, inst::kWrite, {24, 1}));
  tx(*bus, packet(1, inst::kWrite, {30, 0xFF, 0x03}));
  bus->stick(1, 100ms);
  bus->clock().sleep_until(1s);
  const auto p = bus->servo(1)->reg(reg::kPresentPosition);
  EXPECT_GT(p, 512);
  EXPECT_LT(p, 1023);
  EXPECT_EQ(bus->servo(1)->reg(reg::kMoving), 1);
  EXPECT_EQ(bus->servo(1)->reg(reg::kPresentSpeed), 0);
}

// Another program writes Torque Enable 0 mid-move: the servo stops where it is and reports
// torque off; its other RAM (goal, moving speed, LED) is untouched; the master can turn it on.
TEST(VirtualBus, TorqueOffAtATimeLeavesTheServoLimpWhereItIs) {
  auto bus = make_bus(ChainConfig::with_ids({1, 2}));
  tx(*bus, packet(0xFE, inst::kWrite, {32, 100, 0}));      // Moving Speed 100 (~66 units/s)
  tx(*bus, packet(0xFE, inst::kWrite, {30, 0x00, 0x03}));  // Goal 768
  tx(*bus, packet(0xFE, inst::kWrite, {24, 1}));
  bus->torque_off(2, 500ms);
  bus->clock().sleep_until(499ms);
  EXPECT_EQ(bus->servo(2)->reg(reg::kTorqueEnable), 1);
  bus->clock().sleep_until(600ms);
  EXPECT_EQ(bus->servo(2)->reg(reg::kTorqueEnable), 0);
  EXPECT_EQ(bus->servo(1)->reg(reg::kTorqueEnable), 1);  // only the one servo
  const auto stopped_at = bus->servo(2)->reg(reg::kPresentPosition);
  EXPECT_GT(stopped_at, 512 + 20);
  EXPECT_LT(stopped_at, 768);
  bus->clock().sleep_until(1500ms);
  EXPECT_EQ(bus->servo(2)->reg(reg::kPresentPosition), stopped_at);  // limp: no longer moving
  EXPECT_GT(bus->servo(1)->reg(reg::kPresentPosition), stopped_at);  // the other still moves
  EXPECT_EQ(bus->servo(2)->reg(reg::kGoalPosition), 768);            // RAM otherwise kept
  EXPECT_EQ(bus->servo(2)->reg(reg::kMovingSpeed), 100);
  // Read back over the wire as the firmware would: READ(24, 1) -> 0.
  EXPECT_EQ(tx(*bus, packet(2, inst::kRead, {24, 1})), hex("FF FF 02 03 00 00 FA"));
  tx(*bus, packet(2, inst::kWrite, {24, 1}));
  EXPECT_EQ(bus->servo(2)->reg(reg::kTorqueEnable), 1);
}

// A brown-out: torque off, goal = present, every RAM register back to its power-on value, the
// EEPROM (ID, baud, limits, return delay) kept.
TEST(VirtualBus, BrownoutResetsTheRamAndKeepsTheEeprom) {
  auto cfg = ChainConfig::with_ids({1});
  cfg.servos[0].registers = {{reg::kReturnDelayTime, 10}, {reg::kCwAngleLimit, 100}};
  auto bus = make_bus(cfg);
  tx(*bus, packet(1, inst::kWrite, {32, 200, 0}));      // Moving Speed 200
  tx(*bus, packet(1, inst::kWrite, {34, 0x00, 0x02}));  // Torque Limit 512
  tx(*bus, packet(1, inst::kWrite, {25, 1}));           // LED on
  tx(*bus, packet(1, inst::kWrite, {28, 64, 64}));      // compliance slopes
  tx(*bus, packet(1, inst::kWrite, {30, 0x00, 0x03}));  // Goal 768
  tx(*bus, packet(1, inst::kWrite, {24, 1}));
  bus->brownout(1, 300ms);
  bus->clock().sleep_until(299ms);
  EXPECT_EQ(bus->servo(1)->reg(reg::kTorqueEnable), 1);
  bus->clock().sleep_until(310ms);
  const Ax12Servo& s = *bus->servo(1);
  EXPECT_EQ(s.reg(reg::kTorqueEnable), 0);
  EXPECT_EQ(s.reg(reg::kLed), 0);
  EXPECT_EQ(s.reg(reg::kMovingSpeed), 0);
  EXPECT_EQ(s.reg(reg::kTorqueLimit), s.reg(reg::kMaxTorque));  // 1023, not the 512 written
  EXPECT_EQ(s.reg(reg::kCwComplianceSlope), 32);
  EXPECT_EQ(s.reg(reg::kCcwComplianceSlope), 32);
  const auto present = s.reg(reg::kPresentPosition);
  EXPECT_GT(present, 512);
  EXPECT_LT(present, 768);
  EXPECT_EQ(s.reg(reg::kGoalPosition), present);  // holds where it was
  EXPECT_EQ(s.reg(reg::kId), 1);                  // EEPROM kept
  EXPECT_EQ(s.reg(reg::kReturnDelayTime), 10);
  EXPECT_EQ(s.reg(reg::kCwAngleLimit), 100);
  EXPECT_EQ(tx(*bus, packet(1, inst::kPing)), hex("FF FF 01 02 00 FC"));  // still answers
}

TEST(VirtualBus, VanishedBusIsDisconnected) {
  auto bus = make_bus(ChainConfig::with_ids({1}));
  bus->vanish(2ms);
  EXPECT_EQ(tx(*bus, packet(1, inst::kPing)).size(), 6U);
  std::uint8_t b[8];
  auto r = bus->port().read(b, 10ms);  // the bus goes away while we wait
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), hal::SerialError::kDisconnected);
  EXPECT_EQ(bus->clock().now(), 2ms);
  EXPECT_EQ(bus->port().write(b).error(), hal::SerialError::kDisconnected);
  bus->port().close();
  EXPECT_EQ(bus->port().open("sim:", 1'000'000).error(), hal::SerialError::kOpenFailed);
}

// The fault draws: same seed, same run; another seed, another run; the rate near p.
std::vector<int> reply_pattern(std::uint64_t seed, double drop, double corrupt) {
  auto cfg = ChainConfig::with_ids({1});
  cfg.seed = seed;
  cfg.faults.drop_probability = drop;
  cfg.faults.corrupt_probability = corrupt;
  cfg.servos[0].registers = {{reg::kReturnDelayTime, 0}};
  auto bus = make_bus(cfg);
  std::vector<int> pattern;
  for (int i = 0; i < 400; ++i) {
    const Bytes r = tx(*bus, packet(1, inst::kPing), 1ms);
    pattern.push_back(r.empty() ? 0 : (r == hex("FF FF 01 02 00 FC") ? 1 : 2));
    bus->clock().sleep_until(bus->clock().now() + 1ms);  // let garbage drain
    (void)bus->port().flush_input();
  }
  return pattern;
}

TEST(Faults, DropIsDeterministicWithASeed) {
  const auto a = reply_pattern(7, 0.25, 0.0);
  EXPECT_EQ(a, reply_pattern(7, 0.25, 0.0));
  EXPECT_NE(a, reply_pattern(8, 0.25, 0.0));
  const auto lost = std::count(a.begin(), a.end(), 0);
  EXPECT_GT(lost, 60);
  EXPECT_LT(lost, 140);
  EXPECT_EQ(std::count(a.begin(), a.end(), 2), 0);
}

TEST(Faults, CorruptIsDeterministicWithASeed) {
  const auto a = reply_pattern(3, 0.0, 0.05);
  EXPECT_EQ(a, reply_pattern(3, 0.0, 0.05));
  // 6 bytes at 5 %: ~26 % of replies are hit.
  const auto bad = std::count(a.begin(), a.end(), 2) + std::count(a.begin(), a.end(), 0);
  EXPECT_GT(bad, 60);
  EXPECT_LT(bad, 160);
}

TEST(Faults, ConfigFaultsAreTheSameAsCalls) {
  auto cfg = ChainConfig::with_ids({1, 2});
  cfg.faults.silent.push_back({2, 5ms});
  cfg.faults.alarms.push_back({1, AlarmKind::kOverheat, 1ms});
  auto bus = make_bus(cfg);
  bus->clock().sleep_until(6ms);
  EXPECT_EQ(tx(*bus, packet(1, inst::kPing)), hex("FF FF 01 02 04 F8"));
  EXPECT_TRUE(tx(*bus, packet(2, inst::kPing)).empty());
}

TEST(Faults, TorqueOffAndBrownoutFromTheConfigAreTheSameAsCalls) {
  auto cfg = ChainConfig::with_ids({1, 2, 3});
  cfg.faults.torque_off.push_back({2, 50ms});
  cfg.faults.brownout.push_back({3, 50ms});
  auto bus = make_bus(cfg);
  tx(*bus, packet(0xFE, inst::kWrite, {25, 1}));  // LED on everywhere
  tx(*bus, packet(0xFE, inst::kWrite, {24, 1}));
  ASSERT_LT(bus->clock().now(), 50ms);  // both writes landed before the faults
  bus->clock().sleep_until(60ms);
  EXPECT_EQ(bus->servo(1)->reg(reg::kTorqueEnable), 1);
  EXPECT_EQ(bus->servo(2)->reg(reg::kTorqueEnable), 0);
  EXPECT_EQ(bus->servo(2)->reg(reg::kLed), 1);  // torque off alone leaves the LED
  EXPECT_EQ(bus->servo(3)->reg(reg::kTorqueEnable), 0);
  EXPECT_EQ(bus->servo(3)->reg(reg::kLed), 0);  // the brown-out resets it
}

TEST(Faults, AWholeRunIsReproducible) {
  const auto run = [] {
    auto cfg = ChainConfig::with_ids({1, 2, 3});
    cfg.seed = 11;
    cfg.faults.drop_probability = 0.1;
    cfg.faults.corrupt_probability = 0.01;
    auto bus = make_bus(cfg);
    Bytes trace;
    tx(*bus, packet(kBroadcast, inst::kWrite, {24, 1}));
    for (int tick = 0; tick < 100; ++tick) {
      const std::uint16_t goal = static_cast<std::uint16_t>(300 + 4 * tick);
      tx(*bus, packet(kBroadcast, inst::kSyncWrite,
                      {30, 2, 1, static_cast<std::uint8_t>(goal & 0xFF),
                       static_cast<std::uint8_t>(goal >> 8), 2, 0, 2, 3, 0, 1}));
      for (std::uint8_t id = 1; id <= 3; ++id) {
        const Bytes r = tx(*bus, packet(id, inst::kRead, {36, 6}), 2ms);
        trace.insert(trace.end(), r.begin(), r.end());
      }
      bus->clock().sleep_until(hal::Nanos{(tick + 1) * 10ms});
    }
    return trace;
  };
  EXPECT_EQ(run(), run());
}

// The protocol violations of FaultConfig (what `snake3 conformance` must catch), each on its
// servo only: a reply without the return delay, a reply to a broadcast, bad checksums.
TEST(VirtualBusFaults, ProtocolViolationsOnTheirServoOnly) {
  ChainConfig cfg = ChainConfig::with_ids({1, 2, 3});
  cfg.faults.ignore_return_delay = {1};
  cfg.faults.answer_broadcast = {2};
  cfg.faults.bad_checksum = {{3, 1.0}};
  VirtualBus b(cfg);
  ASSERT_TRUE(b.port().open("sim:", 1'000'000));
  // Factory return delay 500 us: ID 1 answers in its minimum latency, ID 2 keeps the delay.
  for (const std::uint8_t id : {std::uint8_t{1}, std::uint8_t{2}}) {
    const auto t0 = b.clock().now();
    const Bytes r = tx(b, test::packet(id, 0x01));
    ASSERT_EQ(r, (Bytes{0xFF, 0xFF, id, 0x02, 0x00, static_cast<std::uint8_t>(~(id + 2) & 0xFF)}));
    const auto took = b.clock().now() - t0;
    if (id == 1) {
      EXPECT_LT(took, 200us);
    } else {
      EXPECT_GT(took, 500us);
    }
  }
  // A broadcast READ: only ID 2 answers (with its own ID).
  const Bytes br = tx(b, test::packet(0xFE, 0x02, {43, 1}));
  ASSERT_EQ(br.size(), 7U);
  EXPECT_EQ(br[2], 2);
  // ID 3: every reply's checksum is wrong (probability 1), the rest of it right.
  const Bytes bad = tx(b, test::packet(3, 0x01));
  ASSERT_EQ(bad.size(), 6U);
  EXPECT_EQ(bad[2], 3);
  EXPECT_NE(bad[5], 0xFA);
  EXPECT_EQ(b.chain().stats().bad_checksums, 1U);
}

}  // namespace
}  // namespace snake3::sim
