// The console's hand-offs: the triple buffer never gives a torn or stale-then-older snapshot,
// the command ring keeps order, refuses when full and wraps its 32-bit counters; both under a
// writer and a reader thread at full speed.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>

#include "run/console_link.hpp"

namespace snake3::app {
namespace {

// A payload whose fields must agree: a torn read would mix two writes.
struct Payload {
  std::uint32_t n = 0;
  std::array<std::uint32_t, 64> copies{};
};

TEST(TripleBuffer, ReaderSeesTheLatestPublished) {
  TripleBuffer<Payload> tb;
  EXPECT_FALSE(tb.acquire());  // nothing published yet
  tb.write_slot().n = 1;
  tb.publish();
  tb.write_slot().n = 2;
  tb.publish();
  ASSERT_TRUE(tb.acquire());
  EXPECT_EQ(tb.read_slot().n, 2U);  // the older one was overwritten, never queued
  EXPECT_FALSE(tb.acquire());       // nothing new: the reader keeps its slot
  EXPECT_EQ(tb.read_slot().n, 2U);
  tb.write_slot().n = 3;
  tb.publish();
  ASSERT_TRUE(tb.acquire());
  EXPECT_EQ(tb.read_slot().n, 3U);
}

TEST(TripleBuffer, NoTornOrOlderSnapshotUnderConcurrency) {
  TripleBuffer<Payload> tb;
  constexpr std::uint32_t kWrites = 200000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint32_t i = 1; i <= kWrites; ++i) {
      Payload& p = tb.write_slot();
      p.n = i;
      p.copies.fill(i);
      tb.publish();
    }
    done = true;
  });
  std::uint32_t last = 0, reads = 0, torn = 0, backwards = 0;
  for (;;) {
    const bool finished = done.load();
    if (!tb.acquire()) {
      if (finished) break;
      continue;
    }
    const Payload& p = tb.read_slot();
    for (const auto c : p.copies) torn += c != p.n ? 1U : 0U;
    backwards += p.n < last ? 1U : 0U;
    last = p.n;
    ++reads;
  }
  writer.join();
  EXPECT_EQ(torn, 0U);
  EXPECT_EQ(backwards, 0U);
  EXPECT_GT(reads, 0U);
  EXPECT_EQ(last, kWrites);  // the last write is what stays  // the last write is what stays
}

TEST(SpscRing, KeepsOrderAndRefusesWhenFull) {
  SpscRing<int, 8> r;
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(r.push(i));
  EXPECT_FALSE(r.push(8));  // full: nothing stored, the caller answers 503
  EXPECT_EQ(r.size(), 8U);
  int v = -1;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(r.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.pop(v));
}

TEST(SpscRing, CountersWrapAround) {
  // The 32-bit counters start 5 below 2^32: pushing and popping across the wrap keeps the
  // order, the size and the full/empty answers exact (unsigned differences).
  SpscRing<std::uint32_t, 8> r(0xFFFFFFFBU);
  std::uint32_t next_in = 0, next_out = 0, out = 0;
  for (int round = 0; round < 20; ++round) {
    for (int k = 0; k < 8; ++k) ASSERT_TRUE(r.push(next_in++));
    EXPECT_FALSE(r.push(999));
    EXPECT_EQ(r.size(), 8U);
    for (int k = 0; k < 5; ++k) {
      ASSERT_TRUE(r.pop(out));
      EXPECT_EQ(out, next_out++);
    }
    EXPECT_EQ(r.size(), 3U);
    for (int k = 0; k < 3; ++k) {
      ASSERT_TRUE(r.pop(out));
      EXPECT_EQ(out, next_out++);
    }
    EXPECT_FALSE(r.pop(out));
  }
}

TEST(SpscRing, EveryItemOnceInOrderAcrossThreads) {
  SpscRing<std::uint32_t, 8> r;
  constexpr std::uint32_t kItems = 200000;
  std::thread producer([&] {
    for (std::uint32_t i = 1; i <= kItems;) {
      if (r.push(i)) ++i;
    }
  });
  std::uint32_t expect = 1, out = 0;
  while (expect <= kItems) {
    if (!r.pop(out)) continue;
    ASSERT_EQ(out, expect);
    ++expect;
  }
  producer.join();
  EXPECT_FALSE(r.pop(out));
}

TEST(ConsoleLink, CommandsGetSequenceNumbersAndTheQueueIsBounded) {
  ConsoleLink link;
  ConsoleCommand c;
  std::uint32_t last = 0;
  for (std::uint32_t i = 0; i < kConsoleQueueSlots; ++i) {
    const std::uint32_t seq = link.push_command(c);
    EXPECT_GT(seq, last);
    last = seq;
  }
  EXPECT_EQ(link.push_command(c), 0U);  // full
  ConsoleCommand out;
  ASSERT_TRUE(link.pop_command(out));
  EXPECT_EQ(out.seq, 1U);
  EXPECT_NE(link.push_command(c), 0U);
}

TEST(ConsoleLink, LatestIsADefaultSnapshotBeforeTheFirstTick) {
  ConsoleLink link;
  EXPECT_EQ(link.latest().tick, 0U);
  EXPECT_EQ(link.latest().state, RunState::kStartup);
  link.write_slot().tick = 7;
  link.write_slot().state = RunState::kGait;
  link.publish();
  EXPECT_EQ(link.latest().tick, 7U);
  EXPECT_EQ(link.latest().state, RunState::kGait);
}

TEST(ConsoleLink, AtomicsAre32BitAndLockFree) {
  // The ARM920T has no lock-free 64-bit atomics: the hand-offs use 32-bit ones only.
  const std::atomic<std::uint32_t> a{0};
  EXPECT_TRUE(a.is_lock_free());
  EXPECT_EQ(sizeof(a), 4U);
}

}  // namespace
}  // namespace snake3::app
