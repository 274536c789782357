#include "snake3/sim/packet.hpp"

#include <cstdio>

#include "snake3/sim/control_table.hpp"

namespace snake3::sim {

std::optional<Instruction> InstructionDecoder::feed(std::uint8_t byte, hal::Nanos t) {
  if (state_ != State::kHeader1 && t - last_ > kInterByteTimeout) {
    // The servo gave up on the packet; this byte starts a fresh search.
    ++dropped_;
    state_ = State::kHeader1;
  }
  last_ = t;
  switch (state_) {
    case State::kHeader1:
      if (byte == 0xFF) state_ = State::kHeader2;
      return std::nullopt;
    case State::kHeader2:
      state_ = byte == 0xFF ? State::kId : State::kHeader1;
      return std::nullopt;
    case State::kId:
      if (byte == 0xFF) return std::nullopt;  // FF FF FF...: still the header
      pkt_.id = byte;
      sum_ = byte;
      state_ = State::kLen;
      return std::nullopt;
    case State::kLen:
      if (byte < 2) {
        ++dropped_;
        state_ = byte == 0xFF ? State::kHeader2 : State::kHeader1;
        return std::nullopt;
      }
      len_ = byte;
      sum_ += byte;
      state_ = State::kInst;
      return std::nullopt;
    case State::kInst:
      pkt_.instruction = byte;
      pkt_.param_count = 0;
      sum_ += byte;
      state_ = len_ == 2 ? State::kChecksum : State::kParams;
      return std::nullopt;
    case State::kParams:
      pkt_.params[pkt_.param_count++] = byte;
      sum_ += byte;
      if (pkt_.param_count + 2U == len_) state_ = State::kChecksum;
      return std::nullopt;
    case State::kChecksum: {
      state_ = State::kHeader1;
      pkt_.checksum_ok = static_cast<std::uint8_t>(~sum_ & 0xFFU) == byte;
      pkt_.checksum_byte = byte;
      return pkt_;
    }
  }
  return std::nullopt;
}

std::size_t Instruction::serialize(std::span<std::uint8_t> out) const {
  if (out.size() < param_count + 6) return 0;
  out[0] = 0xFF;
  out[1] = 0xFF;
  out[2] = id;
  out[3] = static_cast<std::uint8_t>(param_count + 2U);
  out[4] = instruction;
  for (std::size_t i = 0; i < param_count; ++i) out[5 + i] = params[i];
  out[5 + param_count] = checksum_byte;
  return param_count + 6;
}

std::uint8_t checksum(std::span<const std::uint8_t> id_to_last_param) {
  unsigned s = 0;
  for (auto b : id_to_last_param) s += b;
  return static_cast<std::uint8_t>(~s & 0xFFU);
}

StatusBytes encode_status(std::uint8_t id, std::uint8_t error,
                          std::span<const std::uint8_t> params) {
  StatusBytes out;
  const std::size_t n = params.size() > kMaxParams ? kMaxParams : params.size();
  out.bytes[0] = 0xFF;
  out.bytes[1] = 0xFF;
  out.bytes[2] = id;
  out.bytes[3] = static_cast<std::uint8_t>(n + 2U);
  out.bytes[4] = error;
  for (std::size_t i = 0; i < n; ++i) out.bytes[5 + i] = params[i];
  out.bytes[5 + n] = checksum(std::span<const std::uint8_t>(out.bytes.data() + 2, n + 3));
  out.size = n + 6;
  return out;
}

std::string hex_bytes(std::span<const std::uint8_t> bytes) {
  std::string s;
  s.reserve(bytes.size() * 3);
  char buf[4];
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::snprintf(buf, sizeof buf, i == 0 ? "%02X" : " %02X", bytes[i]);
    s += buf;
  }
  return s;
}

std::string describe_error_bits(std::uint8_t error) {
  static constexpr const char* kNames[7] = {"input_voltage", "angle_limit", "overheating", "range",
                                            "checksum",      "overload",    "instruction"};
  std::string s;
  const unsigned bits = error;
  for (unsigned bit = 0; bit < 7; ++bit) {
    if (((bits >> bit) & 1U) != 0U) {
      if (!s.empty()) s += ',';
      s += kNames[bit];
    }
  }
  if ((bits & err::kUndefined) != 0U) s += s.empty() ? "bit7" : ",bit7";
  return s;
}

namespace {
std::string inst_name(std::uint8_t i) {
  switch (i) {
    case inst::kPing:
      return "PING";
    case inst::kRead:
      return "READ";
    case inst::kWrite:
      return "WRITE";
    case inst::kRegWrite:
      return "REG_WRITE";
    case inst::kAction:
      return "ACTION";
    case inst::kReset:
      return "RESET";
    case inst::kSyncWrite:
      return "SYNC_WRITE";
    default: {
      char b[16];
      std::snprintf(b, sizeof b, "INST_0x%02X", i);
      return b;
    }
  }
}
}  // namespace

std::string describe_packet(std::span<const std::uint8_t> bytes, bool is_status) {
  if (bytes.size() < 6 || bytes[0] != 0xFF || bytes[1] != 0xFF) return "(not a packet)";
  const std::size_t n = bytes[3] >= 2 ? bytes[3] - 2U : 0U;
  if (bytes.size() < n + 6) return "(truncated)";
  const bool ck_ok = checksum(bytes.subspan(2, n + 3)) == bytes[n + 5];
  const auto p = bytes.subspan(5, n);
  char b[96];
  std::string s;
  if (is_status) {
    std::snprintf(b, sizeof b, "STATUS id=%u err=0x%02X", bytes[2], bytes[4]);
    s = b;
    if (bytes[4] != 0) s += "[" + describe_error_bits(bytes[4]) + "]";
    if (n > 0) s += " data=" + hex_bytes(p);
  } else {
    s = inst_name(bytes[4]);
    std::snprintf(b, sizeof b, " id=%u", bytes[2]);
    s += b;
    if ((bytes[4] == inst::kRead) && n >= 2) {
      std::snprintf(b, sizeof b, " addr=%u n=%u", p[0], p[1]);
      s += b;
    } else if ((bytes[4] == inst::kWrite || bytes[4] == inst::kRegWrite) && n >= 1) {
      std::snprintf(b, sizeof b, " addr=%u data=", p[0]);
      s += b + hex_bytes(p.subspan(1));
    } else if (bytes[4] == inst::kSyncWrite && n >= 2) {
      const unsigned l = p[1];
      std::snprintf(b, sizeof b, " addr=%u len=%u servos=%zu", p[0], l,
                    l + 1U > 0U ? (n - 2U) / (l + 1U) : 0U);
      s += b;
    } else if (n > 0) {
      s += " params=" + hex_bytes(p);
    }
  }
  if (!ck_ok) s += " BAD_CHECKSUM";
  return s;
}

}  // namespace snake3::sim
