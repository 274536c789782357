// The driver's bus master (snake3::dxl::Bus, written by someone else from the manual) against
// the simulated chain, healthy and under every fault: each fault comes out as the right error
// value, no call hangs (simulated time bounds every call), nothing crashes, and corrupted bytes
// are never returned as good data.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <memory>
#include <vector>

#include "snake3/dxl/bus.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim {
namespace {

using namespace std::chrono_literals;
using dxl::BusError;

class BusOnChain : public ::testing::Test {
 protected:
  void start(ChainConfig cfg, dxl::BusOptions opts = {}) {
    sim_ = std::make_unique<VirtualBus>(cfg);
    ASSERT_TRUE(sim_->port().open("sim:", cfg.bus_baud));
    opts.echo = cfg.echo;
    bus_ = std::make_unique<dxl::Bus>(sim_->port(), sim_->clock(), pin_, opts);
  }
  void start_ids(std::vector<int> ids) { start(ChainConfig::with_ids(ids)); }
  // Runs f and checks it returned within `bound` of simulated time.
  template <class F>
  auto bounded(F&& f, hal::Nanos bound = 10ms) {
    const auto t0 = sim_->clock().now();
    auto r = f();
    EXPECT_LE(sim_->clock().now() - t0, bound);
    return r;
  }
  dxl::BusResult read(std::uint8_t id, std::uint8_t addr, std::span<std::uint8_t> out) {
    return bounded([&] { return bus_->read(id, addr, out); });
  }
  dxl::BusResult write1(std::uint8_t id, std::uint8_t addr, std::uint8_t v) {
    const std::uint8_t d[] = {v};
    return bounded([&] { return bus_->write(id, addr, d); });
  }
  dxl::BusResult write2(std::uint8_t id, std::uint8_t addr, std::uint16_t v) {
    const std::uint8_t d[] = {static_cast<std::uint8_t>(v & 0xFF),
                              static_cast<std::uint8_t>(v >> 8)};
    return bounded([&] { return bus_->write(id, addr, d); });
  }

  hal::NoDirectionPin pin_;
  std::unique_ptr<VirtualBus> sim_;
  std::unique_ptr<dxl::Bus> bus_;
};

TEST_F(BusOnChain, HealthyChainEveryOperation) {
  start_ids({1, 2, 3});
  auto p = bus_->ping(2);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->replied);
  EXPECT_FALSE(p->error.any());
  const std::uint8_t ids[] = {1, 2, 3, 4};
  const auto hits = bus_->scan(ids);
  ASSERT_EQ(hits.size(), 3U);
  EXPECT_EQ(hits[0].model, 12);
  ASSERT_TRUE(write1(kBroadcast, 24, 1));
  const std::uint8_t g1[] = {0x00, 0x01}, g2[] = {0x00, 0x02}, g3[] = {0x00, 0x03};
  const dxl::SyncEntry e[] = {{1, g1}, {2, g2}, {3, g3}};
  ASSERT_TRUE(bus_->sync_write(30, 2, e));
  sim_->clock().sleep_until(sim_->clock().now() + 1s);
  std::array<std::uint8_t, 6> st{};
  ASSERT_TRUE(read(2, 36, st));
  EXPECT_EQ(st[0] | st[1] << 8, 0x200);
  const std::uint8_t goal[] = {0x00, 0x01};
  ASSERT_TRUE(bus_->reg_write(3, 30, goal));
  ASSERT_TRUE(bus_->action());
  sim_->clock().sleep_until(sim_->clock().now() + 1s);
  ASSERT_TRUE(read(3, 36, st));
  EXPECT_EQ(st[0] | st[1] << 8, 0x100);
  ASSERT_TRUE(bus_->reset(3));
  EXPECT_TRUE(bus_->ping(1));  // now two ID 1s: identical replies overlap (the AND is the same)
}

TEST_F(BusOnChain, ServoErrorBitsReachTheCaller) {
  start_ids({1});
  // Out of the register's range: refused by the driver's own check, or sent and answered with
  // the Range bit; either way it is not taken as done.
  auto r = write2(1, 30, 1024);
  if (r) {
    EXPECT_TRUE(r->error.range());
  } else {
    EXPECT_EQ(r.error(), BusError::kRefused);
  }
  EXPECT_EQ(sim_->servo(1)->reg(30), 512);
  ASSERT_TRUE(write2(1, 8, 700));
  auto a = write2(1, 30, 800);  // inside 0..1023, outside CW..CCW: the servo says Angle Limit
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->error.angle_limit());
  auto act = bounded([&] { return bus_->action(1); });  // nothing registered
  ASSERT_TRUE(act);
  EXPECT_TRUE(act->error.instruction());
}

TEST_F(BusOnChain, LevelOneAndReturnDelayZeroAsTheLoopUsesThem) {
  start_ids({1});
  ASSERT_TRUE(write1(1, 5, 0));
  ASSERT_TRUE(write1(1, 16, 1));
  auto w = write1(1, 25, 1);
  ASSERT_TRUE(w);
  EXPECT_FALSE(w->replied);
  std::array<std::uint8_t, 6> st{};
  const auto t0 = sim_->clock().now();
  ASSERT_TRUE(read(1, 36, st));
  // 8 bytes out + 20 µs + 12 bytes back at 1 Mbps.
  EXPECT_EQ(sim_->clock().now() - t0, 220us);
}

TEST_F(BusOnChain, DroppedRepliesAreTimeoutsBoundedByWireTime) {
  auto cfg = ChainConfig::with_ids({1});
  cfg.faults.drop_probability = 1.0;
  start(cfg);
  std::array<std::uint8_t, 2> v{};
  auto r = read(1, 36, v);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kTimeout);
  EXPECT_GT(bus_->stats().timeouts, 0U);
}

TEST_F(BusOnChain, SilentServoIsATimeout) {
  start_ids({1, 2});
  sim_->silence(2, 0ns);
  auto r = bounded([&] { return bus_->ping(2); });
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kTimeout);
  EXPECT_TRUE(bus_->ping(1));
}

TEST_F(BusOnChain, DelayBeyondTheTimeoutIsATimeoutAndTheLateReplyDoesNotPoisonTheNext) {
  start_ids({1});
  // Later than all three attempts' windows (a 3 ms reply lands in the third one's, and the
  // retry takes it: BusOnChain.AReplyLateByAFewDeadlinesIsTakenByARetry).
  sim_->delay_replies(9ms);
  auto r = bounded([&] { return bus_->ping(1); });
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kTimeout);
  sim_->delay_replies(0ns);
  sim_->clock().sleep_until(sim_->clock().now() + 10ms);  // the late reply lands unread
  std::array<std::uint8_t, 1> t{};
  auto ok = read(1, 43, t);
  ASSERT_TRUE(ok) << dxl::to_string(ok.error());
  EXPECT_EQ(t[0], 32);
}

TEST_F(BusOnChain, AReplyLateByAFewDeadlinesIsTakenByARetry) {
  start_ids({1});
  sim_->delay_replies(3ms);
  auto r = bounded([&] { return bus_->ping(1); });
  ASSERT_TRUE(r) << dxl::to_string(r.error());
  EXPECT_GE(bus_->stats().retries, 1U);
  // The wait after the retried success heard the other attempts' replies and learnt from
  // the last one: the next exchanges succeed at once.
  const auto retries = bus_->stats().retries;
  std::array<std::uint8_t, 1> t{};
  // The first read inherits that wait (which lasts a deadline of the new estimate after the
  // last late reply); each one after it takes the 3 ms the responder needs and little more.
  ASSERT_TRUE(bus_->read(1, 43, t));
  for (int i = 0; i < 5; ++i) {
    auto ok = bounded([&] { return bus_->read(1, 43, t); }, 4ms);
    ASSERT_TRUE(ok) << dxl::to_string(ok.error());
    EXPECT_EQ(t[0], 32);
  }
  EXPECT_EQ(bus_->stats().retries, retries);
  EXPECT_GT(bus_->stats().late, 0U);
}

// --corrupt-replies: a reply is hit with probability P, with exactly one bit flipped, so the
// rate of failed reads is P (not about 8·P as with a per-byte rate on an 8-byte reply).
TEST_F(BusOnChain, CorruptRepliesHitsThatShareOfRepliesWithOneBitEach) {
  auto cfg = ChainConfig::with_ids({1});
  cfg.seed = 11;
  cfg.faults.corrupt_reply_probability = 0.05;
  cfg.servos[0].registers = {{reg::kPresentPosition, 0x1A5}, {reg::kReturnDelayTime, 0}};
  dxl::BusOptions o;
  o.retries = 0;
  start(cfg, o);
  constexpr int kReads = 4000;
  int failed = 0;
  for (int i = 0; i < kReads; ++i) {
    std::array<std::uint8_t, 2> v{};
    auto r = read(1, 36, v);
    if (r) {
      ASSERT_EQ(v[0] | v[1] << 8, 0x1A5) << "corrupted data returned as good at read " << i;
    } else {
      ++failed;
    }
    sim_->clock().sleep_until(sim_->clock().now() + 1ms);
  }
  const auto hit = sim_->chain().stats().corrupted_bytes;
  EXPECT_EQ(static_cast<int>(hit), failed);  // one byte a corrupted reply, each one noticed
  // 5 % of 4000 = 200, binomial sd about 14: within 4 sd.
  EXPECT_GT(failed, 200 - 56);
  EXPECT_LT(failed, 200 + 56);
}

TEST_F(BusOnChain, CorruptedBytesAreNeverGoodData) {
  auto cfg = ChainConfig::with_ids({1});
  cfg.seed = 5;
  cfg.faults.corrupt_probability = 0.02;
  cfg.servos[0].registers = {{reg::kPresentPosition, 0x1A5}, {reg::kReturnDelayTime, 0}};
  dxl::BusOptions o;
  o.retries = 0;
  start(cfg, o);
  int good = 0, checksum = 0, other = 0;
  for (int i = 0; i < 2000; ++i) {
    std::array<std::uint8_t, 2> v{};
    auto r = read(1, 36, v);
    if (r) {
      ++good;
      ASSERT_EQ(v[0] | v[1] << 8, 0x1A5) << "corrupted data returned as good at read " << i;
    } else if (r.error() == BusError::kChecksum) {
      ++checksum;
    } else {
      ++other;
      EXPECT_TRUE(r.error() == BusError::kTimeout || r.error() == BusError::kTruncated ||
                  r.error() == BusError::kWrongId || r.error() == BusError::kBadReply)
          << dxl::to_string(r.error());
    }
    sim_->clock().sleep_until(sim_->clock().now() + 1ms);
  }
  // 8 reply bytes at 2 %: ~15 % of replies hit, most of them caught by the checksum.
  EXPECT_GT(good, 1500);
  EXPECT_GT(checksum, 50);
}

TEST_F(BusOnChain, OverloadAndShutdownAreReportedAsErrorBits) {
  start_ids({1});
  ASSERT_TRUE(write1(1, 24, 1));
  sim_->raise_alarm(1, AlarmKind::kOverload, sim_->clock().now() + 5ms);
  sim_->clock().sleep_until(sim_->clock().now() + 10ms);
  std::array<std::uint8_t, 1> torque{};
  auto r = read(1, 24, torque);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->error.overload());
  EXPECT_EQ(torque[0], 0);  // Alarm Shutdown cut it
}

TEST_F(BusOnChain, OverheatAndVoltageAlarms) {
  start_ids({1, 2});
  sim_->raise_alarm(1, AlarmKind::kOverheat, 1ms);
  sim_->raise_alarm(2, AlarmKind::kVoltage, 1ms);
  sim_->clock().sleep_until(2ms);
  auto a = bus_->ping(1);
  auto b = bus_->ping(2);
  ASSERT_TRUE(a);
  ASSERT_TRUE(b);
  EXPECT_TRUE(a->error.overheating());
  EXPECT_FALSE(a->error.input_voltage());
  EXPECT_TRUE(b->error.input_voltage());
}

TEST_F(BusOnChain, StuckServoIsSeenInItsRegisters) {
  start_ids({1});
  ASSERT_TRUE(write1(1, 18, 0));
  ASSERT_TRUE(write1(1, 24, 1));
  sim_->stick(1, sim_->clock().now());
  ASSERT_TRUE(write2(1, 30, 900));
  sim_->clock().sleep_until(sim_->clock().now() + 500ms);
  std::array<std::uint8_t, 11> st{};  // 36..46
  auto r = read(1, 36, st);
  ASSERT_TRUE(r);
  EXPECT_EQ(st[0] | st[1] << 8, 512);  // has not moved
  EXPECT_EQ(st[10], 1);                // but is trying
  EXPECT_TRUE(r->error.overload());    // and stalls into overload
}

TEST_F(BusOnChain, VanishedBusIsAPortErrorNotAHang) {
  start_ids({1});
  sim_->vanish(1ms);
  sim_->clock().sleep_until(2ms);
  auto r = bounded([&] { return bus_->ping(1); });
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kPort);
  EXPECT_EQ(bus_->last_port_error(), hal::SerialError::kDisconnected);
  std::array<std::uint8_t, 2> v{};
  auto rr = read(1, 36, v);
  ASSERT_FALSE(rr);
  EXPECT_EQ(rr.error(), BusError::kPort);
}

TEST_F(BusOnChain, BaudMismatchIsATimeoutUntilTheMasterFollows) {
  start_ids({1});
  ASSERT_TRUE(write1(1, 4, 34));  // the servo moves to 57 142 bps
  auto r = bounded([&] { return bus_->ping(1); });
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kTimeout);
  ASSERT_TRUE(sim_->port().set_baud(57'600));
  EXPECT_TRUE(bounded([&] { return bus_->ping(1); }, 20ms));
}

TEST_F(BusOnChain, EchoWiring) {
  auto cfg = ChainConfig::with_ids({1});
  cfg.echo = true;
  start(cfg);
  std::array<std::uint8_t, 1> t{};
  auto r = read(1, 43, t);
  ASSERT_TRUE(r) << dxl::to_string(r.error());
  EXPECT_EQ(t[0], 32);
}

TEST_F(BusOnChain, RandomFaultsNeverHangOrCrash) {
  auto cfg = ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
  cfg.seed = 99;
  cfg.faults.drop_probability = 0.05;
  cfg.faults.corrupt_probability = 0.01;
  cfg.faults.silent.push_back({4, 2s});
  cfg.faults.stuck.push_back({5, 1s});
  cfg.faults.alarms.push_back({6, AlarmKind::kOverheat, 3s});
  for (auto& sc : cfg.servos)
    sc.registers = {{reg::kReturnDelayTime, 0}, {reg::kStatusReturnLevel, 1}};
  start(cfg);
  for (std::uint8_t id = 1; id <= 8; ++id) {
    bus_->set_return_delay(id, 0);
    bus_->set_status_return_level(id, 1);
  }
  ASSERT_TRUE(write1(kBroadcast, 24, 1));
  std::array<std::uint8_t, 2> data[8];
  dxl::SyncEntry e[8];
  std::vector<double> tick_us;
  for (int tick = 0; tick < 500; ++tick) {  // 5 s at 100 Hz
    const hal::Nanos t0{tick * 10ms};
    sim_->clock().sleep_until(t0);
    const hal::Nanos start = sim_->clock().now();  // later than t0 after an overrun
    for (std::uint8_t i = 0; i < 8; ++i) {
      const auto g = static_cast<std::uint16_t>(512 + (tick % 100) * 2);
      data[i] = {static_cast<std::uint8_t>(g & 0xFF), static_cast<std::uint8_t>(g >> 8)};
      e[i] = {static_cast<std::uint8_t>(i + 1), data[i]};
    }
    ASSERT_TRUE(bus_->sync_write(30, 2, e));
    for (std::uint8_t id = 1; id <= 8; ++id) {
      std::array<std::uint8_t, 6> st{};
      // A read's own cost: a deadline and a quiet wait (a deadline, or the recent longest
      // reply beyond the floor) per attempt.
      const hal::Nanos d = bus_->reply_timeout(id, 8, 12);
      const hal::Nanos q = std::max(d, bus_->reply_floor(id, 8, 12) + bus_->link_timing().ceiling);
      // The wait it inherits is at most the previous read's attempts and a deadline more
      // (after a retried success), so two reads' worst case bounds every read.
      (void)bounded([&] { return bus_->read(id, 36, st); }, 2 * (3 * d + 3 * q));
    }
    tick_us.push_back(
        std::chrono::duration<double, std::micro>(sim_->clock().now() - start).count());
  }
  EXPECT_GT(bus_->stats().timeouts, 0U);
  // Until servo 4 goes silent at 2 s (from then on six deadlines a tick, which the loop's
  // fault rule ends), most ticks fit the 10 ms period with 5 % of the replies lost and 11 %
  // corrupted (1 % of the bytes). A lost reply costs a deadline, a quiet wait, the retry and
  // a wait for the first attempt's reply that may still come: about 3.9 ms here.
  std::vector<double> before(tick_us.begin(), tick_us.begin() + 200);
  std::sort(before.begin(), before.end());
  EXPECT_LT(before[before.size() / 2], 10'000.0)
      << "p90 " << before[before.size() * 9 / 10] << " us, max " << before.back() << " us";
}

}  // namespace
}  // namespace snake3::sim
