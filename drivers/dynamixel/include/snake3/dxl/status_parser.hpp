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
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>

#if defined(__SSE2__) && defined(__x86_64__)
#include <emmintrin.h>
#endif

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
    std::size_t n = bytes.size();
    while (n != 0) {
      const std::size_t len = len_;
      if (len >= 4) {
        // The rest of a candidate whose header came earlier (a UART hands a reply over a few
        // bytes at a time): as many bytes at a time as the chunk holds, summed in one pass as
        // they are copied, never one state transition a byte.
        const std::size_t used = extend(p, n, len);
        p += used;
        n -= used;
        if (len_ == 0) {
          on_packet(static_cast<const StatusPacket&>(packet_));
          continue;
        }
        if (n == 0) return;
        // A wrong checksum: its byte goes through the byte path, which rejects the candidate.
      } else if (len == 0 && n >= 4 && header_at(p)) {
        // Between candidates: a whole, valid packet in the chunk is taken in one step with the
        // same checks as the byte path (header, ID, LEN, checksum); the start of one the chunk
        // does not hold whole is kept for the next chunk.
        const std::size_t total = std::size_t{p[3]} + 4;
        if (n < total) {
          acc_ = copy_adding(buf_.data(), p, n) - 2U * kHeaderByte;  // the sum from the ID
          total_ = total;
          len_ = n;
          return;
        }
        if (checksum(std::span<const std::uint8_t>(p + 2, total - 3)) == p[total - 1]) {
          take(p);
          p += total;
          n -= total;
          on_packet(static_cast<const StatusPacket&>(packet_));
          continue;
        }
      }
      // Anything else (garbage, a header cut inside its first four bytes, a bad checksum)
      // goes through the byte path, which alone decides rejections and resynchronisation.
      push(*p++, on_packet);
      --n;
    }
  }

  // True while part of a candidate packet has been seen (a timeout now means "truncated").
  [[nodiscard]] bool in_packet() const { return len_ != 0; }
  // Drops any partial packet (the statistics are kept).
  void reset() { len_ = 0; }

  [[nodiscard]] const ParserStats& stats() const { return stats_; }

 private:
  enum class Step : std::uint8_t { kMore, kPacket, kReject };

  // Out of line: the byte path is the rare one, and inlined its registers would crowd the
  // fast paths' (and the caller's loop).
  template <class OnPacket>
  [[gnu::noinline]] void push(std::uint8_t byte, OnPacket& on_packet) {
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
  // Adds what it can of p[0..n) (n >= 1) to a candidate whose header came earlier
  // (len == len_ >= 4), in one step, with the byte path's checks. Returns the bytes used. A
  // packet completed is left in packet_ with len_ == 0 for the caller to deliver; a candidate
  // whose checksum is wrong is completed up to its last byte (fewer bytes used than its rest),
  // which the caller hands to the byte path to reject the whole candidate at once, exactly as
  // if every byte had taken it.
  [[gnu::always_inline]] std::size_t extend(const std::uint8_t* p, std::size_t n, std::size_t len) {
    // The members are read before any byte is stored (a byte store may alias any of them).
    const std::size_t total = total_;
    const std::size_t need = total - len;  // >= 1: the checksum byte is still to come
    Acc acc = acc_;
    std::uint8_t* const buf = buf_.data();
    if (n < need) {
      acc_ = acc + copy_adding(buf + len, p, n);
      len_ = len + n;
      return n;
    }
    if (need != 1) acc += copy_adding(buf + len, p, need - 1);
    // The checksum byte is never needed in buf_: take() does not read it.
    if (static_cast<std::uint8_t>(~fold(acc)) != p[need - 1]) {
      acc_ = acc;
      len_ = total - 1;
      return need - 1;
    }
    take(buf);
    len_ = 0;
    return need;
  }

  // A machine word: eight bytes where registers hold them, four elsewhere (the board).
  using Word = std::conditional_t<sizeof(void*) >= 8, std::uint64_t, std::uint32_t>;
  static constexpr std::size_t kWord = sizeof(Word);

  // A running sum of a candidate's bytes; fold() gives it modulo 256, what the checksum keeps.
  // On x86-64 the plain sum (SSE2 adds a word's eight bytes in one instruction). Elsewhere,
  // little-endian: 16-bit lanes, a word's bytes added in pairs (bytes 2k and 2k + 1 in lane
  // k), folded by one multiply at the end; no lane can overflow, a packet's at most 56 bytes
  // summing to less than 2^16. Big-endian: the plain sum, a byte at a time.
#if defined(__SSE2__) && defined(__x86_64__)
  using Acc = unsigned;
  [[gnu::always_inline]] static Acc word_sum(Word w) {
    const __m128i v = _mm_cvtsi64_si128(static_cast<long long>(w));
    return static_cast<Acc>(_mm_cvtsi128_si32(_mm_sad_epu8(v, _mm_setzero_si128())));
  }
  [[gnu::always_inline]] static std::uint8_t fold(Acc acc) {
    return static_cast<std::uint8_t>(acc);
  }
#else
  using Acc = Word;
  [[gnu::always_inline]] static Acc word_sum(Word w) {
    constexpr Word kEven = static_cast<Word>(0x00FF00FF00FF00FFULL);
    return (w & kEven) + ((w >> 8U) & kEven);
  }
  [[gnu::always_inline]] static std::uint8_t fold(Acc acc) {
    if constexpr (std::endian::native == std::endian::little) {
      // The lanes added into the top one (no lane of the product carries).
      constexpr Word kLaneOnes = static_cast<Word>(0x0001000100010001ULL);
      return static_cast<std::uint8_t>((acc * kLaneOnes) >> (8U * (kWord - 2)));
    } else {
      return static_cast<std::uint8_t>(acc);
    }
  }
#endif

  // Copies n >= 1 bytes to dst and returns their sum (an Acc): a piece of a reply up to a word
  // (a UART's usual delivery) in two loads, a store and an addition or two, the last part-word
  // loaded without reading past src + n and stored as a whole word (dst has a word of room
  // past any packet: buf_'s slack). Longer pieces a word at a time, out of line.
  [[gnu::always_inline]] static Acc copy_adding(std::uint8_t* dst, const std::uint8_t* src,
                                                std::size_t n) {
    if (std::endian::native != std::endian::little || n > kWord) {
      return copy_adding_long(dst, src, n);
    }
    if (n < 4) {  // a UART's byte or few at a time
      Acc sum = src[0];
      dst[0] = src[0];
      for (std::size_t i = 1; i < n; ++i) {
        dst[i] = src[i];
        sum += src[i];
      }
      return sum;
    }
    const Word w = load_part(src, n);
    std::memcpy(dst, &w, kWord);
    return word_sum(w);
  }
  static Acc copy_adding_long(std::uint8_t* dst, const std::uint8_t* src, std::size_t n);
  // The r bytes at src (0 < r <= kWord) as the low bytes of a word, the rest zero, in at most
  // three loads that stay inside src[0..r): two half-words (overlapping unless r == kWord),
  // or three bytes.
  [[gnu::always_inline]] static Word load_part(const std::uint8_t* src, std::size_t r) {
    using Half = std::conditional_t<kWord == 8, std::uint32_t, std::uint16_t>;
    constexpr std::size_t kHalf = sizeof(Half);
    if (r >= kHalf) {
      Half lo = 0;
      Half hi = 0;
      std::memcpy(&lo, src, kHalf);
      std::memcpy(&hi, src + r - kHalf, kHalf);
      // The overlap holds the same bytes in both halves: OR keeps them.
      return Word{lo} | (Word{hi} << (8U * (r - kHalf)));
    }
    // r < kHalf: 1..3 bytes on a 64-bit host, 1 byte on the board.
    return Word{src[0]} | (Word{src[r / 2]} << (8U * (r / 2))) |
           (Word{src[r - 1]} << (8U * (r - 1)));
  }
  // p[0..4) is the start of a possible status packet: FF FF, an ID a servo can have, a LEN
  // within the control table.
  [[nodiscard]] static bool header_at(const std::uint8_t* p) {
    return p[0] == kHeaderByte && p[1] == kHeaderByte && p[2] <= kMaxId && p[3] >= 2 &&
           p[3] <= kMaxStatusParams + 2;
  }
  // Delivers the packet at p (its header and checksum checked) into packet_.
  void take(const std::uint8_t* p) {
    packet_.id = p[2];
    packet_.error = ErrorBits{p[4]};
    packet_.param_count = static_cast<std::uint8_t>(p[3] - 2);
    packet_.param_data = p + 5;
    ++stats_.packets;
  }

  // The candidate packet so far: buf_[0..len_). Enough for the largest accepted packet, and a
  // word of slack for copy_adding's last store.
  std::array<std::uint8_t, kPacketOverhead + kMaxStatusParams + sizeof(Word)> buf_{};
  std::size_t len_ = 0;
  // With a header seen (len_ >= 4): the candidate's size, and the sum of buf_[2..len_) (see
  // Acc).
  std::size_t total_ = 0;
  Acc acc_ = 0;
  StatusPacket packet_{};
  ParserStats stats_{};
};

}  // namespace snake3::dxl
