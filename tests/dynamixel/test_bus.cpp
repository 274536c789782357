// The bus master against a scripted port and a fake clock: replies in chunks, with echo, with
// garbage, with nothing; timeouts from the wire; status return level; retries; the goal guard.
#include <gtest/gtest.h>

#include <array>

#include "fake_port.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/control_table.hpp"

namespace snake3::dxl {
namespace {

using namespace std::chrono_literals;
using namespace testing;  // fake_port.hpp

const Bytes kPingOk{0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC};
const Bytes kTemp32{0xFF, 0xFF, 0x01, 0x03, 0x00, 0x20, 0xDB};

struct BusTest : ::testing::Test {
  FakeClock clock;
  ScriptedPort port{clock};
  hal::NoDirectionPin pin;
  BusOptions options = [] {
    BusOptions o;
    o.retries = 0;
    return o;
  }();
  Bus make() { return Bus(port, clock, pin, options); }
};

TEST_F(BusTest, PingGetsTheReplyAndItsErrorBits) {
  Bus bus = make();
  port.then_bytes({0xFF, 0xFF, 0x01, 0x02, 0x24, 0xD8});
  const auto r = bus.ping(1);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->replied);
  EXPECT_TRUE(r->error.overload());
  EXPECT_TRUE(r->error.overheating());
  EXPECT_EQ(port.writes.at(0), (Bytes{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}));
  EXPECT_EQ(bus.stats().packets_sent, 1U);
  EXPECT_EQ(bus.stats().packets_received, 1U);
  EXPECT_EQ(bus.stats().bytes_sent, 6U);
  EXPECT_EQ(bus.stats().bytes_received, 6U);
}

TEST_F(BusTest, ReplyTimeoutIsWireTimePlusReturnDelayPlusMargins) {
  Bus bus = make();
  // 1 Mbps: 10 us a byte. PING 6 bytes + factory delay 500 us + reply 6 bytes + 200 + 300.
  EXPECT_EQ(bus.reply_timeout(1, 6, 6), 60us + 500us + 60us + 200us + 300us);
  bus.set_return_delay(1, 0);
  EXPECT_EQ(bus.reply_timeout(1, 8, 12), 80us + 0us + 120us + 500us);
  ASSERT_TRUE(port.set_baud(57'600));
  // 8 bytes at 57 600 bps = 80 bits / 57600 = 1388.889 us (rounded up to whole ns).
  EXPECT_EQ(bus.reply_timeout(1, 8, 0), 1'388'889ns + 500us);
}

TEST_F(BusTest, AnAbsentServoCostsTheComputedTimeoutNotTensOfMilliseconds) {
  Bus bus = make();
  bus.set_return_delay(9, 0);
  port.then_silence();
  const auto timeout = bus.reply_timeout(9, 6, 6);
  const auto t0 = clock.now();
  const auto r = bus.ping(9);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kTimeout);
  EXPECT_EQ(clock.now() - t0, timeout);
  EXPECT_EQ(clock.now() - t0, 620us);
  EXPECT_EQ(bus.stats().timeouts, 1U);
}

TEST_F(BusTest, ReadCopiesTheDataFromAChunkedReplyAfterGarbage) {
  Bus bus = make();
  port.then(Script{Chunk{{0x00, 0x7F}, 10us}, Chunk{{0xFF, 0xFF, 0x01}, 100us},
                   Chunk{{0x03, 0x00}, 110us}, Chunk{{0x20, 0xDB}, 120us}});
  std::array<std::uint8_t, 1> out{};
  const auto r = bus.read(1, kPresentTemperature.address, out);
  ASSERT_TRUE(r) << to_string(r.error());
  EXPECT_EQ(out[0], 32);
  EXPECT_EQ(port.writes.at(0), (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x2B, 0x01, 0xCC}));
}

TEST_F(BusTest, AReplyFromAnotherIdIsWrongId) {
  Bus bus = make();
  port.then_bytes({0xFF, 0xFF, 0x02, 0x02, 0x00, 0xFB});
  const auto r = bus.ping(1);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kWrongId);
  EXPECT_EQ(bus.stats().wrong_ids, 1U);
}

TEST_F(BusTest, AReplyOfTheWrongLengthIsBadReply) {
  Bus bus = make();
  port.then_bytes(kTemp32);  // one byte of data where two were asked for
  std::array<std::uint8_t, 2> out{};
  const auto r = bus.read(1, kPresentPosition.address, out);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kBadReply);
}

TEST_F(BusTest, ACorruptReplyIsAChecksumErrorAndAHalfReplyIsTruncated) {
  Bus bus = make();
  Bytes bad = kPingOk;
  bad[4] = 0x08;  // error byte flipped, checksum no longer matches
  port.then_bytes(bad);
  auto r = bus.ping(1);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kChecksum);
  EXPECT_EQ(bus.stats().checksum_errors, 1U);

  port.then_bytes({0xFF, 0xFF, 0x01, 0x03, 0x00});
  std::array<std::uint8_t, 1> out{};
  r = bus.read(1, 43, out);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kTruncated);
  EXPECT_EQ(bus.stats().truncated, 1U);
}

TEST_F(BusTest, IdempotentReadsAreRetriedABoundedNumberOfTimes) {
  options.retries = 2;
  Bus bus = make();
  port.then_silence();
  port.then_bytes({0xFF, 0xFF, 0x01, 0x03, 0x00, 0x20, 0x00});  // bad checksum
  port.then_bytes(kTemp32);
  std::array<std::uint8_t, 1> out{};
  ASSERT_TRUE(bus.read(1, 43, out));
  EXPECT_EQ(out[0], 32);
  EXPECT_EQ(bus.stats().retries, 2U);
  EXPECT_EQ(port.writes.size(), 3U);

  // All attempts fail: 1 + 2 packets, then the error.
  for (int i = 0; i < 3; ++i) port.then_silence();
  EXPECT_EQ(bus.read(1, 43, out).error(), BusError::kTimeout);
  EXPECT_EQ(port.writes.size(), 6U);
}

TEST_F(BusTest, WritesAreNotRetried) {
  options.retries = 2;
  Bus bus = make();
  port.then_silence();
  const std::array<std::uint8_t, 1> on{1};
  EXPECT_EQ(bus.write(1, kLed.address, on).error(), BusError::kTimeout);
  EXPECT_EQ(port.writes.size(), 1U);
}

TEST_F(BusTest, AnIdempotentWriteGetsTheReadRetryBudget) {
  options.retries = 2;
  Bus bus = make();
  const std::array<std::uint8_t, 1> on{1};
  const Bytes write_ack{0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC};
  port.then_silence();
  port.then_bytes({0xFF, 0xFF, 0x01, 0x02, 0x00, 0x00});  // bad checksum
  port.then_bytes(write_ack);
  const auto r = bus.write(1, kTorqueEnable.address, on, Retry::kIdempotent);
  ASSERT_TRUE(r) << to_string(r.error());
  EXPECT_TRUE(r->replied);
  EXPECT_EQ(port.writes.size(), 3U);
  EXPECT_EQ(bus.stats().retries, 2U);
  // The same packet each time.
  EXPECT_EQ(port.writes.at(0), port.writes.at(2));

  // The budget is bounded: 1 + 2 attempts, then the error.
  for (int i = 0; i < 3; ++i) port.then_silence();
  EXPECT_EQ(bus.write(1, kTorqueEnable.address, on, Retry::kIdempotent).error(),
            BusError::kTimeout);
  EXPECT_EQ(port.writes.size(), 6U);

  // REG_WRITE takes the same choice; by default it is sent once.
  port.then_silence();
  EXPECT_EQ(bus.reg_write(1, kLed.address, on).error(), BusError::kTimeout);
  EXPECT_EQ(port.writes.size(), 7U);
  port.then_silence();
  port.then_bytes(write_ack);
  EXPECT_TRUE(bus.reg_write(1, kLed.address, on, Retry::kIdempotent));
  EXPECT_EQ(port.writes.size(), 9U);
}

TEST_F(BusTest, AWriteThatIsRefusedIsNotRetried) {
  options.retries = 2;
  Bus bus = make();
  bus.set_goal_limits(1, 100, 200);
  const std::array<std::uint8_t, 2> goal{0x00, 0x03};  // 768: outside the guard
  EXPECT_EQ(bus.write(1, kGoalPosition.address, goal, Retry::kIdempotent).error(),
            BusError::kRefused);
  EXPECT_TRUE(port.writes.empty());
  EXPECT_EQ(bus.stats().retries, 0U);
}

TEST(BusPin, OnlyAPinThatSwitchesForcesTheDrainBeforeRx) {
  FakeClock clock;
  ScriptedPort port{clock};
  BusOptions o;
  o.drain_before_rx = false;
  hal::NoDirectionPin none;
  EXPECT_FALSE(none.switches_direction());
  EXPECT_FALSE(Bus(port, clock, none, o).options().drain_before_rx);
  struct SwitchingPin final : hal::DirectionPin {
    hal::PinStatus set(hal::Direction /*d*/) override { return {}; }
  } switching;
  EXPECT_TRUE(switching.switches_direction());
  EXPECT_TRUE(Bus(port, clock, switching, o).options().drain_before_rx);
}

TEST_F(BusTest, BroadcastNeverWaits) {
  Bus bus = make();
  const auto t0 = clock.now();
  const std::array<std::uint8_t, 1> id1{1};
  const auto r = bus.write(kBroadcastId, kId.address, id1);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->replied);
  EXPECT_TRUE(bus.action());
  EXPECT_EQ(clock.now(), t0);
  EXPECT_TRUE(port.read_deadlines.empty());
  EXPECT_EQ(port.writes.at(0), (Bytes{0xFF, 0xFF, 0xFE, 0x04, 0x03, 0x03, 0x01, 0xF6}));
  EXPECT_EQ(port.writes.at(1), (Bytes{0xFF, 0xFF, 0xFE, 0x02, 0x05, 0xFA}));
}

TEST_F(BusTest, StatusReturnLevelDecidesWhichRequestsWait) {
  Bus bus = make();
  EXPECT_TRUE(bus.expects_reply(1, Instruction::kWrite));  // factory level 2
  bus.set_status_return_level(1, 1);
  EXPECT_TRUE(bus.expects_reply(1, Instruction::kPing));
  EXPECT_TRUE(bus.expects_reply(1, Instruction::kRead));
  EXPECT_FALSE(bus.expects_reply(1, Instruction::kWrite));
  EXPECT_FALSE(bus.expects_reply(1, Instruction::kRegWrite));
  const auto t0 = clock.now();
  const std::array<std::uint8_t, 2> goal{0x00, 0x02};
  const auto r = bus.write(1, kGoalPosition.address, goal);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->replied);
  EXPECT_EQ(clock.now(), t0);  // no wait for a reply that will not come

  bus.set_status_return_level(1, 0);
  EXPECT_TRUE(bus.expects_reply(1, Instruction::kPing));  // e-manual: PING always replies
  std::array<std::uint8_t, 1> out{};
  EXPECT_EQ(bus.read(1, 43, out).error(), BusError::kRefused);  // nothing would come back
  EXPECT_EQ(port.writes.size(), 1U);
}

TEST_F(BusTest, WritingTheReturnLevelOrDelayRegisterUpdatesWhatTheMasterAssumes) {
  Bus bus = make();
  port.then_bytes({0xFF, 0xFF, 0x00, 0x02, 0x00, 0xFD});  // the reply comes at the old level
  const std::array<std::uint8_t, 1> level1{1};
  ASSERT_TRUE(bus.write(0, kStatusReturnLevel.address, level1));
  EXPECT_EQ(bus.status_return_level(0), 1);
  port.then_silence();
  const std::array<std::uint8_t, 1> delay2{2};
  ASSERT_TRUE(bus.write(0, kReturnDelayTime.address, delay2));  // level 1: no wait
  EXPECT_EQ(bus.return_delay_us(0), 4U);
  EXPECT_EQ(bus.return_delay_us(1), 500U);
}

TEST_F(BusTest, ResetReturnsTheMastersViewToFactory) {
  Bus bus = make();
  bus.set_return_delay(0, 0);
  port.then_bytes({0xFF, 0xFF, 0x00, 0x02, 0x00, 0xFD});
  ASSERT_TRUE(bus.reset(0));
  EXPECT_EQ(port.writes.at(0), (Bytes{0xFF, 0xFF, 0x00, 0x02, 0x06, 0xF7}));
  EXPECT_EQ(bus.return_delay_us(0), 500U);
}

TEST_F(BusTest, EchoIsReadBackVerifiedAndDiscarded) {
  options.echo = true;
  Bus bus = make();
  port.echo = true;
  port.then_bytes(kTemp32, 100us);
  std::array<std::uint8_t, 1> out{};
  const auto r = bus.read(1, 43, out);
  ASSERT_TRUE(r) << to_string(r.error());
  EXPECT_EQ(out[0], 32);
  EXPECT_EQ(bus.stats().bytes_received, 8U + 7U);
}

TEST_F(BusTest, EchoAndReplyInOneChunkAreSplitCorrectly) {
  options.echo = true;
  Bus bus = make();
  Bytes both{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB};           // the PING's echo...
  both.insert(both.end(), kPingOk.begin(), kPingOk.end());  // ...and the reply, together
  port.then_bytes(both);
  const auto r = bus.ping(1);
  ASSERT_TRUE(r) << to_string(r.error());
  EXPECT_FALSE(r->error.any());  // the echo's 0x01 was not taken for an error byte
}

TEST_F(BusTest, AnEchoThatDiffersIsACollision) {
  options.echo = true;
  Bus bus = make();
  port.echo = true;
  port.corrupt_echo = 4;
  port.then_bytes(kPingOk);
  const auto r = bus.ping(1);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kCollision);
  EXPECT_EQ(bus.stats().collisions, 1U);
}

TEST_F(BusTest, AMissingEchoIsACollisionToo) {
  options.echo = true;
  Bus bus = make();
  const auto r = bus.action();  // broadcast: no reply, but the echo is still checked
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kCollision);
}

TEST_F(BusTest, AFailedEchoCheckSaysWhatItHeard) {
  options.echo = true;
  Bus bus = make();
  // The echo of the broadcast ACTION (6 bytes) comes 5 ms late, as on a loaded pty: none of it
  // by the deadline. Nothing is wrong with the port.
  port.then_bytes({0xFF, 0xFF, 0xFE, 0x02, 0x05, 0xFA}, 5ms);
  auto r = bus.action();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kCollision);
  const EchoFault late = bus.last_echo_fault();
  EXPECT_EQ(late.instruction, Instruction::kAction);
  EXPECT_EQ(late.sent, 6U);
  EXPECT_EQ(late.heard, 0U);
  EXPECT_EQ(late.mismatch_at, -1);
  EXPECT_GT(late.waited, 0ns);
  EXPECT_LT(late.waited, 5ms);
  EXPECT_EQ(bus.last_port_error(), hal::SerialError::kNotOpen);  // never set: no port failure

  // A corrupted echo: the byte and where.
  clock.advance(20ms);
  port.echo = true;
  port.corrupt_echo = 4;
  port.then_bytes(kPingOk);
  r = bus.ping(1);
  ASSERT_FALSE(r);
  const EchoFault bad = bus.last_echo_fault();
  EXPECT_EQ(bad.instruction, Instruction::kPing);
  EXPECT_EQ(bad.sent, 6U);
  EXPECT_EQ(bad.heard, 6U);
  EXPECT_EQ(bad.mismatch_at, 4);
  EXPECT_EQ(bad.sent_byte, 0x01);
  EXPECT_EQ(bad.heard_byte, 0x00);
}

TEST_F(BusTest, ALateReplyToAnEarlierRequestIsFlushedNotTakenAsTheNextReply) {
  Bus bus = make();
  bus.set_return_delay(1, 0);
  port.then_bytes(kTemp32, 5ms);  // arrives long after the timeout
  std::array<std::uint8_t, 1> out{};
  EXPECT_EQ(bus.read(1, 43, out).error(), BusError::kTimeout);
  clock.advance(10ms);
  port.then_bytes(kPingOk);
  const auto r = bus.ping(1);
  ASSERT_TRUE(r) << to_string(r.error());
}

TEST_F(BusTest, APortFailureIsAValue) {
  Bus bus = make();
  port.fail_read = hal::SerialError::kDisconnected;
  EXPECT_EQ(bus.ping(1).error(), BusError::kPort);
  EXPECT_EQ(bus.last_port_error(), hal::SerialError::kDisconnected);
  port.fail_write = hal::SerialError::kIo;
  EXPECT_EQ(bus.ping(1).error(), BusError::kPort);
  EXPECT_EQ(bus.last_port_error(), hal::SerialError::kIo);
}

TEST_F(BusTest, SyncWriteSendsOnePacketAndWaitsForNothing) {
  Bus bus = make();
  const std::array<std::uint8_t, 4> a{0x10, 0x00, 0x50, 0x01};
  const std::array<std::uint8_t, 4> b{0x20, 0x02, 0x60, 0x03};
  const std::array<SyncEntry, 2> entries{{{0, a}, {1, b}}};
  const auto t0 = clock.now();
  ASSERT_TRUE(bus.sync_write(kGoalPosition.address, 4, entries));
  EXPECT_EQ(clock.now(), t0);
  EXPECT_EQ(port.writes.at(0).size(), 18U);
  EXPECT_EQ(port.writes.at(0).back(), 0x67);
}

TEST_F(BusTest, TheGoalGuardRefusesBeforeAByteIsSent) {
  Bus bus = make();
  bus.set_goal_limits(1, 300, 700);
  const std::array<std::uint8_t, 2> goal800{0x20, 0x03};
  const std::array<std::uint8_t, 2> goal500{0xF4, 0x01};
  EXPECT_EQ(bus.write(1, kGoalPosition.address, goal800).error(), BusError::kRefused);
  EXPECT_EQ(bus.reg_write(1, kGoalPosition.address, goal800).error(), BusError::kRefused);
  const std::array<std::uint8_t, 1> low_byte_only{0x20};
  EXPECT_EQ(bus.write(1, kGoalPosition.address, low_byte_only).error(), BusError::kRefused);
  // A write spanning goal + speed is checked at the goal's offset.
  const std::array<std::uint8_t, 5> margin_goal{0x01, 0x20, 0x03, 0x00, 0x01};
  EXPECT_EQ(bus.write(1, 29, margin_goal).error(), BusError::kRefused);
  EXPECT_EQ(bus.write(kBroadcastId, kGoalPosition.address, goal800).error(), BusError::kRefused);
  const std::array<std::uint8_t, 4> gs800{0x20, 0x03, 0x00, 0x01};
  const std::array<std::uint8_t, 4> gs500{0xF4, 0x01, 0x00, 0x01};
  const std::array<SyncEntry, 2> sync_bad{{{2, gs500}, {1, gs800}}};
  EXPECT_EQ(bus.sync_write(kGoalPosition.address, 4, sync_bad).error(), BusError::kRefused);
  EXPECT_TRUE(port.writes.empty());
  EXPECT_EQ(bus.stats().refused, 6U);

  // Inside the limits, other IDs, and other registers pass.
  port.then_bytes(kPingOk);
  EXPECT_TRUE(bus.write(1, kGoalPosition.address, goal500));
  const std::array<SyncEntry, 2> sync_ok{{{2, gs800}, {1, gs500}}};
  EXPECT_TRUE(bus.sync_write(kGoalPosition.address, 4, sync_ok));
  bus.clear_goal_limits(1);
  port.then_bytes(kPingOk);
  EXPECT_TRUE(bus.write(1, kGoalPosition.address, goal800));
  EXPECT_EQ(port.writes.size(), 3U);
}

// The rate guard: 1000 units/s and 5 units of slack. A goal may move 1 unit a millisecond
// from the last one sent, plus the slack, whatever sends it (WRITE, REG_WRITE, SYNC_WRITE,
// broadcast); a refused goal sends nothing and leaves the reference where it was.
TEST_F(BusTest, TheRateGuardRefusesAGoalFasterThanTheLimitSinceTheLastGoalSent) {
  Bus bus = make();
  bus.set_goal_limits(1, 0, 1023);
  bus.set_goal_rate_limit(1, 1000, 5);
  auto goal = [](std::uint16_t v) {
    return std::array<std::uint8_t, 2>{static_cast<std::uint8_t>(v & 0xFF),
                                       static_cast<std::uint8_t>(v >> 8)};
  };
  auto gs = [](std::uint16_t v) {
    return std::array<std::uint8_t, 4>{static_cast<std::uint8_t>(v & 0xFF),
                                       static_cast<std::uint8_t>(v >> 8), 0x00, 0x01};
  };
  // The first goal starts the record (only the range guard applies).
  port.then_bytes(kPingOk);
  ASSERT_TRUE(bus.write(1, kGoalPosition.address, goal(500)));
  // At once: the slack alone (5 units).
  port.then_bytes(kPingOk);
  EXPECT_TRUE(bus.write(1, kGoalPosition.address, goal(505)));
  EXPECT_EQ(bus.write(1, kGoalPosition.address, goal(511)).error(), BusError::kRefused);
  EXPECT_EQ(bus.write(1, kGoalPosition.address, goal(499)).error(), BusError::kRefused);
  // 10 ms later: 10 units + 5 of slack from 505, either way.
  clock.advance(10ms);
  EXPECT_EQ(bus.write(1, kGoalPosition.address, goal(521)).error(), BusError::kRefused);
  EXPECT_EQ(bus.reg_write(1, kGoalPosition.address, goal(489)).error(), BusError::kRefused);
  const auto too_far = gs(521);
  const std::array<SyncEntry, 1> sync_far{{{1, too_far}}};
  EXPECT_EQ(bus.sync_write(kGoalPosition.address, 4, sync_far).error(), BusError::kRefused);
  EXPECT_EQ(bus.write(kBroadcastId, kGoalPosition.address, goal(521)).error(), BusError::kRefused);
  const std::size_t sent = port.writes.size();
  EXPECT_EQ(sent, 2U);  // nothing refused reached the port
  const auto near = gs(520);
  const std::array<SyncEntry, 1> sync_near{{{1, near}}};
  EXPECT_TRUE(bus.sync_write(kGoalPosition.address, 4, sync_near));
  // The SYNC_WRITE's goal is the new reference: 520 -> 525 at once, not 526.
  const auto g526 = gs(526);
  const std::array<SyncEntry, 1> sync_526{{{1, g526}}};
  EXPECT_EQ(bus.sync_write(kGoalPosition.address, 4, sync_526).error(), BusError::kRefused);
  port.then_bytes(kPingOk);
  EXPECT_TRUE(bus.write(1, kGoalPosition.address, goal(525)));
  // A long gap allows a long step, capped at kRateGuardMaxSpan (10 s = 10000 units: any).
  clock.advance(200ms);
  port.then_bytes(kPingOk);
  EXPECT_TRUE(bus.write(1, kGoalPosition.address, goal(725)));
  // Other registers, other servos and a write without the goal pass untouched.
  const std::array<std::uint8_t, 2> speed{0x00, 0x02};
  port.then_bytes(kPingOk);
  EXPECT_TRUE(bus.write(1, kMovingSpeed.address, speed));
  port.then_bytes({0xFF, 0xFF, 0x02, 0x02, 0x00, 0xFB});
  EXPECT_TRUE(bus.write(2, kGoalPosition.address, goal(0)));
  // Off again: any step within the range.
  bus.set_goal_rate_limit(1, 0, 0);
  port.then_bytes(kPingOk);
  EXPECT_TRUE(bus.write(1, kGoalPosition.address, goal(0)));
  EXPECT_EQ(bus.stats().refused, 7U);
}

TEST_F(BusTest, TheRateGuardChecksEveryServoOfABroadcastGoalAndHalfAGoalIsRefused) {
  Bus bus = make();
  bus.set_goal_rate_limit(1, 100, 0);
  bus.set_goal_rate_limit(2, 100, 0);
  const std::array<std::uint8_t, 2> g500{0xF4, 0x01};
  const std::array<std::uint8_t, 2> g501{0xF5, 0x01};
  // A broadcast goal starts both records (no reply to a broadcast).
  ASSERT_TRUE(bus.write(kBroadcastId, kGoalPosition.address, g500));
  EXPECT_EQ(bus.write(kBroadcastId, kGoalPosition.address, g501).error(), BusError::kRefused);
  EXPECT_EQ(bus.write(2, kGoalPosition.address, g501).error(), BusError::kRefused);
  clock.advance(10ms);  // 1 unit at 100 units/s
  ASSERT_TRUE(bus.write(kBroadcastId, kGoalPosition.address, g501));
  const std::array<std::uint8_t, 1> low_byte_only{0xF5};
  EXPECT_EQ(bus.write(1, kGoalPosition.address, low_byte_only).error(), BusError::kRefused);
  EXPECT_EQ(port.writes.size(), 2U);
}

TEST_F(BusTest, ScanListsTheServosThatAnswerWithModelAndFirmware) {
  Bus bus = make();
  port.responder = [](std::span<const std::uint8_t> w) -> Script {
    if (w[2] != 3) return {};
    if (w[4] == 0x01) return {Chunk{{0xFF, 0xFF, 0x03, 0x02, 0x00, 0xFA}}};
    // READ 0, 3: model 12, firmware 24
    return {Chunk{{0xFF, 0xFF, 0x03, 0x05, 0x00, 0x0C, 0x00, 0x18, 0xD3}}};
  };
  const std::array<std::uint8_t, 5> ids{1, 2, 3, 4, 5};
  const auto t0 = clock.now();
  const auto hits = bus.scan(ids);
  ASSERT_EQ(hits.size(), 1U);
  EXPECT_EQ(hits[0].id, 3);
  EXPECT_EQ(hits[0].model, 12);
  EXPECT_EQ(hits[0].firmware, 24);
  EXPECT_EQ(hits[0].baud, 1'000'000U);
  // Four absent IDs, one attempt each (no retries in a scan), each the computed timeout.
  EXPECT_EQ(port.writes.size(), 4U + 2U);
  EXPECT_GE(clock.now() - t0, 4 * bus.reply_timeout(1, 6, 6));
  EXPECT_LT(clock.now() - t0, 6 * bus.reply_timeout(1, 6, 6));
}

TEST_F(BusTest, ScanCountsAReplyThatComesLateInTheNextIdsWindow) {
  Bus bus = make();
  const auto timeout = bus.reply_timeout(2, 6, 6);
  port.responder = [&](std::span<const std::uint8_t> w) -> Script {
    if (w[2] != 2) return {};
    if (w[4] == 0x01) return {Chunk{{0xFF, 0xFF, 0x02, 0x02, 0x00, 0xFB}, timeout + 100us}};
    return {Chunk{{0xFF, 0xFF, 0x02, 0x05, 0x00, 0x0C, 0x00, 0x18, 0xD4}}};
  };
  const std::array<std::uint8_t, 3> ids{1, 2, 3};
  const auto hits = bus.scan(ids);
  ASSERT_EQ(hits.size(), 1U);
  EXPECT_EQ(hits[0].id, 2);
  EXPECT_EQ(hits[0].model, 12);
}

TEST_F(BusTest, ScanAllBaudsTriesEverySettableRateAndRestoresTheBaud) {
  Bus bus = make();
  port.rejected_baud = 400'000;
  port.responder = [&](std::span<const std::uint8_t> w) -> Script {
    if (port.baud() != 57'600 || w[2] != 7) return {};
    if (w[4] == 0x01) return {Chunk{{0xFF, 0xFF, 0x07, 0x02, 0x00, 0xF6}}};
    return {Chunk{{0xFF, 0xFF, 0x07, 0x05, 0x00, 0x0C, 0x00, 0x18, 0xCF}}};
  };
  const std::array<std::uint8_t, 1> ids{7};
  const auto hits = bus.scan_all_bauds(ids);
  ASSERT_EQ(hits.size(), 1U);
  EXPECT_EQ(hits[0].baud, 57'600U);
  EXPECT_EQ(port.baud(), 1'000'000U);
  EXPECT_EQ(port.writes.size(), 8U + 1U);  // 9 rates, one refused by the port, + the READ
}

}  // namespace
}  // namespace snake3::dxl
