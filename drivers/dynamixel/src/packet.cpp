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

EncodeStatus simple(Packet& p, std::uint8_t id, Instruction inst) {
  if (!valid_target(id)) return fail(EncodeError::kBadId);
  Writer w(p, id, inst, 0);
  w.finish();
  return {};
}

EncodeStatus write_like(Packet& p, std::uint8_t id, Instruction inst, std::uint8_t address,
                        std::span<const std::uint8_t> data) {
  if (!valid_target(id)) return fail(EncodeError::kBadId);
  if (data.empty()) return fail(EncodeError::kBadLength);
  if (data.size() + 1 > kMaxParams) return fail(EncodeError::kTooLong);
  Writer w(p, id, inst, data.size() + 1);
  w.put(address);
  w.put(data);
  w.finish();
  return {};
}

// The packet-returning form of an encoder.
// The packet is encoded where the result holds it, and that one result is returned (named
// return value: no 259-byte copy on the way out).
template <class F>
Encoded returned(F&& encode) {
  Encoded r{Packet{}};
  if (auto s = encode(*r); !s) r = fail(s.error());
  return r;
}

}  // namespace

EncodeStatus encode_ping(Packet& out, std::uint8_t id) {
  return simple(out, id, Instruction::kPing);
}

EncodeStatus encode_write(Packet& out, std::uint8_t id, std::uint8_t address,
                          std::span<const std::uint8_t> data) {
  return write_like(out, id, Instruction::kWrite, address, data);
}

EncodeStatus encode_reg_write(Packet& out, std::uint8_t id, std::uint8_t address,
                              std::span<const std::uint8_t> data) {
  return write_like(out, id, Instruction::kRegWrite, address, data);
}

EncodeStatus encode_action(Packet& out, std::uint8_t id) {
  return simple(out, id, Instruction::kAction);
}

EncodeStatus encode_reset(Packet& out, std::uint8_t id) {
  return simple(out, id, Instruction::kReset);
}

EncodeStatus encode_sync_write(Packet& out, std::uint8_t address, std::uint8_t data_len,
                               std::span<const SyncEntry> entries) {
  if (data_len == 0 || entries.empty()) return fail(EncodeError::kBadLength);
  const std::size_t nparams = 2 + entries.size() * (std::size_t{data_len} + 1);
  if (nparams > kMaxParams) return fail(EncodeError::kTooLong);
  for (const auto& e : entries) {
    if (e.id > kMaxId) return fail(EncodeError::kBadId);
    if (e.data.size() != data_len) return fail(EncodeError::kBadLength);
  }
  Writer w(out, kBroadcastId, Instruction::kSyncWrite, nparams);
  w.put(address);
  w.put(data_len);
  for (const auto& e : entries) {
    w.put(e.id);
    w.put(e.data);
  }
  w.finish();
  return {};
}

Encoded encode_ping(std::uint8_t id) {
  return returned([&](Packet& p) { return encode_ping(p, id); });
}

Encoded encode_read(std::uint8_t id, std::uint8_t address, std::uint8_t count) {
  return returned([&](Packet& p) { return encode_read(p, id, address, count); });
}

Encoded encode_write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) {
  return returned([&](Packet& p) { return encode_write(p, id, address, data); });
}

Encoded encode_reg_write(std::uint8_t id, std::uint8_t address,
                         std::span<const std::uint8_t> data) {
  return returned([&](Packet& p) { return encode_reg_write(p, id, address, data); });
}

Encoded encode_action(std::uint8_t id) {
  return returned([&](Packet& p) { return encode_action(p, id); });
}

Encoded encode_reset(std::uint8_t id) {
  return returned([&](Packet& p) { return encode_reset(p, id); });
}

Encoded encode_sync_write(std::uint8_t address, std::uint8_t data_len,
                          std::span<const SyncEntry> entries) {
  return returned([&](Packet& p) { return encode_sync_write(p, address, data_len, entries); });
}

}  // namespace snake3::dxl
