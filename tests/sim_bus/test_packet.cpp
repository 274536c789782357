// The simulator's own instruction decoder and status encoder, against the manual's bytes.
#include <gtest/gtest.h>

#include "raw_master.hpp"
#include "snake3/sim/packet.hpp"

namespace snake3::sim {
namespace {

using test::hex;
using namespace std::chrono_literals;

std::vector<Instruction> feed_all(InstructionDecoder& d, const test::Bytes& b, hal::Nanos t0 = {},
                                  hal::Nanos gap = 10us) {
  std::vector<Instruction> out;
  hal::Nanos t = t0;
  for (auto x : b) {
    if (auto p = d.feed(x, t)) out.push_back(*p);
    t += gap;
  }
  return out;
}

TEST(InstructionDecoder, DecodesTheManualsReadExample) {
  InstructionDecoder d;
  auto pkts = feed_all(d, hex("FF FF 01 04 02 2B 01 CC"));
  ASSERT_EQ(pkts.size(), 1U);
  EXPECT_EQ(pkts[0].id, 1);
  EXPECT_EQ(pkts[0].instruction, inst::kRead);
  ASSERT_EQ(pkts[0].param_count, 2U);
  EXPECT_EQ(pkts[0].params[0], 0x2B);
  EXPECT_EQ(pkts[0].params[1], 0x01);
  EXPECT_TRUE(pkts[0].checksum_ok);
}

TEST(InstructionDecoder, FlagsABadChecksumButStillFramesThePacket) {
  InstructionDecoder d;
  auto pkts = feed_all(d, hex("FF FF 01 02 01 FA"));
  ASSERT_EQ(pkts.size(), 1U);
  EXPECT_FALSE(pkts[0].checksum_ok);
}

TEST(InstructionDecoder, ResyncsOnGarbageAndExtraHeaderBytes) {
  InstructionDecoder d;
  auto pkts = feed_all(d, hex("00 13 FF 07 FF FF FF FF 01 02 01 FB"));
  ASSERT_EQ(pkts.size(), 1U);
  EXPECT_EQ(pkts[0].id, 1);
  EXPECT_TRUE(pkts[0].checksum_ok);
}

TEST(InstructionDecoder, ImpossibleLenRestartsTheSearch) {
  InstructionDecoder d;
  auto pkts = feed_all(d, hex("FF FF 01 01 FF FF 01 02 01 FB"));
  ASSERT_EQ(pkts.size(), 1U);
  EXPECT_EQ(pkts[0].instruction, inst::kPing);
  EXPECT_EQ(d.dropped(), 1U);
}

TEST(InstructionDecoder, DropsAPacketWhoseBytesAreMoreThan100msApart) {
  InstructionDecoder d;
  const auto b = hex("FF FF 01 02 01 FB");
  EXPECT_TRUE(feed_all(d, test::Bytes(b.begin(), b.begin() + 3), 0ms).empty());
  // The rest arrives 150 ms later: the servo has given up; a fresh packet then decodes.
  EXPECT_TRUE(feed_all(d, test::Bytes(b.begin() + 3, b.end()), 150ms).empty());
  EXPECT_EQ(d.dropped(), 1U);
  EXPECT_EQ(feed_all(d, b, 300ms).size(), 1U);
}

TEST(InstructionDecoder, BytesUpTo100msApartStillMakeAPacket) {
  InstructionDecoder d;
  EXPECT_EQ(feed_all(d, hex("FF FF 01 02 01 FB"), 0ms, 99ms).size(), 1U);
}

TEST(InstructionDecoder, TakesTheLongestPacket) {
  InstructionDecoder d;
  test::Bytes params(253, 0x11);
  auto b = test::packet(kBroadcast, 0x83, params);
  auto pkts = feed_all(d, b);
  ASSERT_EQ(pkts.size(), 1U);
  EXPECT_EQ(pkts[0].param_count, 253U);
  EXPECT_TRUE(pkts[0].checksum_ok);
  std::array<std::uint8_t, kMaxPacketBytes> raw{};
  ASSERT_EQ(pkts[0].serialize(raw), b.size());
  EXPECT_TRUE(std::equal(b.begin(), b.end(), raw.begin()));
}

TEST(EncodeStatus, ProducesTheManualsReplies) {
  const std::uint8_t temp[] = {0x20};
  auto s = encode_status(1, 0, temp);
  EXPECT_EQ(test::Bytes(s.span().begin(), s.span().end()), hex("FF FF 01 03 00 20 DB"));
  auto ov = encode_status(1, 0x24, {});
  EXPECT_EQ(test::Bytes(ov.span().begin(), ov.span().end()), hex("FF FF 01 02 24 D8"));
  auto lock = encode_status(0, 0x08, {});
  EXPECT_EQ(test::Bytes(lock.span().begin(), lock.span().end()), hex("FF FF 00 02 08 F5"));
}

TEST(DescribePacket, NamesInstructionsAndErrorBits) {
  EXPECT_EQ(describe_packet(hex("FF FF 01 04 02 24 06 CE"), false), "READ id=1 addr=36 n=6");
  EXPECT_EQ(describe_packet(hex("FF FF 01 02 24 D8"), true),
            "STATUS id=1 err=0x24[overheating,overload]");
  EXPECT_NE(describe_packet(hex("FF FF 01 02 01 FA"), false).find("BAD_CHECKSUM"),
            std::string::npos);
}

}  // namespace
}  // namespace snake3::sim
