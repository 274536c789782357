#pragma once
// The servo side of Protocol 1.0 framing, written from the reference (not shared with the
// driver): a streaming decoder of instruction packets as a servo's firmware sees them, and the
// encoder of status packets. No I/O, no heap.
//
//   instruction: FF FF ID LEN INST P1..PN CK     status: FF FF ID LEN ERR P1..PN CK
//   LEN = N + 2, CK = ~(ID + LEN + INST|ERR + sum P) & 0xFF
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "snake3/hal/clock.hpp"

namespace snake3::sim {

inline constexpr std::uint8_t kBroadcast = 0xFE;

namespace inst {
inline constexpr std::uint8_t kPing = 0x01, kRead = 0x02, kWrite = 0x03, kRegWrite = 0x04,
                              kAction = 0x05, kReset = 0x06, kSyncWrite = 0x83;
}  // namespace inst

// LEN is one byte, so at most 253 parameters (LEN 255).
inline constexpr std::size_t kMaxParams = 253;
// A packet is the whole LEN + 4 bytes.
inline constexpr std::size_t kMaxPacketBytes = kMaxParams + 6;

struct Instruction {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  std::array<std::uint8_t, kMaxParams> params{};
  std::size_t param_count = 0;
  bool checksum_ok = true;
  std::uint8_t checksum_byte = 0;  // as received

  [[nodiscard]] std::span<const std::uint8_t> param_span() const {
    return {params.data(), param_count};
  }
  // The packet's bytes as they were on the wire; returns the count written to out.
  std::size_t serialize(std::span<std::uint8_t> out) const;
};

// Feeds bytes one at a time with their arrival time. Mirrors the AX-12 firmware's receiver:
// waits for FF FF; an FF after FF FF is still header (ID 0xFF is impossible); LEN < 2 is
// impossible and restarts the search; a gap of more than 100 ms between two bytes of a packet
// drops what was gathered (reference "Packets"). A complete packet is returned even with a bad
// checksum (checksum_ok = false): the addressed servo answers it with a Checksum error.
class InstructionDecoder {
 public:
  static constexpr hal::Nanos kInterByteTimeout = std::chrono::milliseconds(100);

  [[nodiscard]] std::optional<Instruction> feed(std::uint8_t byte, hal::Nanos t);
  void reset() { state_ = State::kHeader1; }

  // Packets dropped half-way (timeout or impossible LEN), for tests and logs.
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }

 private:
  enum class State { kHeader1, kHeader2, kId, kLen, kInst, kParams, kChecksum };
  State state_ = State::kHeader1;
  hal::Nanos last_{0};
  std::uint8_t len_ = 0;
  unsigned sum_ = 0;
  Instruction pkt_{};
  std::uint64_t dropped_ = 0;
};

// Status packet bytes.
struct StatusBytes {
  std::array<std::uint8_t, kMaxPacketBytes> bytes{};
  std::size_t size = 0;
  [[nodiscard]] std::span<const std::uint8_t> span() const { return {bytes.data(), size}; }
};

[[nodiscard]] StatusBytes encode_status(std::uint8_t id, std::uint8_t error,
                                        std::span<const std::uint8_t> params);

// ~(sum of bytes) & 0xFF over ID, LEN, INST/ERR and parameters.
[[nodiscard]] std::uint8_t checksum(std::span<const std::uint8_t> id_to_last_param);

// One-line human description of a packet's bytes, e.g. "READ id=1 addr=36 n=6" or
// "STATUS id=1 err=0x24[overheating,overload] 2 params". For logs (dxl-sim --log) and test
// messages. `is_status` selects the meaning of the fifth byte.
[[nodiscard]] std::string describe_packet(std::span<const std::uint8_t> bytes, bool is_status);
[[nodiscard]] std::string describe_error_bits(std::uint8_t error);
[[nodiscard]] std::string hex_bytes(std::span<const std::uint8_t> bytes);

}  // namespace snake3::sim
