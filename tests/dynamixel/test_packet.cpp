// The instruction encoder: every instruction byte for byte, and every refusal.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "snake3/dxl/packet.hpp"

namespace snake3::dxl {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytes_of(const Encoded& e) {
  EXPECT_TRUE(e.has_value());
  if (!e) return {};
  return {e->span().begin(), e->span().end()};
}

TEST(Checksum, IsTheComplementOfTheSumFromIdToLastParameter) {
  const std::array<std::uint8_t, 3> body{0x01, 0x02, 0x01};  // ID LEN PING
  EXPECT_EQ(checksum(body), 0xFB);
  // The sum wraps: only the low byte counts.
  const std::array<std::uint8_t, 3> big{0xFE, 0xFF, 0x05};
  EXPECT_EQ(checksum(big), static_cast<std::uint8_t>(~(0xFE + 0xFF + 0x05) & 0xFF));
}

TEST(Encode, Ping) {
  EXPECT_EQ(bytes_of(encode_ping(1)), (Bytes{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}));
  const auto p = encode_ping(7);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->id(), 7);
  EXPECT_EQ(p->instruction(), Instruction::kPing);
  EXPECT_EQ(p->size, 6U);
}

TEST(Encode, Read) {
  EXPECT_EQ(bytes_of(encode_read(1, 43, 1)),
            (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x2B, 0x01, 0xCC}));
}

TEST(Encode, ReadRefusesBroadcastAndZeroCount) {
  EXPECT_EQ(encode_read(kBroadcastId, 36, 2).error(), EncodeError::kBadId);
  EXPECT_EQ(encode_read(1, 36, 0).error(), EncodeError::kBadLength);
}

TEST(Encode, WriteLenIsDataPlusThree) {
  const std::array<std::uint8_t, 2> data{0x64, 0xAA};
  EXPECT_EQ(bytes_of(encode_write(1, 12, data)),
            (Bytes{0xFF, 0xFF, 0x01, 0x05, 0x03, 0x0C, 0x64, 0xAA, 0xDC}));
  const std::array<std::uint8_t, 1> one{0x01};
  EXPECT_EQ(bytes_of(encode_write(kBroadcastId, 3, one)),
            (Bytes{0xFF, 0xFF, 0xFE, 0x04, 0x03, 0x03, 0x01, 0xF6}));
}

TEST(Encode, WriteRefusesEmptyDataBadIdAndOverlongData) {
  EXPECT_EQ(encode_write(1, 30, {}).error(), EncodeError::kBadLength);
  const std::array<std::uint8_t, 1> one{0};
  EXPECT_TRUE(encode_write(kBroadcastId, 30, one));                     // 0xFE is broadcast...
  EXPECT_EQ(encode_write(0xFF, 30, one).error(), EncodeError::kBadId);  // ...0xFF is nothing
  std::vector<std::uint8_t> max(252, 0);  // LEN = 252 + 3 = 255: the largest
  EXPECT_TRUE(encode_write(1, 0, max));
  EXPECT_EQ(encode_write(1, 0, max)->size, 259U);
  max.push_back(0);
  EXPECT_EQ(encode_write(1, 0, max).error(), EncodeError::kTooLong);
}

TEST(Encode, RegWrite) {
  const std::array<std::uint8_t, 2> goal500{0xF4, 0x01};
  EXPECT_EQ(bytes_of(encode_reg_write(1, 30, goal500)),
            (Bytes{0xFF, 0xFF, 0x01, 0x05, 0x04, 0x1E, 0xF4, 0x01, 0xE2}));
}

TEST(Encode, ActionDefaultsToBroadcast) {
  EXPECT_EQ(bytes_of(encode_action()), (Bytes{0xFF, 0xFF, 0xFE, 0x02, 0x05, 0xFA}));
  EXPECT_EQ(bytes_of(encode_action(3)), (Bytes{0xFF, 0xFF, 0x03, 0x02, 0x05, 0xF5}));
}

TEST(Encode, Reset) {
  EXPECT_EQ(bytes_of(encode_reset(0)), (Bytes{0xFF, 0xFF, 0x00, 0x02, 0x06, 0xF7}));
  EXPECT_EQ(encode_reset(0xFF).error(), EncodeError::kBadId);
}

TEST(Encode, SyncWriteGoalAndSpeedToTwoServos) {
  const std::array<std::uint8_t, 4> a{0x10, 0x00, 0x50, 0x01};
  const std::array<std::uint8_t, 4> b{0x20, 0x02, 0x60, 0x03};
  const std::array<SyncEntry, 2> entries{{{0, a}, {1, b}}};
  EXPECT_EQ(bytes_of(encode_sync_write(30, 4, entries)),
            (Bytes{0xFF, 0xFF, 0xFE, 0x0E, 0x83, 0x1E, 0x04, 0x00, 0x10, 0x00, 0x50, 0x01, 0x01,
                   0x20, 0x02, 0x60, 0x03, 0x67}));
}

TEST(Encode, SyncWriteOfEightServosIs48Bytes) {
  std::array<std::array<std::uint8_t, 4>, 8> data{};
  std::array<SyncEntry, 8> entries{};
  for (std::uint8_t i = 0; i < 8; ++i) entries[i] = {static_cast<std::uint8_t>(i + 1), data[i]};
  const auto p = encode_sync_write(30, 4, entries);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->size, 48U);  // reference "Wire budget": LEN 44 -> 48 bytes
  EXPECT_EQ(p->bytes[3], 44);
}

TEST(Encode, SyncWriteRefusals) {
  const std::array<std::uint8_t, 4> four{};
  const std::array<std::uint8_t, 3> three{};
  EXPECT_EQ(encode_sync_write(30, 4, {}).error(), EncodeError::kBadLength);
  const std::array<SyncEntry, 1> short_entry{{{1, three}}};
  EXPECT_EQ(encode_sync_write(30, 4, short_entry).error(), EncodeError::kBadLength);
  const std::array<SyncEntry, 1> broadcast_entry{{{kBroadcastId, four}}};
  EXPECT_EQ(encode_sync_write(30, 4, broadcast_entry).error(), EncodeError::kBadId);
  EXPECT_EQ(encode_sync_write(30, 0, broadcast_entry).error(), EncodeError::kBadLength);
  // 51 entries x 5 bytes + 2 = 257 parameters > 253.
  std::vector<SyncEntry> many(51, SyncEntry{1, four});
  EXPECT_EQ(encode_sync_write(30, 4, many).error(), EncodeError::kTooLong);
}

TEST(ReplySize, ReadRepliesCarryTheDataOthersAreEmpty) {
  EXPECT_EQ(reply_size(Instruction::kPing), 6U);
  EXPECT_EQ(reply_size(Instruction::kRead, 6), 12U);
  EXPECT_EQ(reply_size(Instruction::kWrite), 6U);
}

}  // namespace
}  // namespace snake3::dxl
