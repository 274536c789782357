#include "snake3/dxl/packet.hpp"

namespace snake3::dxl {

std::string_view to_string(EncodeError e) {
  switch (e) {
    case EncodeError::kBadId:
      return "bad servo ID";
    case EncodeError::kBadLength:
      return "bad data length";
    case EncodeError::kTooLong:
      return "packet too long";
  }
  return "unknown encode error";
}

namespace {

bool valid_target(std::uint8_t id) {
  return id <= kMaxId || id == kBroadcastId;
}

// Writes FF FF ID LEN INST, then `nparams` parameters are appended by the caller, then
// finish() adds the checksum. LEN = nparams + 2.
class Writer {
 public:
  Writer(Packet& p, std::uint8_t id, Instruction inst, std::size_t nparams) : p_(p) {
    p_.bytes[0] = kHeaderByte;
    p_.bytes[1] = kHeaderByte;
    p_.bytes[2] = id;
    p_.bytes[3] = static_cast<std::uint8_t>(nparams + 2);
    p_.bytes[4] = static_cast<std::uint8_t>(inst);
    p_.size = 5;
  }
  void put(std::uint8_t b) { p_.bytes[p_.size++] = b; }
  void put(std::span<const std::uint8_t> bs) {
    for (auto b : bs) put(b);
  }
  void finish() {
    p_.bytes[p_.size] = checksum(std::span<const std::uint8_t>(p_.bytes).subspan(2, p_.size - 2));
    ++p_.size;
  }

 private:
  Packet& p_;
};

constexpr std::size_t kMaxParams = 255 - 2;

Encoded simple(std::uint8_t id, Instruction inst) {
  if (!valid_target(id)) return fail(EncodeError::kBadId);
  Packet p;
  Writer w(p, id, inst, 0);
  w.finish();
  return p;
}

Encoded write_like(std::uint8_t id, Instruction inst, std::uint8_t address,
                   std::span<const std::uint8_t> data) {
  if (!valid_target(id)) return fail(EncodeError::kBadId);
  if (data.empty()) return fail(EncodeError::kBadLength);
  if (data.size() + 1 > kMaxParams) return fail(EncodeError::kTooLong);
  Packet p;
  Writer w(p, id, inst, data.size() + 1);
  w.put(address);
  w.put(data);
  w.finish();
  return p;
}

}  // namespace

Encoded encode_ping(std::uint8_t id) {
  return simple(id, Instruction::kPing);
}

Encoded encode_read(std::uint8_t id, std::uint8_t address, std::uint8_t count) {
  if (id > kMaxId) return fail(EncodeError::kBadId);  // broadcast: nobody would reply
  if (count == 0) return fail(EncodeError::kBadLength);
  Packet p;
  Writer w(p, id, Instruction::kRead, 2);
  w.put(address);
  w.put(count);
  w.finish();
  return p;
}

Encoded encode_write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) {
  return write_like(id, Instruction::kWrite, address, data);
}

Encoded encode_reg_write(std::uint8_t id, std::uint8_t address,
                         std::span<const std::uint8_t> data) {
  return write_like(id, Instruction::kRegWrite, address, data);
}

Encoded encode_action(std::uint8_t id) {
  return simple(id, Instruction::kAction);
}

Encoded encode_reset(std::uint8_t id) {
  return simple(id, Instruction::kReset);
}

Encoded encode_sync_write(std::uint8_t address, std::uint8_t data_len,
                          std::span<const SyncEntry> entries) {
  if (data_len == 0 || entries.empty()) return fail(EncodeError::kBadLength);
  const std::size_t nparams = 2 + entries.size() * (std::size_t{data_len} + 1);
  if (nparams > kMaxParams) return fail(EncodeError::kTooLong);
  for (const auto& e : entries) {
    if (e.id > kMaxId) return fail(EncodeError::kBadId);
    if (e.data.size() != data_len) return fail(EncodeError::kBadLength);
  }
  Packet p;
  Writer w(p, kBroadcastId, Instruction::kSyncWrite, nparams);
  w.put(address);
  w.put(data_len);
  for (const auto& e : entries) {
    w.put(e.id);
    w.put(e.data);
  }
  w.finish();
  return p;
}

}  // namespace snake3::dxl
