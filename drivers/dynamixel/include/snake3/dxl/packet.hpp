#pragma once
// Protocol 1.0 instruction packets, encoded into fixed buffers: no heap per packet
//. Framing only, no I/O. Source: docs/protocol.md.
//
//   FF FF ID LEN INST P1..PN CK,   LEN = N + 2,   CK = ~(ID + LEN + INST + sum P) & 0xFF
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>

#include "snake3/core/result.hpp"

namespace snake3::dxl {

enum class Instruction : std::uint8_t {
  kPing = 0x01,
  kRead = 0x02,
  kWrite = 0x03,
  kRegWrite = 0x04,
  kAction = 0x05,
  kReset = 0x06,
  kSyncWrite = 0x83,
};

inline constexpr std::uint8_t kBroadcastId = 0xFE;
inline constexpr std::uint8_t kMaxId = 253;
inline constexpr std::uint8_t kHeaderByte = 0xFF;
// LEN is one byte, so a packet is at most 4 + 255 bytes.
inline constexpr std::size_t kMaxPacketSize = 4 + 255;
// Bytes of a packet other than its parameters: FF FF ID LEN INST/ERR ... CK.
inline constexpr std::size_t kPacketOverhead = 6;

// A finished packet: the bytes to put on the wire.
struct Packet {
  std::array<std::uint8_t, kMaxPacketSize> bytes{};
  std::size_t size = 0;

  [[nodiscard]] std::span<const std::uint8_t> span() const { return {bytes.data(), size}; }
  [[nodiscard]] std::uint8_t id() const { return bytes[2]; }
  [[nodiscard]] Instruction instruction() const { return static_cast<Instruction>(bytes[4]); }
};

enum class EncodeError : std::uint8_t {
  kBadId,      // not 0..253 (or broadcast where a reply is needed, or in a SYNC_WRITE entry)
  kBadLength,  // no data, a READ count of 0, a SYNC_WRITE entry of the wrong size
  kTooLong,    // LEN would exceed 255
};
[[nodiscard]] std::string_view to_string(EncodeError e);

using Encoded = Result<Packet, EncodeError>;

// ~(sum of `body`) & 0xFF, body = ID .. last parameter.
[[nodiscard]] constexpr std::uint8_t checksum(std::span<const std::uint8_t> body) {
  // Four bytes a step (a status packet's body is 3..53 bytes: the vectorised form of the plain
  // loop spends more on its set-up than on the sum).
  unsigned sum = 0;
  const std::size_t n = body.size();
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    sum += unsigned{body[i]} + body[i + 1] + body[i + 2] + body[i + 3];
  }
  for (; i < n; ++i) sum += body[i];
  return static_cast<std::uint8_t>(~sum & 0xFFU);
}

// Each encoder has two forms: one that returns the packet, and one that writes it into `out`
// (the bus master's, so a transaction copies no 259-byte packet; `out` is unspecified after
// an error).
using EncodeStatus = Result<void, EncodeError>;

[[nodiscard]] Encoded encode_ping(std::uint8_t id);
// READ of `count` bytes from `address`. Broadcast is refused: nobody would reply.
[[nodiscard]] Encoded encode_read(std::uint8_t id, std::uint8_t address, std::uint8_t count);
[[nodiscard]] Encoded encode_write(std::uint8_t id, std::uint8_t address,
                                   std::span<const std::uint8_t> data);
[[nodiscard]] Encoded encode_reg_write(std::uint8_t id, std::uint8_t address,
                                       std::span<const std::uint8_t> data);
[[nodiscard]] Encoded encode_action(std::uint8_t id = kBroadcastId);
[[nodiscard]] Encoded encode_reset(std::uint8_t id);

// One servo's share of a SYNC_WRITE: its ID and exactly `data_len` bytes.
struct SyncEntry {
  std::uint8_t id;
  std::span<const std::uint8_t> data;
};
// SYNC_WRITE (always to broadcast, no reply): start address, L, then N x [ID, L bytes].
[[nodiscard]] Encoded encode_sync_write(std::uint8_t address, std::uint8_t data_len,
                                        std::span<const SyncEntry> entries);

[[nodiscard]] EncodeStatus encode_ping(Packet& out, std::uint8_t id);
// Every loop transaction is one of these: inline, its 8 bytes written directly.
[[nodiscard]] inline EncodeStatus encode_read(Packet& out, std::uint8_t id, std::uint8_t address,
                                              std::uint8_t count) {
  if (id > kMaxId) return fail(EncodeError::kBadId);  // broadcast: nobody would reply
  if (count == 0) return fail(EncodeError::kBadLength);
  constexpr unsigned kLen = 4;  // 2 parameters + 2
  constexpr auto kInst = static_cast<unsigned>(Instruction::kRead);
  // Made in a register and stored at once: a port that reads the packet with wide loads then
  // finds it in one store (eight byte stores cannot be forwarded to one 8-byte load).
  const std::array<std::uint8_t, 8> b{
      kHeaderByte, kHeaderByte,
      id,          kLen,
      kInst,       address,
      count,       static_cast<std::uint8_t>(~(id + kLen + kInst + address + count) & 0xFFU)};
  std::memcpy(out.bytes.data(), b.data(), b.size());
  out.size = 8;
  return {};
}
[[nodiscard]] EncodeStatus encode_write(Packet& out, std::uint8_t id, std::uint8_t address,
                                        std::span<const std::uint8_t> data);
[[nodiscard]] EncodeStatus encode_reg_write(Packet& out, std::uint8_t id, std::uint8_t address,
                                            std::span<const std::uint8_t> data);
[[nodiscard]] EncodeStatus encode_action(Packet& out, std::uint8_t id);
[[nodiscard]] EncodeStatus encode_reset(Packet& out, std::uint8_t id);
[[nodiscard]] EncodeStatus encode_sync_write(Packet& out, std::uint8_t address,
                                             std::uint8_t data_len,
                                             std::span<const SyncEntry> entries);

// Wire size of the status packet a servo sends in reply to `instruction` (READ: of `count`
// bytes). Every other instruction gets an empty status (6 bytes).
[[nodiscard]] constexpr std::size_t reply_size(Instruction instruction, std::uint8_t count = 0) {
  return kPacketOverhead + (instruction == Instruction::kRead ? count : 0U);
}

}  // namespace snake3::dxl
