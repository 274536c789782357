#pragma once
// A streaming parser for Protocol 1.0 status packets: feed it bytes in any chunking, it calls
// you back with every well-formed packet. No I/O, no heap, bounded work per byte.
//
// Resynchronisation: a candidate packet starts at FF FF. It is rejected on an impossible ID
// (0xFE broadcast or 0xFF: a run of FF such as FF FF FF just moves the header along), an
// impossible LEN (< 2, or more parameters than the AX-12 table holds) or a wrong checksum.
// A rejected candidate's bytes after its first FF are scanned again, so a real packet that
// began inside a corrupted or truncated one (a lost byte, line noise before a reply) is still
// found. Every byte is examined at most once per rejection, and each rejection shortens the
// rescan by a byte, so the work per byte is bounded by the packet size.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/error_bits.hpp"
#include "snake3/dxl/packet.hpp"

namespace snake3::dxl {

// A status packet can carry at most the whole control table (a READ of 50 bytes).
inline constexpr std::size_t kMaxStatusParams = kAx12TableSize;

// A packet as delivered to the callback. Its parameters are not copied: `param_data` points
// into the bytes fed (or into the parser's own buffer for a packet fed across chunks), valid
// only during the callback.
struct StatusPacket {
  std::uint8_t id = 0;
  ErrorBits error{};
  std::uint8_t param_count = 0;
  const std::uint8_t* param_data = nullptr;

  [[nodiscard]] std::span<const std::uint8_t> params() const { return {param_data, param_count}; }
  // Wire size of this packet.
  [[nodiscard]] std::size_t wire_size() const { return kPacketOverhead + param_count; }
};

struct ParserStats {
  std::uint64_t packets = 0;          // well-formed packets delivered
  std::uint64_t checksum_errors = 0;  // candidates with a wrong checksum
  std::uint64_t bad_headers = 0;      // candidates with an impossible ID or LEN
  std::uint64_t garbage_bytes = 0;    // bytes skipped while looking for FF FF
};

class StatusParser {
 public:
  // Feeds `bytes`; calls on_packet(const StatusPacket&) for every packet completed, in order.
  // The reference passed is valid only during the call.
  template <class OnPacket>
  void feed(std::span<const std::uint8_t> bytes, OnPacket&& on_packet) {
    const std::uint8_t* p = bytes.data();
    const std::uint8_t* const end = p + bytes.size();
    while (p != end) {
      // Fast path, between candidates: a whole, valid packet in the chunk is taken in one step
      // with the same checks as the byte path (header, ID, LEN, checksum). Anything else (a
      // partial packet, garbage, a bad checksum) goes through the byte path, which alone
      // decides rejections and resynchronisation.
      if (len_ == 0) {
        const std::size_t total = whole_packet_at(p, static_cast<std::size_t>(end - p));
        if (total != 0) {
          take(p);
          p += total;
          on_packet(static_cast<const StatusPacket&>(packet_));
          continue;
        }
      }
      push(*p++, on_packet);
    }
  }

  // True while part of a candidate packet has been seen (a timeout now means "truncated").
  [[nodiscard]] bool in_packet() const { return len_ != 0; }
  // Drops any partial packet (the statistics are kept).
  void reset() { len_ = 0; }

  [[nodiscard]] const ParserStats& stats() const { return stats_; }

 private:
  enum class Step : std::uint8_t { kMore, kPacket, kReject };

  template <class OnPacket>
  void push(std::uint8_t byte, OnPacket& on_packet) {
    // Bytes still to examine, next one on top. A rejection pushes the candidate's tail back.
    std::array<std::uint8_t, kMaxPacketSize> pending;  // NOLINT: filled before read
    std::size_t top = 0;
    pending[top++] = byte;
    while (top != 0) {
      const std::uint8_t b = pending[--top];
      switch (step(b)) {
        case Step::kMore:
          break;
        case Step::kPacket:
          on_packet(static_cast<const StatusPacket&>(packet_));
          break;
        case Step::kReject:
          // Re-examine candidate bytes 1..len-1 (byte 0 was an FF that led nowhere).
          for (std::size_t i = len_; i > 1; --i) pending[top++] = buf_[i - 1];
          len_ = 0;
          break;
      }
    }
  }

  Step step(std::uint8_t b);
  // The wire size of a valid status packet that starts at p and lies whole in p[0..n), else 0.
  [[nodiscard]] static std::size_t whole_packet_at(const std::uint8_t* p, std::size_t n) {
    if (n < kPacketOverhead || p[0] != kHeaderByte || p[1] != kHeaderByte || p[2] > kMaxId ||
        p[3] < 2 || p[3] > kMaxStatusParams + 2) {
      return 0;
    }
    const std::size_t total = std::size_t{p[3]} + 4;
    if (n < total) return 0;
    return checksum(std::span<const std::uint8_t>(p + 2, total - 3)) == p[total - 1] ? total : 0;
  }
  // Delivers the packet at p (checked by whole_packet_at) into packet_.
  void take(const std::uint8_t* p) {
    packet_.id = p[2];
    packet_.error = ErrorBits{p[4]};
    packet_.param_count = static_cast<std::uint8_t>(p[3] - 2);
    packet_.param_data = p + 5;
    ++stats_.packets;
  }

  // The candidate packet so far: buf_[0..len_). Enough for the largest accepted packet.
  std::array<std::uint8_t, kPacketOverhead + kMaxStatusParams> buf_{};
  std::size_t len_ = 0;
  StatusPacket packet_{};
  ParserStats stats_{};
};

}  // namespace snake3::dxl
