// The streaming status parser: any chunking, garbage, FF runs, impossible headers, bad
// checksums, truncation, and packets hidden inside rejected ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "snake3/dxl/status_parser.hpp"

namespace snake3::dxl {
namespace {

using Bytes = std::vector<std::uint8_t>;

struct Seen {
  std::uint8_t id;
  std::uint8_t error;
  Bytes params;
  friend bool operator==(const Seen&, const Seen&) = default;
};

std::vector<Seen> parse(StatusParser& p, const Bytes& in) {
  std::vector<Seen> out;
  p.feed(in, [&](const StatusPacket& s) {
    out.push_back({s.id, s.error.raw, Bytes(s.params().begin(), s.params().end())});
  });
  return out;
}

std::vector<Seen> parse(const Bytes& in) {
  StatusParser p;
  return parse(p, in);
}

const Bytes kTemp32{0xFF, 0xFF, 0x01, 0x03, 0x00, 0x20, 0xDB};  // read temperature: 32 degC
const Bytes kPingOk{0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC};
const Seen kTemp32Seen{1, 0, {0x20}};
const Seen kPingOkSeen{1, 0, {}};

Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes all;
  for (const auto& p : parts) all.insert(all.end(), p.begin(), p.end());
  return all;
}

TEST(StatusParser, DecodesAReply) {
  EXPECT_EQ(parse(kTemp32), std::vector<Seen>{kTemp32Seen});
  StatusParser p;
  (void)parse(p, kTemp32);
  EXPECT_EQ(p.stats().packets, 1U);
  EXPECT_FALSE(p.in_packet());
}

TEST(StatusParser, DecodesEveryErrorBit) {
  const auto seen = parse({0xFF, 0xFF, 0x01, 0x02, 0x24, 0xD8});
  ASSERT_EQ(seen.size(), 1U);
  EXPECT_EQ(seen[0].error, 0x24);  // overload + overheating, both kept
}

TEST(StatusParser, EveryChunkingOfTwoRepliesGivesTheSamePackets) {
  // Every way of cutting the 13-byte stream into chunks: 2^12 cut patterns.
  const Bytes stream = cat({kTemp32, kPingOk});
  const std::size_t cuts = stream.size() - 1;
  for (std::uint32_t mask = 0; mask < (1U << cuts); ++mask) {
    StatusParser p;
    std::vector<Seen> seen;
    std::size_t start = 0;
    for (std::size_t i = 0; i < stream.size(); ++i) {
      const bool cut_after = i == stream.size() - 1 || ((mask >> i) & 1U) != 0;
      if (!cut_after) continue;
      const Bytes chunk(stream.begin() + static_cast<std::ptrdiff_t>(start),
                        stream.begin() + static_cast<std::ptrdiff_t>(i + 1));
      auto got = parse(p, chunk);
      seen.insert(seen.end(), got.begin(), got.end());
      start = i + 1;
    }
    ASSERT_EQ(seen, (std::vector<Seen>{kTemp32Seen, kPingOkSeen})) << "cut mask " << mask;
  }
}

TEST(StatusParser, SkipsGarbageBeforeAndBetweenPackets) {
  const auto seen = parse(cat({{0x00, 0x13, 0xFF, 0x42}, kTemp32, {0xAA, 0xFF}, kPingOk}));
  EXPECT_EQ(seen, (std::vector<Seen>{kTemp32Seen, kPingOkSeen}));
}

TEST(StatusParser, ResyncsOnARunOfHeaderBytes) {
  EXPECT_EQ(parse(cat({{0xFF}, kPingOk})), std::vector<Seen>{kPingOkSeen});  // FF FF FF
  EXPECT_EQ(parse(cat({{0xFF, 0xFF, 0xFF}, kPingOk})), std::vector<Seen>{kPingOkSeen});
}

TEST(StatusParser, RejectsAnImpossibleIdAndFindsThePacketAfter) {
  StatusParser p;
  // 0xFE: broadcast never replies.
  EXPECT_EQ(parse(p, cat({{0xFF, 0xFF, 0xFE, 0x02, 0x00, 0xFF}, kPingOk})),
            std::vector<Seen>{kPingOkSeen});
  EXPECT_GE(p.stats().bad_headers, 1U);
}

TEST(StatusParser, RejectsAnImpossibleLength) {
  StatusParser p;
  // LEN 1 (< 2) and LEN 0xC8 (more than the table holds) would swallow the packet after.
  EXPECT_EQ(parse(p, cat({{0xFF, 0xFF, 0x01, 0x01}, kPingOk})), std::vector<Seen>{kPingOkSeen});
  EXPECT_EQ(parse(p, cat({{0xFF, 0xFF, 0x01, 0xC8}, kTemp32})), std::vector<Seen>{kTemp32Seen});
  EXPECT_EQ(p.stats().bad_headers, 2U);
  // The largest legal reply: all 50 bytes of the table.
  Bytes full{0xFF, 0xFF, 0x02, 52, 0x00};
  for (int i = 0; i < 50; ++i) full.push_back(static_cast<std::uint8_t>(i));
  unsigned sum = 0x02 + 52;
  for (int i = 0; i < 50; ++i) sum += static_cast<unsigned>(i);
  full.push_back(static_cast<std::uint8_t>(~sum & 0xFFU));
  const auto seen = parse(full);
  ASSERT_EQ(seen.size(), 1U);
  EXPECT_EQ(seen[0].params.size(), 50U);
}

TEST(StatusParser, CountsAWrongChecksumAndDeliversNothingForIt) {
  StatusParser p;
  Bytes bad = kTemp32;
  bad.back() ^= 0x01;
  EXPECT_TRUE(parse(p, bad).empty());
  EXPECT_EQ(p.stats().checksum_errors, 1U);
  EXPECT_EQ(parse(p, kTemp32), std::vector<Seen>{kTemp32Seen});  // and recovers
}

TEST(StatusParser, FindsAPacketThatStartsInsideARejectedOne) {
  // A byte lost in the first reply (its LEN byte says 3, only 2 follow): the parser takes
  // bytes of the next reply as the checksum, rejects, and rescans to find the second reply.
  const Bytes damaged{0xFF, 0xFF, 0x01, 0x03, 0x00, 0xDB};  // param 0x20 lost
  const auto seen = parse(cat({damaged, kPingOk}));
  EXPECT_EQ(seen, std::vector<Seen>{kPingOkSeen});
}

TEST(StatusParser, ATruncatedPacketStaysPendingUntilReset) {
  StatusParser p;
  EXPECT_TRUE(parse(p, {0xFF, 0xFF, 0x01, 0x03, 0x00}).empty());
  EXPECT_TRUE(p.in_packet());
  p.reset();
  EXPECT_FALSE(p.in_packet());
  EXPECT_EQ(parse(p, kPingOk), std::vector<Seen>{kPingOkSeen});
}

TEST(StatusParser, AnEchoedInstructionLooksLikeAStatus) {
  // Why echo mode exists: a PING's echo FF FF 01 02 01 FB is a well-formed status of ID 1
  // with the Input Voltage bit. The parser cannot tell; the bus must strip echoes first.
  const auto seen = parse({0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB});
  ASSERT_EQ(seen.size(), 1U);
  EXPECT_EQ(seen[0].error, 0x01);
}

// The parser's bulk paths (a whole packet at once, a candidate extended a piece at a time)
// must decide exactly what the rules decide: the same packets, checksum errors and pending
// state as a reference scan, and the same statistics in every chunking, on streams of packets,
// garbage, FF runs, bad headers, bad checksums and cut packets (short replies and ones up to the
// whole table), in every chunk size and in pieces of random sizes.
TEST(StatusParser, EveryChunkSizeGivesWhatByteAtATimeGives) {
  std::uint32_t seed = 12345;
  auto rnd = [&seed] {
    seed = seed * 1664525U + 1013904223U;
    return seed >> 8U;
  };
  for (int trial = 0; trial < 200; ++trial) {
    Bytes stream;
    for (int k = 0; k < 12; ++k) {
      const unsigned kind = rnd() % 6U;
      const auto id = static_cast<std::uint8_t>(rnd() % 256U);
      // Mostly short replies, one in five up to the whole table (several words a piece).
      const auto n =
          static_cast<std::uint8_t>(rnd() % 5U == 0 ? rnd() % (kMaxStatusParams + 1) : rnd() % 8U);
      Bytes pk{0xFF, 0xFF, static_cast<std::uint8_t>(id % 254U), static_cast<std::uint8_t>(n + 2),
               static_cast<std::uint8_t>(rnd() % 4U)};
      for (unsigned q = 0; q < n; ++q) pk.push_back(static_cast<std::uint8_t>(rnd()));
      pk.push_back(checksum(std::span<const std::uint8_t>(pk).subspan(2)));
      if (kind == 1) pk.back() ^= 0x01;                              // bad checksum
      if (kind == 2) pk.resize(1 + rnd() % (pk.size() - 1));         // cut short
      if (kind == 3) pk[2] = id;                                     // maybe an impossible ID
      if (kind == 4) pk[3] = static_cast<std::uint8_t>(rnd() % 3U);  // maybe an impossible LEN
      if (kind == 5) pk.insert(pk.begin(), 0xFF);                    // an FF run
      stream.insert(stream.end(), pk.begin(), pk.end());
      if (rnd() % 4U == 0) stream.push_back(static_cast<std::uint8_t>(rnd()));  // garbage
    }
    // The reference, as the header comment states the rules: a candidate at i is taken when
    // it is whole and valid; a rejected one moves the search on by one byte; a valid start
    // still incomplete at the end stays pending.
    std::vector<Seen> want;
    std::uint64_t want_checksum_errors = 0;
    bool want_pending = false;
    for (std::size_t i = 0; i < stream.size();) {
      const std::size_t left = stream.size() - i;
      const std::uint8_t* c = stream.data() + i;
      if (c[0] != 0xFF) {
        ++i;
        continue;
      }
      if (left < 2 || (c[1] == 0xFF && left < 3) || (c[1] == 0xFF && c[2] <= kMaxId && left < 4)) {
        want_pending = true;
        break;
      }
      if (c[1] != 0xFF || c[2] > kMaxId || c[3] < 2 || c[3] > kMaxStatusParams + 2) {
        ++i;
        continue;
      }
      const std::size_t total = std::size_t{c[3]} + 4;
      if (left < total) {
        want_pending = true;
        break;
      }
      if (checksum(std::span<const std::uint8_t>(c + 2, total - 3)) != c[total - 1]) {
        ++want_checksum_errors;
        ++i;
        continue;
      }
      want.push_back({c[2], c[4], Bytes(c + 5, c + total - 1)});
      i += total;
    }
    StatusParser bytewise;
    for (const auto b : stream) (void)parse(bytewise, Bytes{b});
    for (std::size_t chunk = 1; chunk <= stream.size(); ++chunk) {
      StatusParser p;
      std::vector<Seen> seen;
      for (std::size_t off = 0; off < stream.size(); off += chunk) {
        const auto end = std::min(stream.size(), off + chunk);
        const auto got = parse(p, Bytes(stream.begin() + static_cast<std::ptrdiff_t>(off),
                                        stream.begin() + static_cast<std::ptrdiff_t>(end)));
        seen.insert(seen.end(), got.begin(), got.end());
      }
      ASSERT_EQ(seen, want) << "trial " << trial << " chunk " << chunk;
      EXPECT_EQ(p.stats().checksum_errors, want_checksum_errors) << trial << " " << chunk;
      EXPECT_EQ(p.in_packet(), want_pending) << trial << " " << chunk;
      EXPECT_EQ(p.stats().bad_headers, bytewise.stats().bad_headers);
      EXPECT_EQ(p.stats().garbage_bytes, bytewise.stats().garbage_bytes);
    }
    // Pieces of every size at once, as a UART hands them over (1 to 20 bytes, at random).
    for (int cut = 0; cut < 20; ++cut) {
      StatusParser p;
      std::vector<Seen> seen;
      for (std::size_t off = 0; off < stream.size();) {
        const auto end = std::min(stream.size(), off + 1 + rnd() % 20U);
        const auto got = parse(p, Bytes(stream.begin() + static_cast<std::ptrdiff_t>(off),
                                        stream.begin() + static_cast<std::ptrdiff_t>(end)));
        seen.insert(seen.end(), got.begin(), got.end());
        off = end;
      }
      ASSERT_EQ(seen, want) << "trial " << trial << " random cut " << cut;
      EXPECT_EQ(p.stats().checksum_errors, want_checksum_errors) << trial << " " << cut;
      EXPECT_EQ(p.in_packet(), want_pending) << trial << " " << cut;
      EXPECT_EQ(p.stats().bad_headers, bytewise.stats().bad_headers);
      EXPECT_EQ(p.stats().garbage_bytes, bytewise.stats().garbage_bytes);
    }
  }
}

}  // namespace
}  // namespace snake3::dxl
