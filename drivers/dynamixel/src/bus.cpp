#include "snake3/dxl/bus.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::dxl {

using hal::Nanos;

namespace {

// A reply's parameters into the caller's buffer: a READ's 1..8 bytes (every loop read) as two
// overlapping fixed-size copies, which compile to a few moves, not a call.
void copy_params(std::span<std::uint8_t> out, const std::uint8_t* from) {
  const std::size_t n = out.size();
  std::uint8_t* to = out.data();
  if (n >= 4 && n <= 8) {
    std::memcpy(to, from, 4);
    std::memcpy(to + n - 4, from + n - 4, 4);
  } else if (n >= 2 && n < 4) {
    std::memcpy(to, from, 2);
    std::memcpy(to + n - 2, from + n - 2, 2);
  } else if (n == 1) {
    to[0] = from[0];
  } else if (n > 8) {
    std::memcpy(to, from, n);
  }  // n == 0 (a PING's or a WRITE's status): nothing, and no memcpy of a null buffer
}

}  // namespace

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
    case BusError::kNoTime:
      return "not finished (no time left before its limit)";
  }
  return "unknown bus error";
}

Bus::Bus(hal::SerialPort& port, hal::Clock& clock, hal::DirectionPin& pin, BusOptions options)
    : port_(port), clock_(clock), pin_(pin), options_(options) {
  // A real direction pin may only go back to RX once the last stop bit has left; with an
  // auto-direction adapter the drain would only cost a system call (and, on old kernels, a
  // jiffy of sleep), so it is skipped unless asked for.
  switches_ = pin_.switches_direction();
  if (switches_) options_.drain_before_rx = true;
  servos_.fill({options_.default_status_return_level, options_.default_return_delay_us});
  margins_ = options_.reply_margin + options_.os_latency;
  update_allowance();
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

void Bus::set_goal_rate_limit(std::uint8_t id, std::uint32_t max_units_per_s,
                              std::uint16_t slack_units) {
  if (id > kMaxId) return;
  auto& s = servos_[id];
  s.rate_units_per_s = std::min(max_units_per_s, kMaxGoalRate);
  s.rate_slack = slack_units;
  s.goal_known = false;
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

// A 64-bit division per size once per rate, instead of several per transaction.
[[gnu::cold]] void Bus::make_wire_table(std::uint32_t baud) const {
  for (std::size_t n = 0; n < wire_.size(); ++n) wire_[n] = hal::wire_time(n, baud);
  wire_baud_ = baud;
}

inline const std::array<Nanos, kMaxPacketSize + 1>& Bus::wire_table() const {
  const std::uint32_t baud = port_.baud();
  if (baud != wire_baud_) make_wire_table(baud);
  return wire_;
}

Nanos Bus::wire(std::size_t bytes) const {
  const auto& table = wire_table();
  return bytes < table.size() ? table[bytes] : hal::wire_time(bytes, wire_baud_);
}

Nanos Bus::reply_floor(std::uint8_t id, std::size_t instruction_bytes,
                       std::size_t reply_bytes) const {
  Nanos t = wire(instruction_bytes) + options_.reply_margin + options_.os_latency;
  if (reply_bytes > 0) {
    t += std::chrono::microseconds{return_delay_us(id)} + wire(reply_bytes);
  }
  return t;
}

inline void Bus::update_allowance() {
  Nanos a = margins_;
  if (estimated_) a = std::max(a, Nanos{srtt_ + 4 * rttvar_});
  // Doubling past the cap changes nothing; the shift is bounded so it cannot overflow.
  allowance_ = a * (std::int64_t{1} << std::min(backoff_, kMaxBackoff));
}

Nanos Bus::reply_timeout(std::uint8_t id, std::size_t instruction_bytes,
                         std::size_t reply_bytes) const {
  return deadline_from(reply_floor(id, instruction_bytes, reply_bytes) - margins_);
}

LinkTiming Bus::link_timing() const {
  LinkTiming t;
  t.latency_median = histogram_.quantile(0.5);
  t.latency_p99 = histogram_.quantile(0.99);
  t.smoothed = Nanos{srtt_};
  t.variation = Nanos{rttvar_};
  t.deadline_allowance = allowance();
  t.ceiling = Nanos{ceiling_};
  t.backoff = backoff_;
  t.samples = histogram_.count();
  t.late_samples = late_samples_;
  return t;
}

[[gnu::always_inline]] inline void Bus::add_sample(Nanos latency, bool late) {
  const std::int64_t r = std::max<std::int64_t>(latency.count(), 0);
  if (!estimated_) {  // RFC 6298 2.2
    srtt_ = r;
    rttvar_ = r / 2;
    estimated_ = true;
  } else {  // 2.3: beta = 1/4, alpha = 1/8
    const std::int64_t dev = r > srtt_ ? r - srtt_ : srtt_ - r;
    rttvar_ = rttvar_ - rttvar_ / 4 + dev / 4;
    srtt_ = srtt_ - srtt_ / 8 + r / 8;
  }
  // The recent longest latency: it decays by 1/256 a sample (a half-life of ~180 samples).
  ceiling_ = std::max(r, ceiling_ - ceiling_ / 256);
  backoff_ = 0;  // a fresh sample replaces the backed-off deadline (5.7)
  update_allowance();
  histogram_.add(Nanos{r});
  if (late) ++late_samples_;
}

// Failure paths are kept out of the exchange's straight line (gnu::cold, never inlined).
[[gnu::cold]] void Bus::arm_quiet(std::uint8_t id, std::size_t request_bytes,
                                  std::size_t reply_params, Nanos send_end, bool sampleable,
                                  Nanos at_least) {
  quiet_ =
      Quiet{true, sampleable, clock_.now(), send_end, at_least, id, request_bytes, reply_params};
}

[[gnu::cold]] BusResult Bus::quiet_wait(Nanos cut) {
  quiet_.pending = false;
  ++stats_.quiet_waits;
  const std::size_t reply_bytes = kPacketOverhead + quiet_.reply_params;
  // A deadline, or as long as replies have recently been seen to take if that is longer. A
  // servo that says nothing is no evidence of a slow link, so silence alone never lengthens
  // the wait (a silent servo costs a deadline and a quiet wait per attempt); a late reply
  // heard here is evidence, and lengthens every later wait through the estimate.
  auto quiet_for = [&] {
    const Nanos floor = reply_floor(quiet_.id, quiet_.request_bytes, reply_bytes);
    const Nanos longest = std::min(floor + Nanos{ceiling_}, std::max(floor, kMaxDeadline));
    return std::max(
        {reply_timeout(quiet_.id, quiet_.request_bytes, reply_bytes), longest, quiet_.at_least});
  };
  Nanos span = quiet_for();
  // A late reply is a latency sample only if listening began while it could still be timed:
  // within a deadline of giving up (not bytes that had sat in the buffer since).
  bool may_sample = quiet_.sampleable && clock_.now() - quiet_.since <= span;
  // A line that never goes quiet (a babbling device) must not stall the master for ever.
  const Nanos give_up = quiet_.since + 2 * std::max(kMaxDeadline, span);
  Nanos last = quiet_.since;
  parser_.reset();
  // Replies come in order: when every attempt was answered late, the last one heard answers
  // the last request, so it alone is taken as the sample (the others answered earlier
  // attempts; timed from the last request they would read short).
  bool heard = false;
  Nanos latest{0};
  auto on_packet = [&](const StatusPacket& sp) {
    ++stats_.late;
    if (sp.id != quiet_.id || sp.param_count != quiet_.reply_params) return;
    latest = clock_.now() - quiet_.send_end - wire(reply_bytes) -
             std::chrono::microseconds{return_delay_us(sp.id)};
    heard = true;
    // Bytes that sat in the buffer since long before this wait carry no timing.
    if (may_sample) {
      ceiling_ = std::max(ceiling_, latest.count());
      span = quiet_for();
    }
  };
  bool cut_short = false;
  for (;;) {
    const Nanos quiet_at = std::min(last + span, give_up);
    const Nanos until = std::min(quiet_at, cut);
    const auto n = port_.read(rx_, until);
    if (!n) return port_failure(n.error());
    if (*n == 0) {
      cut_short = until < quiet_at;
      break;
    }
    last = clock_.now();
    stats_.bytes_received += *n;
    stats_.late_bytes += *n;
    parser_.feed(std::span<const std::uint8_t>(rx_).first(*n), on_packet);
    if (hal::reached(last, give_up)) break;
    if (hal::reached(last, cut)) {
      cut_short = true;
      break;
    }
  }
  parser_.reset();
  if (heard) {
    if (may_sample) {
      add_sample(latest, true);
    } else {
      // Later than the deadline but not a clean sample: back off (RFC 6298 5.5) until one is.
      backoff_ = std::min(backoff_ + 1, kMaxBackoff);
      update_allowance();
    }
  }
  if (cut_short) {
    // Still owed, from the last byte heard: the bytes read so far are gone (counted), and
    // what comes after them carries no timing that this wait could still take as a sample.
    quiet_.pending = true;
    quiet_.sampleable = false;
    quiet_.since = last;
    return fail(BusError::kNoTime);
  }
  if (auto s = port_.flush_input(); !s) return port_failure(s.error());
  return Reply{};
}

// A failed attempt whose retry had no time left by the limit: the read was not finished, so
// it is "not read this tick" (kNoTime), never a missing reply. A servo that really stopped
// answering fails every attempt of a read that had the time for them all.
[[gnu::cold]] BusResult Bus::no_time_to_retry() {
  ++stats_.retries_cut;
  return fail(BusError::kNoTime);
}

[[gnu::cold]] BusResult Bus::refuse() {
  ++stats_.refused;
  return fail(BusError::kRefused);
}

[[gnu::cold]] BusResult Bus::port_failure(hal::SerialError e) {
  last_port_error_ = e;
  ++stats_.port_errors;
  return fail(BusError::kPort);
}

// The exchange's straight line is inlined into transact() (one call per request).
[[gnu::always_inline]] inline BusResult Bus::send(const Packet& packet) {
  // A pin that switches no line driver (an auto-direction adapter) is not called at all.
  if (switches_) {
    if (auto s = pin_.set(hal::Direction::kTx); !s) return fail(BusError::kPin);
  }
  const auto written = port_.write(packet.span());
  if (!written) return port_failure(written.error());
  if (*written != packet.size) return port_failure(hal::SerialError::kIo);
  ++stats_.packets_sent;
  stats_.bytes_sent += packet.size;
  if (options_.drain_before_rx) {
    if (auto s = port_.drain_output(); !s) return port_failure(s.error());
  }
  if (switches_) {
    if (auto s = pin_.set(hal::Direction::kRx); !s) return fail(BusError::kPin);
  }
  return Reply{};
}

BusResult Bus::consume_echo(const Packet& packet, Nanos sent_at, Nanos deadline,
                            std::size_t& extra) {
  std::size_t got = 0;
  while (got < packet.size) {
    const auto n = port_.read(std::span<std::uint8_t>(rx_).subspan(got), deadline);
    if (!n) return port_failure(n.error());
    if (*n == 0) break;  // deadline
    got += *n;
    stats_.bytes_received += *n;
  }
  const std::size_t compared = std::min(got, packet.size);
  const auto* sent_end = packet.bytes.begin() + static_cast<std::ptrdiff_t>(compared);
  const auto diff = std::mismatch(packet.bytes.begin(), sent_end, rx_.begin());
  if (got < packet.size || diff.first != sent_end) {
    ++stats_.collisions;
    echo_fault_ = EchoFault{packet.instruction(), packet.size, got, -1, 0, 0, deadline - sent_at};
    if (diff.first != sent_end) {
      echo_fault_.mismatch_at = static_cast<int>(diff.first - packet.bytes.begin());
      echo_fault_.sent_byte = *diff.first;
      echo_fault_.heard_byte = *diff.second;
    }
    return fail(BusError::kCollision);
  }
  extra = got - packet.size;
  std::copy_n(rx_.begin() + static_cast<std::ptrdiff_t>(packet.size), extra, rx_.begin());
  return Reply{};
}

[[gnu::always_inline]] inline BusResult Bus::transact_once(const Packet& packet,
                                                           std::span<std::uint8_t> out,
                                                           bool may_sample) {
  const std::uint8_t id = packet.id();
  const bool want_reply = expects_reply(id, packet.instruction());
  if (quiet_.pending) {
    // A reply to an earlier request may still come: wait it out (and count it) before a
    // request whose reply (or echo) it could be taken for. A packet that expects neither (the
    // tick's SYNC_WRITE) goes out at once, and the wait stays owed to the next one that does.
    if (want_reply || options_.echo) {
      if (auto r = quiet_wait(); !r) return r;
    }
  } else {
    // Bytes still queued (noise, an unsolicited packet) must not be taken for the reply.
    if (auto s = port_.flush_input(); !s) return port_failure(s.error());
    parser_.reset();
  }

  const Nanos t0 = clock_.now();
  if (auto r = send(packet); !r) return r;
  if (!want_reply && !options_.echo) return Reply{};

  // The deadline's parts, each looked up once (one baud() call per exchange).
  const auto& wire_ns = wire_table();
  const Nanos request_wire = wire_ns[packet.size];
  const Nanos send_end = std::max(clock_.now(), t0 + request_wire);
  last_send_end_ = send_end;
  const std::size_t reply_bytes = want_reply ? kPacketOverhead + out.size() : 0;
  // Everything the reply needs besides the wire: the servo's delay and the reply's own bytes.
  const Nanos reply_part =
      want_reply ? std::chrono::microseconds{servos_[id].return_delay_us} + wire_ns[reply_bytes]
                 : Nanos{0};
  const Nanos deadline = t0 + deadline_from(request_wire + reply_part);
  std::size_t pending = 0;
  if (options_.echo) {
    if (auto r = consume_echo(packet, t0, deadline, pending); !r) {
      if (r.error() == BusError::kCollision)
        arm_quiet(id, packet.size, out.size(), send_end, true, Nanos{0});
      return r;
    }
  }
  if (!want_reply) return Reply{};

  const std::uint64_t checksum_before = parser_.stats().checksum_errors;
  enum class Got : std::uint8_t { kNothing, kGood, kWrongId } got = Got::kNothing;
  bool bad_length = false;
  Reply reply{};
  auto on_packet = [&](const StatusPacket& sp) {
    if (got != Got::kNothing) return;  // only the first acceptable packet is the reply
    if (sp.id != id) {
      got = Got::kWrongId;
    } else if (sp.param_count != out.size()) {
      // Not the answer to this request (a late answer to another one from the same servo):
      // skip it and keep listening.
      ++stats_.wrong_lengths;
      bad_length = true;
    } else {
      copy_params(out, sp.param_data);
      reply = Reply{sp.error, true};
      got = Got::kGood;
    }
  };
  if (pending != 0) parser_.feed(std::span<const std::uint8_t>(rx_).first(pending), on_packet);
  while (got == Got::kNothing) {
    const auto n = port_.read(rx_, deadline);
    if (!n) return port_failure(n.error());
    if (*n == 0) break;
    stats_.bytes_received += *n;
    parser_.feed(std::span<const std::uint8_t>(rx_).first(*n), on_packet);
  }
  stats_.checksum_errors += parser_.stats().checksum_errors - checksum_before;
  if (got == Got::kGood) {
    ++stats_.packets_received;
    if (may_sample) add_sample(clock_.now() - send_end - reply_part, false);
    return reply;
  }
  // Whatever this exchange's reply was, it may still be coming.
  arm_quiet(id, packet.size, out.size(), send_end, true, Nanos{0});
  if (got == Got::kWrongId) {
    ++stats_.wrong_ids;
    return fail(BusError::kWrongId);
  }
  if (parser_.in_packet()) {
    ++stats_.truncated;
    return fail(BusError::kTruncated);
  }
  if (parser_.stats().checksum_errors != checksum_before) return fail(BusError::kChecksum);
  if (bad_length) return fail(BusError::kBadReply);
  ++stats_.timeouts;
  return fail(BusError::kTimeout);
}

BusResult Bus::transact(const Packet& packet, std::span<std::uint8_t> out, bool idempotent,
                        Nanos not_after) {
  const int attempts = 1 + (idempotent ? std::max(options_.retries, 0) : 0);
  BusResult r = fail(BusError::kTimeout);
  // The end of the first attempt that heard nothing back: its reply may still be on its way.
  // (An attempt answered by a garbled reply, a checksum error or a truncated or wrong-length
  // status, has had its reply; only the line noise of it was waited out.)
  bool unanswered = false;
  Nanos unanswered_end{0};
  for (int i = 0; i < attempts; ++i) {
    if (not_after != kNoLimit) [[unlikely]] {
      // Bounded: the owed quiet wait up to the limit, then the attempt only if the whole of
      // its deadline ends by then (the deadline counts from the start of the send).
      const bool waited = quiet_.pending;
      if (waited) {
        if (auto q = quiet_wait(not_after); !q) {
          if (q.error() == BusError::kNoTime && i > 0) return no_time_to_retry();
          return q;
        }
      }
      const std::size_t reply_bytes = kPacketOverhead + out.size();
      const Nanos left = not_after - clock_.now();
      if (reply_timeout(packet.id(), packet.size, reply_bytes) > left) {
        // The learnt deadline does not fit, the floor does (only on a first attempt): a probe,
        // its deadline cut to what is left. Without it a deadline grown past the period would
        // never shrink again (no read, no sample). Its reply in time is a sample as usual; a
        // probe that hears nothing in time is "not read this tick", never a missing reply.
        // A probe goes out only with no quiet wait done before it in this read: in what is
        // left after one, it would fail on any link slower than that sliver, and its late
        // reply would owe the next read another wait (a loop of failed probes). Not sent,
        // nothing is owed, and the next read has its whole limit for the probe.
        const Nanos floor = reply_floor(packet.id(), packet.size, reply_bytes);
        if (i > 0) return no_time_to_retry();
        if (floor > left || waited) return fail(BusError::kNoTime);
        const Nanos kept = allowance_;
        const std::uint64_t samples = histogram_.count();
        allowance_ = std::max(Nanos{0}, left - (floor - margins_));
        r = transact_once(packet, out, true);
        if (histogram_.count() == samples) allowance_ = kept;  // no sample: as learnt
        if (!r && r.error() != BusError::kPort && r.error() != BusError::kPin) {
          return fail(BusError::kNoTime);
        }
        return r;
      }
    }
    if (i > 0) ++stats_.retries;
    r = transact_once(packet, out, i == 0);
    if (r) {
      // The reply taken may have been an unanswered attempt's, with this attempt's still to
      // come about as late as that one came after its request: wait that long and a deadline
      // more for a quiet line. Replies come in order, so a reply heard then answers the last
      // attempt: its time since that attempt is a latency sample (the one that teaches the
      // estimate a link slower than the floor, as on a pty paced by a loaded host).
      if (i > 0 && unanswered) {
        const Nanos now = clock_.now();
        const Nanos d = reply_timeout(packet.id(), packet.size, kPacketOverhead + out.size());
        arm_quiet(packet.id(), packet.size, out.size(), last_send_end_, true,
                  now - unanswered_end + d);
      }
      return r;
    }
    if (!unanswered && (r.error() == BusError::kTimeout || r.error() == BusError::kWrongId)) {
      unanswered = true;
      unanswered_end = last_send_end_;
    }
    const BusError e = r.error();
    if (e == BusError::kPort || e == BusError::kPin || e == BusError::kRefused) return r;
  }
  return r;
}

BusResult Bus::ping(std::uint8_t id) {
  if (!encode_ping(tx_, id)) return refuse();
  return transact(tx_, {}, true);
}

std::vector<ScanHit> Bus::scan(std::span<const std::uint8_t> ids) {
  // One PING per ID, one attempt each (an absent ID is the normal case of a scan), and no
  // flush between them: a reply that comes late, in a later ID's window (a loaded host, a
  // simulator process scheduled late), still counts for the ID that sent it.
  std::vector<ScanHit> hits;
  std::array<bool, kMaxId + 1> pinged{};
  std::array<bool, kMaxId + 1> found{};
  std::array<ErrorBits, kMaxId + 1> errors{};
  // Each ID is pinged once, so its reply's latency is unambiguous (Karn's rule): a sample.
  std::array<Nanos, kMaxId + 1> sent_end{};
  auto on_packet = [&](const StatusPacket& sp) {
    if (sp.param_count == 0 && pinged[sp.id] && !found[sp.id]) {
      found[sp.id] = true;
      errors[sp.id] = sp.error;
      ++stats_.packets_received;
      add_sample(clock_.now() - sent_end[sp.id] - wire(kPacketOverhead) -
                     std::chrono::microseconds{return_delay_us(sp.id)},
                 false);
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
  if (quiet_.pending) {
    if (auto r = quiet_wait(); !r) return hits;
  } else if (auto s = port_.flush_input(); !s) {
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
    sent_end[id] = std::max(clock_.now(), t0 + wire(p->size));
    const Nanos deadline = t0 + reply_timeout(id, p->size, kPacketOverhead);
    if (options_.echo) {
      std::size_t extra = 0;
      if (auto r = consume_echo(*p, t0, deadline, extra); !r) {
        if (r.error() == BusError::kPort) return hits;
        continue;
      }
      parser_.feed(std::span<const std::uint8_t>(rx_).first(extra), on_packet);
    }
    if (!listen_until(deadline, id)) return hits;
    if (!found[id]) ++stats_.timeouts;
  }
  // Stragglers: listen until the line has been quiet for a reply time, so that no late PING
  // reply is left to be taken for the answer to the READs below.
  if (!ids.empty()) {
    const Nanos span = reply_timeout(last, 0, kPacketOverhead);
    const Nanos give_up = clock_.now() + 2 * std::max(kMaxDeadline, span);
    Nanos until = clock_.now() + span;
    for (;;) {
      const auto n = port_.read(rx_, std::min(until, give_up));
      if (!n) {
        (void)port_failure(n.error());
        return hits;
      }
      if (*n == 0) break;
      stats_.bytes_received += *n;
      parser_.feed(std::span<const std::uint8_t>(rx_).first(*n), on_packet);
      if (hal::reached(clock_.now(), give_up)) break;
      until = clock_.now() + span;
    }
  }
  for (const std::uint8_t id : ids) {
    if (id > kMaxId || !found[id]) continue;
    ScanHit hit{id, 0, 0, port_.baud(), errors[id]};
    std::array<std::uint8_t, 3> table{};  // Model Number (0, 2 bytes) + Firmware Version (2)
    if (auto rr = read(id, kModelNumber.address, table); rr) {
      hit.model_read = true;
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
  if (!encode_read(tx_, id, address, static_cast<std::uint8_t>(out.size()))) return refuse();
  if (!expects_reply(id, Instruction::kRead)) return refuse();  // level 0: nothing would come
  return transact(tx_, out, true);
}

BusResult Bus::read(std::uint8_t id, std::uint8_t address, std::span<std::uint8_t> out,
                    Nanos not_after) {
  if (out.empty() || out.size() > kMaxStatusParams) return refuse();
  if (!encode_read(tx_, id, address, static_cast<std::uint8_t>(out.size()))) return refuse();
  if (!expects_reply(id, Instruction::kRead)) return refuse();
  return transact(tx_, out, true, not_after);
}

bool Bus::goal_allowed(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                       hal::Nanos now) const {
  const unsigned first = address;
  const unsigned last = address + static_cast<unsigned>(data.size()) - 1U;
  const unsigned g0 = kGoalPosition.address;
  const unsigned g1 = kGoalPosition.last_address();
  if (data.empty() || last < g0 || first > g1) return true;  // does not touch Goal Position
  auto check = [&](const ServoAssumptions& s) {
    const bool rate_guarded = s.rate_units_per_s > 0;
    if (!s.guarded && !rate_guarded) return true;
    if (first > g0 || last < g1) return false;  // half a goal: cannot be verified
    const std::uint16_t v = get_u16(data[g0 - first], data[g1 - first]);
    if (s.guarded && (v < s.goal_min || v > s.goal_max)) return false;
    if (!rate_guarded || !s.goal_known) return true;
    // |v - last| <= rate x dt + slack, dt in [0, kRateGuardMaxSpan]: at most 1e6 x 1e10, no
    // overflow in 64 bits.
    const std::int64_t dt_ns = std::clamp<std::int64_t>((now - s.last_goal_at).count(), 0,
                                                        hal::Nanos{kRateGuardMaxSpan}.count());
    const std::int64_t allowed =
        static_cast<std::int64_t>(s.rate_units_per_s) * dt_ns / 1'000'000'000 + s.rate_slack;
    const std::int64_t step = std::abs(static_cast<std::int64_t>(v) - s.last_goal);
    return step <= allowed;
  };
  if (id == kBroadcastId) {
    return std::all_of(servos_.begin(), servos_.end(), check);
  }
  return id > kMaxId || check(servos_[id]);
}

void Bus::note_goal(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                    hal::Nanos now) {
  const unsigned first = address;
  const unsigned last = address + static_cast<unsigned>(data.size()) - 1U;
  const unsigned g0 = kGoalPosition.address;
  const unsigned g1 = kGoalPosition.last_address();
  if (data.empty() || first > g0 || last < g1) return;  // no whole goal in it
  const std::uint16_t v = get_u16(data[g0 - first], data[g1 - first]);
  auto note = [&](ServoAssumptions& s) {
    if (s.rate_units_per_s == 0) return;
    s.goal_known = true;
    s.last_goal = v;
    s.last_goal_at = now;
  };
  if (id == kBroadcastId) {
    for (auto& s : servos_) note(s);
  } else if (id <= kMaxId) {
    note(servos_[id]);
  }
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
  const hal::Nanos now = clock_.now();
  if (!goal_allowed(id, address, data, now)) return refuse();
  const auto e = instruction == Instruction::kWrite ? encode_write(tx_, id, address, data)
                                                    : encode_reg_write(tx_, id, address, data);
  if (!e) return refuse();
  auto r = transact(tx_, {}, retry == Retry::kIdempotent);
  // The servo answers a write at its old status return level, so the master's view changes
  // only after the exchange.
  if (r && instruction == Instruction::kWrite) note_written(id, address, data);
  // A goal that went out is the reference, even when its reply was lost: the servo may have
  // taken it (REG_WRITE: taken at the ACTION, counted from now, the earlier of the two).
  if (r || r.error() != BusError::kRefused) note_goal(id, address, data, now);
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
  if (!encode_action(tx_, id)) return refuse();
  return transact(tx_, {}, false);
}

BusResult Bus::reset(std::uint8_t id) {
  if (!encode_reset(tx_, id)) return refuse();
  auto r = transact(tx_, {}, false);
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
  const hal::Nanos now = clock_.now();
  for (const auto& e : entries) {
    if (!goal_allowed(e.id, address, e.data, now)) return refuse();
  }
  if (!encode_sync_write(tx_, address, data_len, entries)) return refuse();
  auto r = transact(tx_, {}, false);
  if (r) {
    for (const auto& e : entries) note_written(e.id, address, e.data);
  }
  // What was sent is the rate guard's reference (a port failure mid-packet may still have
  // delivered it).
  if (r || r.error() != BusError::kRefused) {
    for (const auto& e : entries) note_goal(e.id, address, e.data, now);
  }
  return r;
}

}  // namespace snake3::dxl
