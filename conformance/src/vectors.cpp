#include "snake3/conformance/vectors.hpp"

#include <algorithm>
#include <array>
#include <cstdio>

#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/dxl/status_parser.hpp"

namespace snake3::conformance {

namespace {

std::string hex(std::span<const std::uint8_t> b) {
  std::string s;
  for (auto x : b) {
    char buf[4];
    std::snprintf(buf, sizeof buf, "%02X ", x);
    s += buf;
  }
  if (!s.empty()) s.pop_back();
  return s;
}

std::string mismatch(std::string_view name, std::string_view what,
                     std::span<const std::uint8_t> want, std::span<const std::uint8_t> got) {
  return std::string(name) + ": " + std::string(what) + " want [" + hex(want) + "] got [" +
         hex(got) + "]";
}

// The dxl request for each vector (by position in the table).
dxl::Encoded encode(std::size_t index) {
  using namespace dxl;
  static const std::array<std::uint8_t, 4> s2a{0x10, 0x00, 0x50, 0x01};
  static const std::array<std::uint8_t, 4> s2b{0x20, 0x02, 0x60, 0x03};
  static const std::array<std::uint8_t, 4> s4c{0x30, 0x00, 0x70, 0x01};
  static const std::array<std::uint8_t, 4> s4d{0x20, 0x02, 0x80, 0x03};
  static const std::array<std::uint8_t, 1> one{0x01};
  static const std::array<std::uint8_t, 2> goal500{0xF4, 0x01};
  static const std::array<std::uint8_t, 2> volts{0x64, 0xAA};
  static const std::array<std::uint8_t, 1> two{0x02};
  static const std::array<std::uint8_t, 1> zero{0x00};
  switch (index) {
    case 0:
      return encode_ping(1);
    case 1:
      return encode_read(1, 43, 1);
    case 2:
      return encode_write(kBroadcastId, 3, one);
    case 3:
      return encode_reg_write(1, 30, goal500);
    case 4:
      return encode_action();
    case 5:
      return encode_reset(0);
    case 6: {
      const std::array<SyncEntry, 2> e{{{0, s2a}, {1, s2b}}};
      return encode_sync_write(30, 4, e);
    }
    case 7: {
      const std::array<SyncEntry, 4> e{{{0, s2a}, {1, s2b}, {2, s4c}, {3, s4d}}};
      return encode_sync_write(30, 4, e);
    }
    case 8:
      return encode_write(1, 12, volts);
    case 10:
      return encode_write(0, 5, two);
    case 11:
      return encode_write(0, 16, zero);
    case 12:
      return encode_write(0, 47, one);
    default:
      return fail(EncodeError::kBadLength);
  }
}

// Sends vector `index`'s request through `bus` the way an application would.
dxl::BusResult issue(dxl::Bus& bus, std::size_t index, std::span<std::uint8_t> read_out) {
  using namespace dxl;
  const auto p = encode(index);
  if (!p) return fail(BusError::kRefused);
  const auto params = p->span().subspan(5, p->size - 6);
  switch (p->instruction()) {
    case Instruction::kPing:
      return bus.ping(p->id());
    case Instruction::kRead:
      return bus.read(p->id(), params[0], read_out.first(params[1]));
    case Instruction::kWrite:
      return bus.write(p->id(), params[0], params.subspan(1));
    case Instruction::kRegWrite:
      return bus.reg_write(p->id(), params[0], params.subspan(1));
    case Instruction::kAction:
      return bus.action(p->id());
    case Instruction::kReset:
      return bus.reset(p->id());
    case Instruction::kSyncWrite: {
      // Re-split the flat parameters into entries.
      const std::uint8_t len = params[1];
      std::array<SyncEntry, 8> entries{};
      std::size_t n = 0;
      for (std::size_t off = 2; off + len < params.size() && n < entries.size(); off += len + 1U) {
        entries[n++] = {params[off], params.subspan(off + 1, len)};
      }
      return bus.sync_write(params[0], len, std::span<const SyncEntry>(entries).first(n));
    }
  }
  return fail(BusError::kRefused);
}

// Records the bytes crossing a port.
class TeePort final : public hal::SerialPort {
 public:
  explicit TeePort(hal::SerialPort& inner) : inner_(inner) {}
  Bytes written;
  Bytes received;

  hal::SerialStatus open_impl(std::string_view path, std::uint32_t baud) override {
    return inner_.open(path, baud);
  }
  void close_impl() override { inner_.close(); }
  [[nodiscard]] bool is_open() const override { return inner_.is_open(); }
  hal::SerialStatus set_baud_impl(std::uint32_t baud) override { return inner_.set_baud(baud); }
  [[nodiscard]] std::uint32_t baud() const override { return inner_.baud(); }
  hal::SerialCount write_impl(std::span<const std::uint8_t> bytes) override {
    auto r = inner_.write(bytes);
    if (r) written.insert(written.end(), bytes.begin(), bytes.begin() + static_cast<long>(*r));
    return r;
  }
  hal::SerialCount read_impl(std::span<std::uint8_t> buf, hal::Nanos deadline) override {
    auto r = inner_.read(buf, deadline);
    if (r) received.insert(received.end(), buf.begin(), buf.begin() + static_cast<long>(*r));
    return r;
  }
  hal::SerialStatus flush_input_impl() override { return inner_.flush_input(); }
  hal::SerialStatus drain_output_impl() override { return inner_.drain_output(); }

 private:
  hal::SerialPort& inner_;
};

// Bytes that arrive within `wait` (echo excluded by the caller).
Bytes listen(hal::SerialPort& port, hal::Clock& clock, hal::Nanos wait) {
  Bytes got;
  std::array<std::uint8_t, 64> buf{};
  const hal::Nanos deadline = clock.now() + wait;
  for (;;) {
    const auto n = port.read(buf, deadline);
    if (!n || *n == 0) break;
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<long>(*n));
  }
  return got;
}

}  // namespace

const std::vector<Vector>& vectors() {
  static const std::vector<Vector> v{
      {"ping ID 1",
       {0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB},
       {0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC},
       ReplyCheck::kExact,
       Effect::kNone},
      {"read temperature (43, 1) of ID 1",
       {0xFF, 0xFF, 0x01, 0x04, 0x02, 0x2B, 0x01, 0xCC},
       {0xFF, 0xFF, 0x01, 0x03, 0x00, 0x20, 0xDB},
       ReplyCheck::kExact,
       Effect::kNone},
      {"broadcast: set ID to 1",
       {0xFF, 0xFF, 0xFE, 0x04, 0x03, 0x03, 0x01, 0xF6},
       {},
       ReplyCheck::kSilence,
       Effect::kEeprom},
      {"REG_WRITE goal 500 to ID 1",
       {0xFF, 0xFF, 0x01, 0x05, 0x04, 0x1E, 0xF4, 0x01, 0xE2},
       {0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC},
       ReplyCheck::kExact,
       Effect::kMotion},
      {"broadcast ACTION",
       {0xFF, 0xFF, 0xFE, 0x02, 0x05, 0xFA},
       {},
       ReplyCheck::kSilence,
       Effect::kMotion},
      {"factory reset ID 0",
       {0xFF, 0xFF, 0x00, 0x02, 0x06, 0xF7},
       {0xFF, 0xFF, 0x00, 0x02, 0x00, 0xFD},
       ReplyCheck::kExact,
       Effect::kEeprom},
      {"SYNC_WRITE goal+speed, 2 servos",
       {0xFF, 0xFF, 0xFE, 0x0E, 0x83, 0x1E, 0x04, 0x00, 0x10, 0x00, 0x50, 0x01, 0x01, 0x20, 0x02,
        0x60, 0x03, 0x67},
       {},
       ReplyCheck::kSilence,
       Effect::kMotion},
      {"SYNC_WRITE goal+speed, 4 servos (IDs 0..3)",
       {0xFF, 0xFF, 0xFE, 0x18, 0x83, 0x1E, 0x04, 0x00, 0x10, 0x00, 0x50, 0x01, 0x01, 0x20,
        0x02, 0x60, 0x03, 0x02, 0x30, 0x00, 0x70, 0x01, 0x03, 0x20, 0x02, 0x80, 0x03, 0x12},
       {},
       ReplyCheck::kSilence,
       Effect::kMotion},
      {"write voltage limits to ID 1",
       {0xFF, 0xFF, 0x01, 0x05, 0x03, 0x0C, 0x64, 0xAA, 0xDC},
       {},
       ReplyCheck::kAnyEmpty,
       Effect::kEeprom},
      {"status with overload + overheating",
       {},
       {0xFF, 0xFF, 0x01, 0x02, 0x24, 0xD8},
       ReplyCheck::kParseOnly,
       Effect::kNone},
      {"to ID 0: return delay 2",
       {0xFF, 0xFF, 0x00, 0x04, 0x03, 0x05, 0x02, 0xF1},
       {0xFF, 0xFF, 0x00, 0x02, 0x00, 0xFD},
       ReplyCheck::kExact,
       Effect::kEeprom},
      {"to ID 0: status return level 0",
       {0xFF, 0xFF, 0x00, 0x04, 0x03, 0x10, 0x00, 0xE8},
       {0xFF, 0xFF, 0x00, 0x02, 0x00, 0xFD},
       ReplyCheck::kExact,
       Effect::kEeprom},
      {"to ID 0: lock",
       {0xFF, 0xFF, 0x00, 0x04, 0x03, 0x2F, 0x01, 0xC8},
       {},
       ReplyCheck::kAnyEmpty,
       Effect::kEeprom,
       // A later EEPROM write (return delay 2) gets a Range error.
       {0xFF, 0xFF, 0x00, 0x04, 0x03, 0x05, 0x02, 0xF1},
       {0xFF, 0xFF, 0x00, 0x02, 0x08, 0xF5}},
  };
  return v;
}

std::vector<std::string> check_encoder() {
  std::vector<std::string> failures;
  const auto& v = vectors();
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i].check == ReplyCheck::kParseOnly) continue;
    const auto p = encode(i);
    if (!p) {
      failures.push_back(std::string(v[i].name) + ": encoder refused");
      continue;
    }
    const auto got = p->span();
    if (!std::equal(got.begin(), got.end(), v[i].instruction.begin(), v[i].instruction.end())) {
      failures.push_back(mismatch(v[i].name, "instruction", v[i].instruction, got));
    }
  }
  return failures;
}

std::vector<std::string> check_parser() {
  std::vector<std::string> failures;
  for (const auto& v : vectors()) {
    for (const Bytes* reply : {&v.reply, &v.followup_reply}) {
      if (reply->empty()) continue;
      dxl::StatusParser parser;
      int packets = 0;
      parser.feed(*reply, [&](const dxl::StatusPacket& s) {
        ++packets;
        const Bytes params((*reply).begin() + 5, (*reply).end() - 1);
        if (s.id != (*reply)[2] || s.error.raw != (*reply)[4] ||
            !std::equal(s.params().begin(), s.params().end(), params.begin(), params.end())) {
          failures.push_back(std::string(v.name) + ": reply decoded wrongly");
        }
      });
      if (packets != 1) failures.push_back(std::string(v.name) + ": reply not parsed");
    }
  }
  return failures;
}

Bytes golden_reply(std::span<const std::uint8_t> instruction) {
  static bool locked = false;
  for (const auto& v : vectors()) {
    if (!std::equal(instruction.begin(), instruction.end(), v.instruction.begin(),
                    v.instruction.end())) {
      continue;
    }
    if (v.name == std::string_view{"to ID 0: lock"}) locked = true;
    if (locked && v.name == std::string_view{"to ID 0: return delay 2"}) {
      locked = false;
      return vectors().back().followup_reply;
    }
    if (v.check == ReplyCheck::kAnyEmpty) {
      Bytes r{0xFF, 0xFF, v.instruction[2], 0x02, 0x00, 0x00};
      r[5] = dxl::checksum(std::span<const std::uint8_t>(r).subspan(2, 3));
      return r;
    }
    return v.reply;
  }
  return {};
}

RunReport run_on_port(hal::SerialPort& port, hal::Clock& clock, const RunOptions& options) {
  RunReport report;
  TeePort tee(port);
  hal::NoDirectionPin pin;
  dxl::BusOptions bus_options;
  bus_options.echo = options.echo;
  bus_options.reply_margin = options.reply_margin;
  bus_options.retries = 0;  // one exchange per vector: the bytes are what is checked
  if (tee.baud() != options.baud) {
    if (auto s = tee.set_baud(options.baud); !s) {
      report.failures.push_back("cannot set the baud: " + std::string(hal::to_string(s.error())));
      return report;
    }
  }
  const auto& v = vectors();
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Vector& vec = v[i];
    const bool allowed =
        vec.check != ReplyCheck::kParseOnly &&
        (vec.effect == Effect::kNone || (vec.effect == Effect::kMotion && options.allow_motion) ||
         (vec.effect == Effect::kEeprom && options.allow_eeprom));
    if (!allowed) {
      report.skipped.push_back(vec.name);
      continue;
    }
    if (options.before_vector) options.before_vector(vec);
    report.ran.push_back(vec.name);
    // A fresh bus per vector: factory assumptions (status level 2, return delay 500 us).
    dxl::Bus bus(tee, clock, pin, bus_options);
    tee.written.clear();
    tee.received.clear();
    std::array<std::uint8_t, 8> out{};
    const auto r = issue(bus, i, out);
    Bytes received = tee.received;
    if (options.echo && received.size() >= vec.instruction.size()) {
      received.erase(received.begin(),
                     received.begin() + static_cast<long>(vec.instruction.size()));
    }
    if (tee.written != vec.instruction) {
      report.failures.push_back(mismatch(vec.name, "instruction", vec.instruction, tee.written));
      continue;
    }
    switch (vec.check) {
      case ReplyCheck::kSilence: {
        if (!r) {
          report.failures.push_back(std::string(vec.name) + ": " +
                                    std::string(dxl::to_string(r.error())));
          break;
        }
        // Nothing may answer within a whole reply timeout.
        Bytes late = listen(tee, clock, bus.reply_timeout(1, vec.instruction.size(), 6));
        if (options.echo && late.size() >= vec.instruction.size()) {
          late.erase(late.begin(), late.begin() + static_cast<long>(vec.instruction.size()));
        }
        if (!late.empty()) report.failures.push_back(mismatch(vec.name, "silence", {}, late));
        break;
      }
      case ReplyCheck::kExact:
      case ReplyCheck::kAnyEmpty: {
        if (!r || !r->replied) {
          report.failures.push_back(
              std::string(vec.name) + ": " +
              (r ? std::string("no reply") : std::string(dxl::to_string(r.error()))));
          break;
        }
        const bool exact = vec.check == ReplyCheck::kExact && options.exact_values;
        if (exact && received != vec.reply) {
          report.failures.push_back(mismatch(vec.name, "reply", vec.reply, received));
        } else if (!exact) {
          // Same ID, same LEN, error byte clear (or as the vector says).
          const Bytes& want = vec.reply;
          const bool ok = received.size() >= 6 && received[2] == vec.instruction[2] &&
                          (want.empty() ? received[3] == 2 && received[4] == 0
                                        : received[3] == want[3] && received[4] == want[4]);
          if (!ok) report.failures.push_back(mismatch(vec.name, "reply shape", want, received));
        }
        break;
      }
      case ReplyCheck::kParseOnly:
        break;
    }
    if (!vec.followup_instruction.empty()) {
      tee.written.clear();
      tee.received.clear();
      const auto params = std::span<const std::uint8_t>(vec.followup_instruction).subspan(5, 2);
      const auto fr = bus.write(vec.followup_instruction[2], params[0], params.subspan(1));
      Bytes got = tee.received;
      if (options.echo && got.size() >= vec.followup_instruction.size()) {
        got.erase(got.begin(), got.begin() + static_cast<long>(vec.followup_instruction.size()));
      }
      if (!fr || tee.written != vec.followup_instruction || got != vec.followup_reply) {
        report.failures.push_back(mismatch(vec.name, "follow-up reply", vec.followup_reply, got));
      }
    }
  }
  return report;
}

}  // namespace snake3::conformance
