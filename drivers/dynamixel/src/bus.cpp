#include "snake3/dxl/bus.hpp"

#include <algorithm>

#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::dxl {

using hal::Nanos;

std::string_view to_string(BusError e) {
  switch (e) {
    case BusError::kTimeout:
      return "no reply (timeout)";
    case BusError::kChecksum:
      return "reply with a wrong checksum";
    case BusError::kWrongId:
      return "reply from another ID";
    case BusError::kCollision:
      return "bus collision (echo mismatch)";
    case BusError::kTruncated:
      return "truncated reply";
    case BusError::kBadReply:
      return "reply of the wrong length";
    case BusError::kPort:
      return "serial port error";
    case BusError::kPin:
      return "direction pin error";
    case BusError::kRefused:
      return "refused before sending";
  }
  return "unknown bus error";
}

Bus::Bus(hal::SerialPort& port, hal::Clock& clock, hal::DirectionPin& pin, BusOptions options)
    : port_(port), clock_(clock), pin_(pin), options_(options) {
  // A real direction pin may only go back to RX once the last stop bit has left; with an
  // auto-direction adapter the drain would only cost a system call (and, on old kernels, a
  // jiffy of sleep), so it is skipped unless asked for.
  if (pin_.switches_direction()) options_.drain_before_rx = true;
  for (auto& s : servos_) {
    s.status_return_level = options_.default_status_return_level;
    s.return_delay_us = options_.default_return_delay_us;
  }
}

void Bus::set_status_return_level(std::uint8_t id, std::uint8_t level) {
  if (id == kBroadcastId) {
    for (auto& s : servos_) s.status_return_level = level;
  } else if (id <= kMaxId) {
    servos_[id].status_return_level = level;
  }
}

void Bus::set_return_delay(std::uint8_t id, std::uint32_t us) {
  if (id == kBroadcastId) {
    for (auto& s : servos_) s.return_delay_us = us;
  } else if (id <= kMaxId) {
    servos_[id].return_delay_us = us;
  }
}

std::uint8_t Bus::status_return_level(std::uint8_t id) const {
  return id <= kMaxId ? servos_[id].status_return_level : options_.default_status_return_level;
}

std::uint32_t Bus::return_delay_us(std::uint8_t id) const {
  return id <= kMaxId ? servos_[id].return_delay_us : options_.default_return_delay_us;
}

void Bus::set_goal_limits(std::uint8_t id, std::uint16_t min_units, std::uint16_t max_units) {
  if (id > kMaxId) return;
  servos_[id].guarded = true;
  servos_[id].goal_min = min_units;
  servos_[id].goal_max = max_units;
}

void Bus::clear_goal_limits(std::uint8_t id) {
  if (id <= kMaxId) servos_[id].guarded = false;
}

bool Bus::expects_reply(std::uint8_t id, Instruction instruction) const {
  if (id > kMaxId || instruction == Instruction::kSyncWrite) return false;  // broadcast
  const std::uint8_t level = servos_[id].status_return_level;
  switch (instruction) {
    case Instruction::kPing:
      return true;  // e-manual: PING replies at every level
    case Instruction::kRead:
      return level >= 1;
    default:
      return level >= 2;
  }
}

Nanos Bus::reply_timeout(std::uint8_t id, std::size_t instruction_bytes,
                         std::size_t reply_bytes) const {
  const std::uint32_t baud = port_.baud();
  Nanos t = hal::wire_time(instruction_bytes, baud) + options_.reply_margin + options_.os_latency;
  if (reply_bytes > 0) {
    t += std::chrono::microseconds{return_delay_us(id)} + hal::wire_time(reply_bytes, baud);
  }
  return t;
}

BusResult Bus::refuse() {
  ++stats_.refused;
  return fail(BusError::kRefused);
}

BusResult Bus::port_failure(hal::SerialError e) {
  last_port_error_ = e;
  ++stats_.port_errors;
  return fail(BusError::kPort);
}

BusResult Bus::send(const Packet& packet) {
  if (auto s = pin_.set(hal::Direction::kTx); !s) return fail(BusError::kPin);
  const auto written = port_.write(packet.span());
  if (!written) return port_failure(written.error());
  if (*written != packet.size) return port_failure(hal::SerialError::kIo);
  ++stats_.packets_sent;
  stats_.bytes_sent += packet.size;
  if (options_.drain_before_rx) {
    if (auto s = port_.drain_output(); !s) return port_failure(s.error());
  }
  if (auto s = pin_.set(hal::Direction::kRx); !s) return fail(BusError::kPin);
  return Reply{};
}

BusResult Bus::consume_echo(const Packet& packet, Nanos deadline, std::size_t& extra) {
  std::size_t got = 0;
  while (got < packet.size) {
    const auto n = port_.read(std::span<std::uint8_t>(rx_).subspan(got), deadline);
    if (!n) return port_failure(n.error());
    if (*n == 0) break;  // deadline
    got += *n;
    stats_.bytes_received += *n;
  }
  if (got < packet.size ||
      !std::equal(packet.bytes.begin(),
                  packet.bytes.begin() + static_cast<std::ptrdiff_t>(packet.size), rx_.begin())) {
    ++stats_.collisions;
    return fail(BusError::kCollision);
  }
  extra = got - packet.size;
  std::copy_n(rx_.begin() + static_cast<std::ptrdiff_t>(packet.size), extra, rx_.begin());
  return Reply{};
}

BusResult Bus::transact_once(const Packet& packet, std::span<std::uint8_t> out) {
  const std::uint8_t id = packet.id();
  const bool want_reply = expects_reply(id, packet.instruction());
  // Bytes still queued (a late reply to an earlier request, noise) must not be taken for the
  // reply to this one.
  if (auto s = port_.flush_input(); !s) return port_failure(s.error());
  parser_.reset();

  const Nanos t0 = clock_.now();
  if (auto r = send(packet); !r) return r;
  if (!want_reply && !options_.echo) return Reply{};

  const std::size_t reply_bytes = want_reply ? kPacketOverhead + out.size() : 0;
  const Nanos deadline = t0 + reply_timeout(id, packet.size, reply_bytes);
  std::size_t pending = 0;
  if (options_.echo) {
    if (auto r = consume_echo(packet, deadline, pending); !r) return r;
  }
  if (!want_reply) return Reply{};

  const std::uint64_t checksum_before = parser_.stats().checksum_errors;
  enum class Got : std::uint8_t { kNothing, kGood, kWrongId, kBadLength } got = Got::kNothing;
  Reply reply{};
  auto on_packet = [&](const StatusPacket& sp) {
    if (got != Got::kNothing) return;  // only the first packet is the reply
    if (sp.id != id) {
      got = Got::kWrongId;
    } else if (sp.param_count != out.size()) {
      got = Got::kBadLength;
    } else {
      std::copy_n(sp.param_bytes.begin(), out.size(), out.begin());
      reply = Reply{sp.error, true};
      got = Got::kGood;
    }
  };
  parser_.feed(std::span<const std::uint8_t>(rx_).first(pending), on_packet);
  while (got == Got::kNothing) {
    const auto n = port_.read(rx_, deadline);
    if (!n) return port_failure(n.error());
    if (*n == 0) break;
    stats_.bytes_received += *n;
    parser_.feed(std::span<const std::uint8_t>(rx_).first(*n), on_packet);
  }
  stats_.checksum_errors += parser_.stats().checksum_errors - checksum_before;
  switch (got) {
    case Got::kGood:
      ++stats_.packets_received;
      return reply;
    case Got::kWrongId:
      ++stats_.wrong_ids;
      return fail(BusError::kWrongId);
    case Got::kBadLength:
      return fail(BusError::kBadReply);
    case Got::kNothing:
      break;
  }
  if (parser_.in_packet()) {
    ++stats_.truncated;
    return fail(BusError::kTruncated);
  }
  if (parser_.stats().checksum_errors != checksum_before) return fail(BusError::kChecksum);
  ++stats_.timeouts;
  return fail(BusError::kTimeout);
}

BusResult Bus::transact(const Packet& packet, std::span<std::uint8_t> out, bool idempotent) {
  const int attempts = 1 + (idempotent ? std::max(options_.retries, 0) : 0);
  BusResult r = fail(BusError::kTimeout);
  for (int i = 0; i < attempts; ++i) {
    if (i > 0) ++stats_.retries;
    r = transact_once(packet, out);
    if (r) return r;
    const BusError e = r.error();
    if (e == BusError::kPort || e == BusError::kPin || e == BusError::kRefused) return r;
  }
  return r;
}

BusResult Bus::ping(std::uint8_t id) {
  const auto p = encode_ping(id);
  if (!p) return refuse();
  return transact(*p, {}, true);
}

std::vector<ScanHit> Bus::scan(std::span<const std::uint8_t> ids) {
  // One PING per ID, one attempt each (an absent ID is the normal case of a scan), and no
  // flush between them: a reply that comes late, in a later ID's window (a loaded host, a
  // simulator process scheduled late), still counts for the ID that sent it.
  std::vector<ScanHit> hits;
  std::array<bool, kMaxId + 1> pinged{};
  std::array<bool, kMaxId + 1> found{};
  std::array<ErrorBits, kMaxId + 1> errors{};
  auto on_packet = [&](const StatusPacket& sp) {
    if (sp.param_count == 0 && pinged[sp.id] && !found[sp.id]) {
      found[sp.id] = true;
      errors[sp.id] = sp.error;
      ++stats_.packets_received;
    }
  };
  auto listen_until = [&](hal::Nanos deadline, std::uint8_t id) -> bool {
    while (!found[id]) {
      const auto n = port_.read(rx_, deadline);
      if (!n) {
        (void)port_failure(n.error());
        return false;
      }
      if (*n == 0) break;
      stats_.bytes_received += *n;
      parser_.feed(std::span<const std::uint8_t>(rx_).first(*n), on_packet);
    }
    return true;
  };
  if (auto s = port_.flush_input(); !s) {
    (void)port_failure(s.error());
    return hits;
  }
  parser_.reset();
  std::uint8_t last = 0;
  for (const std::uint8_t id : ids) {
    const auto p = encode_ping(id);
    if (!p || id > kMaxId) continue;
    pinged[id] = true;
    last = id;
    const Nanos t0 = clock_.now();
    if (auto r = send(*p); !r) return hits;
    const Nanos deadline = t0 + reply_timeout(id, p->size, kPacketOverhead);
    if (options_.echo) {
      std::size_t extra = 0;
      if (auto r = consume_echo(*p, deadline, extra); !r) {
        if (r.error() == BusError::kPort) return hits;
        continue;
      }
      parser_.feed(std::span<const std::uint8_t>(rx_).first(extra), on_packet);
    }
    if (!listen_until(deadline, id)) return hits;
    if (!found[id]) ++stats_.timeouts;
  }
  // Stragglers: one more reply time after the last PING.
  if (!ids.empty() && !listen_until(clock_.now() + reply_timeout(last, 0, kPacketOverhead), last)) {
    return hits;
  }
  for (const std::uint8_t id : ids) {
    if (id > kMaxId || !found[id]) continue;
    ScanHit hit{id, 0, 0, port_.baud(), errors[id]};
    std::array<std::uint8_t, 3> table{};  // Model Number (0, 2 bytes) + Firmware Version (2)
    if (auto rr = read(id, kModelNumber.address, table); rr) {
      hit.model = get_u16(table[0], table[1]);
      hit.firmware = table[2];
    }
    hits.push_back(hit);
  }
  return hits;
}

std::vector<ScanHit> Bus::scan_all_bauds(std::span<const std::uint8_t> ids) {
  std::vector<ScanHit> hits;
  const std::uint32_t original = port_.baud();
  for (const std::uint32_t baud : kAxStandardBauds) {
    if (auto s = port_.set_baud(baud); !s) continue;  // not settable on this port
    auto found = scan(ids);
    hits.insert(hits.end(), found.begin(), found.end());
  }
  (void)port_.set_baud(original);
  return hits;
}

BusResult Bus::read(std::uint8_t id, std::uint8_t address, std::span<std::uint8_t> out) {
  if (out.empty() || out.size() > kMaxStatusParams) return refuse();
  const auto p = encode_read(id, address, static_cast<std::uint8_t>(out.size()));
  if (!p) return refuse();
  if (!expects_reply(id, Instruction::kRead)) return refuse();  // level 0: nothing would come
  return transact(*p, out, true);
}

bool Bus::goal_allowed(std::uint8_t id, std::uint8_t address,
                       std::span<const std::uint8_t> data) const {
  const unsigned first = address;
  const unsigned last = address + static_cast<unsigned>(data.size()) - 1U;
  const unsigned g0 = kGoalPosition.address;
  const unsigned g1 = kGoalPosition.last_address();
  if (data.empty() || last < g0 || first > g1) return true;  // does not touch Goal Position
  auto check = [&](const ServoAssumptions& s) {
    if (!s.guarded) return true;
    if (first > g0 || last < g1) return false;  // half a goal: cannot be verified
    const std::uint16_t v = get_u16(data[g0 - first], data[g1 - first]);
    return v >= s.goal_min && v <= s.goal_max;
  };
  if (id == kBroadcastId) {
    return std::all_of(servos_.begin(), servos_.end(), check);
  }
  return id > kMaxId || check(servos_[id]);
}

void Bus::note_written(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) {
  const unsigned first = address;
  const unsigned end = address + static_cast<unsigned>(data.size());
  auto covers = [&](const Register& r) { return r.address >= first && r.address < end; };
  if (covers(kStatusReturnLevel)) {
    set_status_return_level(id, data[kStatusReturnLevel.address - first]);
  }
  if (covers(kReturnDelayTime)) {
    set_return_delay(id, return_delay_to_us(data[kReturnDelayTime.address - first]));
  }
}

BusResult Bus::write_like(Instruction instruction, std::uint8_t id, std::uint8_t address,
                          std::span<const std::uint8_t> data, Retry retry) {
  if (!goal_allowed(id, address, data)) return refuse();
  const auto p = instruction == Instruction::kWrite ? encode_write(id, address, data)
                                                    : encode_reg_write(id, address, data);
  if (!p) return refuse();
  auto r = transact(*p, {}, retry == Retry::kIdempotent);
  // The servo answers a write at its old status return level, so the master's view changes
  // only after the exchange.
  if (r && instruction == Instruction::kWrite) note_written(id, address, data);
  return r;
}

BusResult Bus::write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                     Retry retry) {
  return write_like(Instruction::kWrite, id, address, data, retry);
}

BusResult Bus::reg_write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                         Retry retry) {
  return write_like(Instruction::kRegWrite, id, address, data, retry);
}

BusResult Bus::action(std::uint8_t id) {
  const auto p = encode_action(id);
  if (!p) return refuse();
  return transact(*p, {}, false);
}

BusResult Bus::reset(std::uint8_t id) {
  const auto p = encode_reset(id);
  if (!p) return refuse();
  auto r = transact(*p, {}, false);
  if (r) {
    const ServoAssumptions factory{options_.default_status_return_level,
                                   options_.default_return_delay_us};
    if (id == kBroadcastId) {
      servos_.fill(factory);
    } else if (id <= kMaxId) {
      servos_[id] = factory;
      servos_[1] = factory;  // a reset servo comes back as ID 1
    }
  }
  return r;
}

BusResult Bus::sync_write(std::uint8_t address, std::uint8_t data_len,
                          std::span<const SyncEntry> entries) {
  for (const auto& e : entries) {
    if (!goal_allowed(e.id, address, e.data)) return refuse();
  }
  const auto p = encode_sync_write(address, data_len, entries);
  if (!p) return refuse();
  auto r = transact(*p, {}, false);
  if (r) {
    for (const auto& e : entries) note_written(e.id, address, e.data);
  }
  return r;
}

}  // namespace snake3::dxl
