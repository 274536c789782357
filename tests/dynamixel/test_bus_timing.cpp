// The bus master's reply timing on links slower than a bare servo: deadlines learnt from the
// measured latency, the quiet wait that keeps a late reply from answering a later request,
// wrong-length replies skipped, the latency histogram, no allocation per transaction.
#include <gtest/gtest.h>

#include <array>
#include <random>

#include "../support/counting_new.hpp"
#include "fake_port.hpp"
#include "scripted_port.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/latency_histogram.hpp"

namespace snake3::dxl {
namespace {

using namespace std::chrono_literals;
using namespace testing;  // fake_port.hpp, scripted_port.hpp

// READ data that says which request it answers: bytes 0..1 = the request's sequence number.
Bytes read_data(std::uint64_t seq, std::uint8_t count) {
  Bytes d;
  for (unsigned k = 0; k < count; ++k) {
    d.push_back(k == 0   ? static_cast<std::uint8_t>(seq & 0xFFU)
                : k == 1 ? static_cast<std::uint8_t>((seq >> 8U) & 0xFFU)
                         : std::uint8_t{0x5A});
  }
  return d;
}

// An AX-12 at ID 1 as far as replies go: PING and WRITE get an empty status, READ its data.
std::optional<Bytes> servo_1(std::span<const std::uint8_t> req, std::uint64_t seq) {
  if (req.size() < 6 || req[2] != 1) return std::nullopt;
  if (req[4] == static_cast<std::uint8_t>(Instruction::kRead)) {
    const Bytes d = read_data(seq, req[6]);
    return status_packet(1, d);
  }
  return status_packet(1, {});
}

struct LinkTest : ::testing::Test {
  FakeClock clock;
  LatencyLinkPort port{clock};
  hal::NoDirectionPin pin;
  BusOptions options;
  LinkTest() { port.answer = servo_1; }
  Bus make() {
    Bus bus(port, clock, pin, options);
    bus.set_return_delay(1, 0);
    return bus;
  }
};

// READ(1, 5, 14): an 8-byte request and a 20-byte status at 1 Mbps, return delay 0:
// floor = 80 + 200 + 200 (margin) + 300 (OS) us.
constexpr hal::Nanos kRead14Floor = 780us;

TEST_F(LinkTest, TheStartUpSequenceLateReadReplyNeverAnswersTheTorqueWrite) {
  // The start-up that failed with "torque off: reply of the wrong length": READ(1, 5, 14)
  // times out at the floor (the responder answers 0.7 ms after the request), nothing retries
  // it, and its late 14-byte reply must not be taken as the status of the next WRITE.
  options.retries = 0;
  port.latency = [](std::uint64_t) { return 700us; };
  Bus bus = make();
  EXPECT_EQ(bus.reply_timeout(1, 8, 20), kRead14Floor);
  std::array<std::uint8_t, 14> ee{};
  const auto t0 = clock.now();
  const auto r = bus.read(1, kReturnDelayTime.address, ee);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kTimeout);
  EXPECT_EQ(clock.now() - t0, kRead14Floor);

  const std::array<std::uint8_t, 1> zero{0};
  const auto w = bus.write(1, kTorqueEnable.address, zero);
  ASSERT_TRUE(w) << to_string(w.error());
  EXPECT_TRUE(w->replied);
  EXPECT_EQ(bus.stats().late, 1U);  // the READ's reply, heard in the quiet wait
  EXPECT_EQ(bus.stats().late_bytes, 20U);
  EXPECT_EQ(bus.stats().wrong_lengths, 0U);
  EXPECT_EQ(bus.stats().quiet_waits, 1U);
  // The late reply was a sample: 980 us after the start = 80 (request) + 700 + 200 (reply).
  const LinkTiming lt = bus.link_timing();
  EXPECT_EQ(lt.late_samples, 1U);
  EXPECT_EQ(lt.samples, 2U);  // and the WRITE's own reply
  EXPECT_NEAR(static_cast<double>(lt.latency_median.count()), 700e3, 700e3 / 16);
  // The next READ of that length now waits long enough.
  EXPECT_GT(bus.reply_timeout(1, 8, 20), 80us + 700us + 200us);
  const auto r2 = bus.read(1, kReturnDelayTime.address, ee);
  ASSERT_TRUE(r2) << to_string(r2.error());
  EXPECT_EQ(ee[0], 2);  // request #2 answered request #2
}

TEST_F(LinkTest, TheStaleReadReplyInsideTheWritesWindowIsSkippedForItsOwnReply) {
  // The same sequence when the late reply outlasts even the quiet wait (no sample yet: one
  // deadline, the floor) and lands inside the WRITE's window: a status of ID 1 with 14
  // parameters cannot be the WRITE's, so it is counted and skipped, and the WRITE takes its
  // own reply after it.
  options.retries = 0;
  const hal::Nanos read_floor = kRead14Floor;
  port.latency = [&](std::uint64_t seq) {
    return seq == 0 ? read_floor + read_floor + 100us - 80us : 300us;
  };
  Bus bus = make();
  std::array<std::uint8_t, 14> ee{};
  EXPECT_EQ(bus.read(1, kReturnDelayTime.address, ee).error(), BusError::kTimeout);
  const std::array<std::uint8_t, 1> zero{0};
  const auto w = bus.write(1, kTorqueEnable.address, zero);
  ASSERT_TRUE(w) << to_string(w.error());
  EXPECT_TRUE(w->replied);
  EXPECT_EQ(bus.stats().wrong_lengths, 1U);
  EXPECT_EQ(bus.stats().late, 0U);
  EXPECT_EQ(bus.stats().packets_received, 1U);
}

TEST_F(LinkTest, AResponderAlways3msLateIsLearntWithinTheFirstRead) {
  // A pty paced by a loaded host: every reply 3 ms after its request, far beyond the floor
  // (660 us for READ(36, 2) with the factory return delay). Attempts 1 and 2 time out, each
  // followed by a quiet wait of a deadline; attempt 1's reply lands in attempt 3's window and
  // answers it (the same request: the same data). The wait after that retried success hears
  // the replies to attempts 2 and 3; the last one heard answers the last attempt, so its
  // time is the first sample, and the deadline grows to fit.
  options.retries = 2;
  port.latency = [](std::uint64_t) { return 3ms; };
  Bus bus = make();
  std::array<std::uint8_t, 2> out{};
  const auto r = bus.read(1, kPresentPosition.address, out);
  ASSERT_TRUE(r) << to_string(r.error());
  EXPECT_EQ(out[0], 0);  // attempt 1's reply
  EXPECT_EQ(bus.stats().timeouts, 2U);
  EXPECT_EQ(bus.stats().retries, 2U);
  // From then on every read succeeds at the first attempt, answered by its own reply.
  for (int i = 0; i < 50; ++i) {
    const std::uint64_t seq = port.requests();
    const auto ri = bus.read(1, kPresentPosition.address, out);
    ASSERT_TRUE(ri) << i << ": " << to_string(ri.error());
    EXPECT_EQ(out[0] | (out[1] << 8U), static_cast<int>(seq));
  }
  EXPECT_EQ(bus.stats().late, 2U);  // attempts 2 and 3's replies, heard in the quiet wait
  EXPECT_EQ(bus.stats().retries, 2U);
  EXPECT_EQ(bus.stats().timeouts, 2U);
  const LinkTiming lt = bus.link_timing();
  EXPECT_EQ(lt.late_samples, 1U);
  EXPECT_NEAR(static_cast<double>(lt.latency_median.count()), 3e6, 3e6 / 16);
  EXPECT_NEAR(static_cast<double>(lt.latency_p99.count()), 3e6, 3e6 / 16);
  EXPECT_EQ(lt.backoff, 0);
  const hal::Nanos d = bus.reply_timeout(1, 8, 8);
  EXPECT_GT(d, 80us + 3ms + 80us);
  EXPECT_LE(d, Bus::kMaxDeadline);
}

TEST_F(LinkTest, Attempt1sReplyInsideAttempt2sWindowDoesNotAnswerTheNextRequest) {
  options.retries = 2;
  // A fast link (100 us) learnt first, then one reply 1.5 ms late. READ(36, 2) at 1 Mbps:
  // deadline = floor = 80 + 80 + 500 = 660 us; the quiet wait after the timeout lasts as long
  // as the longest recent reply (100 us) beyond the floor: 760 us, so attempt 2 goes out at
  // 1420 us, and attempt 1's reply (complete at 80 + 1500 + 80 = 1660 us) lands in its window.
  std::uint64_t spike = 1'000'000;
  port.latency = [&](std::uint64_t seq) { return seq == spike ? 1500us : 100us; };
  Bus bus = make();
  std::array<std::uint8_t, 2> out{};
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(bus.read(1, kPresentPosition.address, out));
  const hal::Nanos d = bus.reply_timeout(1, 8, 8);
  EXPECT_EQ(d, bus.reply_floor(1, 8, 8));  // 100 us is well inside the floor's margins
  spike = port.requests();
  const auto r = bus.read(1, kPresentPosition.address, out);
  ASSERT_TRUE(r) << to_string(r.error());
  // Attempt 1's reply (same request, same data address) may answer the read...
  EXPECT_EQ(out[0] | (out[1] << 8U), static_cast<int>(spike));
  EXPECT_EQ(bus.stats().retries, 1U);
  // ... but attempt 2's reply, still to come, must not answer the next request.
  const std::uint64_t next = port.requests();
  ASSERT_TRUE(bus.read(1, kPresentSpeed.address, out));
  EXPECT_EQ(out[0] | (out[1] << 8U), static_cast<int>(next));
  EXPECT_EQ(bus.stats().late, 1U);
}

TEST_F(LinkTest, ASilentServoNeverLengthensTheDeadline) {
  // Silence is no evidence of a slow link: a servo that stops answering costs a deadline and a
  // quiet wait per attempt, the same every time, so its fault is declared within the loop's
  // budget; the deadline stays at the floor for the next servo.
  options.retries = 2;
  Bus bus = make();
  std::array<std::uint8_t, 2> out{};
  ASSERT_TRUE(bus.read(1, kPresentPosition.address, out));  // a sample: the estimate exists
  const hal::Nanos floor = bus.reply_floor(1, 8, 8);
  EXPECT_EQ(bus.reply_timeout(1, 8, 8), floor);
  port.answer = nullptr;  // silence
  for (int i = 0; i < 12; ++i) {
    const auto t0 = clock.now();
    ASSERT_EQ(bus.read(1, kPresentPosition.address, out).error(), BusError::kTimeout);
    // Three attempts; the quiet wait after each of the first two (the last one's waits for
    // the next send): 3 deadlines and 2 waits, plus the previous read's wait from the 2nd on.
    EXPECT_EQ(clock.now() - t0, (i == 0 ? 5 : 6) * floor) << i;
    EXPECT_EQ(bus.reply_timeout(1, 8, 8), floor) << i;
  }
  EXPECT_EQ(bus.link_timing().backoff, 0);
  port.answer = servo_1;
  ASSERT_TRUE(bus.read(1, kPresentPosition.address, out));
  EXPECT_EQ(bus.reply_timeout(1, 8, 8), floor);
}

TEST_F(LinkTest, NoReadFinishesFasterThanTheWireAllowsWithARandomlySlowResponder) {
  // A foreign responder on a loaded host: mostly 50..400 us, one reply in ten 0.5..3 ms late,
  // one in a hundred lost. Every successful read takes at least the wire time of its request
  // and reply, and carries the answer to one of its own attempts.
  options.retries = 2;
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  port.latency = [&](std::uint64_t) {
    const double x = u(rng);
    const double us = x < 0.9 ? 50.0 + 350.0 * u(rng) : 500.0 + 2500.0 * u(rng);
    return std::chrono::duration_cast<hal::Nanos>(std::chrono::duration<double, std::micro>(us));
  };
  port.answer = [&](std::span<const std::uint8_t> req, std::uint64_t seq) -> std::optional<Bytes> {
    if (u(rng) < 0.01) return std::nullopt;
    return servo_1(req, seq);
  };
  Bus bus = make();
  const hal::Nanos wire = hal::wire_time(8, 1'000'000) + hal::wire_time(8, 1'000'000);
  int ok = 0;
  for (int i = 0; i < 5000; ++i) {  // fewer than 2^16 requests: the numbers do not wrap
    std::array<std::uint8_t, 2> out{};
    const std::uint64_t first = port.requests();
    const auto t0 = clock.now();
    const auto r = bus.read(1, i % 2 == 0 ? kPresentPosition.address : kPresentLoad.address, out);
    if (!r) continue;
    ++ok;
    ASSERT_GE(clock.now() - t0, wire) << "read " << i;
    const auto seq = static_cast<std::uint64_t>(out[0] | (out[1] << 8U));
    ASSERT_GE(seq, first & 0xFFFFU) << "read " << i << " took an earlier request's reply";
    ASSERT_LT(seq, port.requests() & 0xFFFFU) << "read " << i;
  }
  EXPECT_GT(ok, 4900);  // a lost or late reply is retried
  EXPECT_GT(bus.stats().late, 0U);
  EXPECT_GT(bus.link_timing().samples, 4000U);
}

TEST(BusWrongLength, AStatusOfTheWrongLengthIsSkippedAndTheRightOneTaken) {
  FakeClock clock;
  ScriptedPort port{clock};
  hal::NoDirectionPin pin;
  BusOptions o;
  o.retries = 0;
  Bus bus(port, clock, pin, o);
  const Bytes stale = status_packet(1, Bytes{1, 2, 3, 4});
  const Bytes ack = status_packet(1, {});
  port.then(Script{Chunk{stale, 100us}, Chunk{ack, 150us}});
  const std::array<std::uint8_t, 1> on{1};
  const auto r = bus.write(1, kLed.address, on);
  ASSERT_TRUE(r) << to_string(r.error());
  EXPECT_TRUE(r->replied);
  EXPECT_EQ(bus.stats().wrong_lengths, 1U);
  EXPECT_EQ(bus.stats().packets_received, 1U);
}

// ID 1 answers its PING twice (a duplicate from a repeater, or a reply held by an adapter),
// the second time `after` the first PING: a PING status must never be taken for the answer to
// the READ of the model ("model 0"). Heard in the scan's wait for a quiet line, or skipped by
// the READ as a status of the wrong length.
ScanHit scan_with_a_duplicate_ping_reply(hal::Nanos after, BusStats& stats) {
  FakeClock clock;
  ScriptedPort port{clock};
  hal::NoDirectionPin pin;
  Bus bus(port, clock, pin);
  port.responder = [&](std::span<const std::uint8_t> w) -> Script {
    if (w[2] != 1) return {};
    if (w[4] == 0x01)
      return {Chunk{status_packet(1, {}), 10us}, Chunk{status_packet(1, {}), after}};
    return {Chunk{status_packet(1, Bytes{12, 0, 24})}};
  };
  const std::array<std::uint8_t, 2> ids{1, 2};
  const auto hits = bus.scan(ids);
  stats = bus.stats();
  EXPECT_EQ(hits.size(), 1U);
  return hits.empty() ? ScanHit{} : hits[0];
}

TEST(BusScan, AStragglingPingReplyNeverAnswersTheModelRead) {
  // Factory return delay: a PING deadline is 60 + 500 + 60 + 200 + 300 = 1120 us. ID 2's
  // window ends 10 + 1120 us after the start; the quiet wait after it lasts 1060 us.
  BusStats stats;
  ScanHit hit = scan_with_a_duplicate_ping_reply(1700us, stats);  // in the quiet wait
  EXPECT_EQ(hit.model, 12);
  EXPECT_EQ(hit.firmware, 24);
  EXPECT_EQ(stats.wrong_lengths, 0U);
  hit = scan_with_a_duplicate_ping_reply(2400us, stats);  // after it: in the READ's window
  EXPECT_EQ(hit.model, 12);
  EXPECT_EQ(hit.firmware, 24);
  EXPECT_EQ(stats.wrong_lengths, 1U);
}

TEST(LatencyHistogramTest, QuantilesAreWithinABucketOfTheTruth) {
  LatencyHistogram h;
  EXPECT_EQ(h.quantile(0.5), hal::Nanos{0});
  for (int i = 1; i <= 1000; ++i) h.add(std::chrono::microseconds{i});
  EXPECT_EQ(h.count(), 1000U);
  auto near = [](hal::Nanos got, double want_us) {
    const double us = static_cast<double>(got.count()) / 1e3;
    return us >= want_us * (1 - 1.0 / 16) && us <= want_us * (1 + 1.0 / 16);
  };
  EXPECT_TRUE(near(h.quantile(0.5), 500)) << h.quantile(0.5).count();
  EXPECT_TRUE(near(h.quantile(0.99), 990)) << h.quantile(0.99).count();
  EXPECT_TRUE(near(h.quantile(1.0), 1000)) << h.quantile(1.0).count();
  // Exact below 32 us; beyond a second everything is the last bucket.
  LatencyHistogram small;
  small.add(7us);
  small.add(7us);
  small.add(31us);
  EXPECT_EQ(small.quantile(0.5), 7us);
  EXPECT_EQ(small.quantile(1.0), 31us);
  small.add(std::chrono::seconds{5});
  EXPECT_GE(small.quantile(1.0), std::chrono::milliseconds{1000});
  small.clear();
  EXPECT_EQ(small.count(), 0U);
}

TEST(BusAllocation, TransactionsRetriesAndQuietWaitsAllocateNothing) {
  FakeClock clock;
  testing::InMemoryServoPort port{clock};
  port.drop_every = 5;  // every fifth reply lost: timeouts, retries, quiet waits
  hal::NoDirectionPin pin;
  BusOptions o;
  o.retries = 1;
  Bus bus(port, clock, pin, o);
  std::array<std::uint8_t, 2> out{};
  for (int i = 0; i < 10; ++i) (void)bus.read(1, kPresentPosition.address, out);
  const std::array<std::uint8_t, 1> on{1};
  const test::AllocationCount count;
  int ok = 0;
  for (int i = 0; i < 200; ++i) {
    ok += bus.read(1, kPresentPosition.address, out) ? 1 : 0;
    ok += bus.write(1, kLed.address, on, Retry::kIdempotent) ? 1 : 0;
  }
  (void)bus.link_timing();
  EXPECT_EQ(count.count(), 0);
  EXPECT_EQ(ok, 400);  // every lost reply was retried
  EXPECT_GT(bus.stats().quiet_waits, 50U);
}

}  // namespace
// Every READ size the AX-12 can answer (1..50 bytes) lands in the caller's buffer whole and
// exactly: the small sizes take the fixed-size copies, the large ones a plain copy, and no byte
// beyond the buffer is touched.
TEST(BusRead, EveryReadSizeCopiesExactlyTheReply) {
  FakeClock clock;
  testing::InMemoryServoPort port{clock};
  hal::NoDirectionPin pin;
  ASSERT_TRUE(port.open("memory", 1'000'000));
  Bus bus(port, clock, pin);
  for (std::size_t n = 1; n <= kMaxStatusParams; ++n) {
    std::array<std::uint8_t, kMaxStatusParams + 2> buf{};
    buf.fill(0xEE);  // a guard byte before and after the n bytes read
    const auto r = bus.read(1, 0, std::span<std::uint8_t>(buf).subspan(1, n));
    ASSERT_TRUE(r) << n;
    EXPECT_EQ(buf[0], 0xEE) << n;
    for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(buf[1 + k], 0x10 + k) << n << " byte " << k;
    EXPECT_EQ(buf[1 + n], 0xEE) << n;
  }
}

}  // namespace snake3::dxl

// Reads bounded in time (Bus::read with not_after): what the control loop uses so that the
// next tick's goals go out on time whatever the replies do.
namespace snake3::dxl {
namespace {

// READ(1, 36, 6) at 1 Mbps, return delay 0: 8 + 12 bytes of wire, the floor's margins.
constexpr hal::Nanos kRead6Floor = 80us + 120us + 200us + 300us;

TEST_F(LinkTest, AReadThatCannotEndByItsLimitIsNotStartedAndSendsNothing) {
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  const auto t0 = clock.now();
  const auto r = bus.read(1, kPresentPosition.address, out, t0 + kRead6Floor - 1ns);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kNoTime);
  EXPECT_EQ(port.requests(), 0U);
  EXPECT_EQ(clock.now(), t0);  // no time spent
  EXPECT_EQ(bus.stats().packets_sent, 0U);
  // With exactly its deadline left, it runs.
  const auto r2 = bus.read(1, kPresentPosition.address, out, t0 + kRead6Floor);
  ASSERT_TRUE(r2) << to_string(r2.error());
}

TEST_F(LinkTest, ABoundedReadNeverRunsPastItsLimitWhateverTheResponderDoes) {
  // A responder that is sometimes 3 ms late, sometimes silent, sometimes on time: every
  // bounded read, retries and quiet waits included, ends by its limit.
  options.retries = 2;
  std::mt19937 rng(7);
  std::vector<int> kind(4000);
  for (auto& k : kind) k = static_cast<int>(rng() % 4U);
  port.latency = [&](std::uint64_t seq) {
    return kind[static_cast<std::size_t>(seq % kind.size())] == 1 ? 3ms : 100us;
  };
  port.answer = [&](std::span<const std::uint8_t> req, std::uint64_t seq) -> std::optional<Bytes> {
    if (kind[static_cast<std::size_t>(seq % kind.size())] == 2) return std::nullopt;
    return servo_1(req, seq);
  };
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  int no_time = 0;
  int ok = 0;
  for (int tick = 0; tick < 500; ++tick) {
    const hal::Nanos limit = clock.now() + 9ms;
    for (int k = 0; k < 8; ++k) {
      const auto r = bus.read(1, kPresentPosition.address, out, limit);
      ASSERT_LE(clock.now(), limit) << "tick " << tick << " read " << k;
      if (!r && r.error() == BusError::kNoTime) {
        ++no_time;
        break;
      }
      if (r) ++ok;
    }
    clock.sleep_until(limit + 1ms);
  }
  EXPECT_GT(no_time, 0);
  EXPECT_GT(ok, 500);
}

TEST_F(LinkTest, AnOwedQuietWaitIsCutAtTheLimitAndStaysOwed) {
  // The first read times out at the floor; its reply comes 1 ms late, inside the quiet wait,
  // and teaches the bus that replies take that long: the line must now stay quiet for longer
  // than the next read's limit allows. The wait stops at the limit (kNoTime, nothing sent)
  // and is owed to the next read, which finds the line quiet and is answered by its own reply.
  options.retries = 0;
  port.latency = [](std::uint64_t seq) { return seq == 0 ? 1ms : 100us; };
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  EXPECT_EQ(bus.read(1, kPresentPosition.address, out).error(), BusError::kTimeout);
  const auto t1 = clock.now();
  const auto r = bus.read(1, kPresentPosition.address, out, t1 + 1500us);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kNoTime);
  EXPECT_LE(clock.now(), t1 + 1500us);
  EXPECT_EQ(port.requests(), 1U);
  clock.advance(10ms);
  const std::uint64_t seq = port.requests();
  const auto r2 = bus.read(1, kPresentPosition.address, out, clock.now() + 9ms);
  ASSERT_TRUE(r2) << to_string(r2.error());
  EXPECT_EQ(out[0] | (out[1] << 8U), static_cast<int>(seq));  // its own reply
  EXPECT_EQ(bus.stats().late, 1U);  // the first read's reply, heard in the owed wait
}

TEST_F(LinkTest, ARetryThatCannotEndByTheLimitIsNotReadNeverAMissingReply) {
  // One lost reply and no time left to retry it: the read was not finished, so it is
  // kNoTime ("not read this tick"), never the timeout the control loop counts as missing.
  options.retries = 2;
  port.answer = [](std::span<const std::uint8_t> req, std::uint64_t seq) -> std::optional<Bytes> {
    if (seq == 0) return std::nullopt;  // the first reply lost
    return servo_1(req, seq);
  };
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  const auto t0 = clock.now();
  // Room for one attempt and not for its quiet wait and a second one.
  const auto r = bus.read(1, kPresentPosition.address, out, t0 + kRead6Floor + 500us);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kNoTime);
  EXPECT_EQ(port.requests(), 1U);
  EXPECT_EQ(bus.stats().retries, 0U);
  EXPECT_EQ(bus.stats().timeouts, 1U);
  EXPECT_EQ(bus.stats().retries_cut, 1U);
  EXPECT_LE(clock.now(), t0 + kRead6Floor + 500us);
  // The next tick has the time: the owed quiet wait, then its own reply.
  clock.advance(10ms);
  const auto r2 = bus.read(1, kPresentPosition.address, out, clock.now() + 9ms);
  ASSERT_TRUE(r2) << to_string(r2.error());
  EXPECT_EQ(bus.stats().retries_cut, 1U);
}

TEST_F(LinkTest, ARetryWhoseQuietWaitCannotEndByTheLimitIsNotReadEither) {
  // The lost reply's quiet wait hears a late reply that keeps the line busy past the limit:
  // the retry is never sent, and the read is kNoTime, not a missing reply.
  options.retries = 2;
  port.latency = [](std::uint64_t seq) { return seq == 0 ? 1ms : 100us; };
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  const auto t0 = clock.now();
  // The attempt times out at the floor (700 us); its reply comes at about 1.1 ms, and the
  // line must then stay quiet for a deadline more: past the limit.
  const auto r = bus.read(1, kPresentPosition.address, out, t0 + 1500us);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kNoTime);
  EXPECT_EQ(port.requests(), 1U);
  EXPECT_EQ(bus.stats().retries_cut, 1U);
  EXPECT_LE(clock.now(), t0 + 1500us);
}

TEST_F(LinkTest, NoProbeIsSentInWhatIsLeftAfterAnOwedQuietWait) {
  // Replies 3 ms late, learnt: a read's deadline is about 3.7 ms. One reply is lost, and the
  // quiet wait it owes leaves 2 ms of the next read's limit: more than the floor, less than
  // the link needs. A probe cut to those 2 ms could only fail, and its late reply would owe
  // the next read another wait; it is not sent (kNoTime), nothing is owed, and the read after
  // it, with its whole limit, is answered by its own reply.
  options.retries = 0;
  port.latency = [](std::uint64_t) { return 3ms; };
  bool lose = false;
  port.answer = [&](std::span<const std::uint8_t> req, std::uint64_t seq) -> std::optional<Bytes> {
    if (lose) return std::nullopt;
    return servo_1(req, seq);
  };
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  for (int k = 0; k < 20; ++k) (void)bus.read(1, kPresentPosition.address, out);
  clock.advance(100ms);
  ASSERT_TRUE(bus.read(1, kPresentPosition.address, out));  // learnt
  const hal::Nanos deadline = bus.reply_timeout(1, 8, 12);
  ASSERT_GT(deadline, 3ms);
  ASSERT_LT(deadline, 5ms);
  lose = true;  // the next reply lost
  EXPECT_EQ(bus.read(1, kPresentPosition.address, out).error(), BusError::kTimeout);
  lose = false;
  const std::uint64_t sent = port.requests();
  const std::uint64_t waits = bus.stats().quiet_waits;
  const auto t1 = clock.now();
  const hal::Nanos limit = t1 + deadline + 2ms;
  const auto r = bus.read(1, kPresentPosition.address, out, limit);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kNoTime);
  EXPECT_EQ(port.requests(), sent);  // no probe sent
  EXPECT_LE(clock.now(), limit);
  clock.sleep_until(limit + 1ms);
  const std::uint64_t seq = port.requests();
  const auto r2 = bus.read(1, kPresentPosition.address, out, clock.now() + 9ms);
  ASSERT_TRUE(r2) << to_string(r2.error());
  EXPECT_EQ(out[0] | (out[1] << 8U), static_cast<int>(seq));  // its own reply
  EXPECT_EQ(bus.stats().quiet_waits, waits + 1);              // no second wait owed
}

TEST_F(LinkTest, ASilentServoWithTimeForEveryAttemptIsStillAMissingReply) {
  options.retries = 2;
  port.answer = [](std::span<const std::uint8_t>, std::uint64_t) -> std::optional<Bytes> {
    return std::nullopt;  // silent
  };
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  const auto t0 = clock.now();
  const auto r = bus.read(1, kPresentPosition.address, out, t0 + 9ms);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), BusError::kTimeout);  // every attempt made and failed: missing
  EXPECT_EQ(port.requests(), 3U);
  EXPECT_EQ(bus.stats().retries, 2U);
  EXPECT_EQ(bus.stats().retries_cut, 0U);
  EXPECT_LE(clock.now(), t0 + 9ms);
}

TEST_F(LinkTest, TheGoalsGoOutAtOnceWhileAQuietWaitIsOwed) {
  // The tick's SYNC_WRITE expects no reply: a late reply cannot be taken for anything it
  // waits for, so it is sent without waiting; the wait is kept for the next READ.
  options.retries = 0;
  port.latency = [](std::uint64_t seq) { return seq == 0 ? 600us : 100us; };
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  EXPECT_EQ(bus.read(1, kPresentPosition.address, out).error(), BusError::kTimeout);
  const auto t1 = clock.now();
  const std::array<std::uint8_t, 4> goal{0x00, 0x02, 0x00, 0x01};
  const std::array<SyncEntry, 1> entries{SyncEntry{1, goal}};
  ASSERT_TRUE(bus.sync_write(kGoalPosition.address, 4, entries));
  EXPECT_LT(clock.now() - t1, 200us);  // its own wire time, no quiet wait
  EXPECT_EQ(bus.stats().quiet_waits, 0U);
  const auto r = bus.read(1, kPresentPosition.address, out);
  ASSERT_TRUE(r) << to_string(r.error());
  EXPECT_EQ(bus.stats().quiet_waits, 1U);
  EXPECT_EQ(bus.stats().late, 1U);
}

TEST_F(LinkTest, ADeadlineGrownPastTheLimitIsProbedAndShrinksAgain) {
  // Replies 20 ms late teach a deadline longer than any tick; when the link is fast again, a
  // bounded read still goes out as a probe (its deadline cut to the limit), its reply in time
  // is a sample, and the deadline comes down: a grown deadline never locks the loop out.
  std::uint64_t slow_until = 40;
  port.latency = [&](std::uint64_t seq) { return seq < slow_until ? 20ms : 100us; };
  Bus bus = make();
  std::array<std::uint8_t, 6> out{};
  for (int k = 0; k < 12; ++k) (void)bus.read(1, kPresentPosition.address, out);
  clock.advance(100ms);
  slow_until = port.requests();
  ASSERT_GT(bus.reply_timeout(1, 8, 12), 9ms);
  int ok = 0;
  for (int tick = 0; tick < 200; ++tick) {
    const hal::Nanos limit = clock.now() + 9ms;
    const auto r = bus.read(1, kPresentPosition.address, out, limit);
    EXPECT_LE(clock.now(), limit);
    if (r) ++ok;
    clock.sleep_until(limit + 1ms);
  }
  EXPECT_GT(ok, 150);
  EXPECT_LT(bus.reply_timeout(1, 8, 12), 9ms);
}

}  // namespace
}  // namespace snake3::dxl
