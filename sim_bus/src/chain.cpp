#include "snake3/sim/chain.hpp"

#include <algorithm>

namespace snake3::sim {

Chain::Chain(const ChainConfig& cfg)
    : bus_baud_(cfg.bus_baud),
      echo_(cfg.echo),
      wire_timing_(cfg.wire_timing),
      faults_(cfg.faults),
      vanish_at_(cfg.faults.vanish_at),
      rng_(cfg.seed) {
  servo_configs_ = cfg.servos;
  servo_options_ = cfg.servo_options;
  refit_servos();
  joints_.resize(servos_.size());
  loads_.resize(servos_.size());
  imposed_.resize(servos_.size());
  for (const auto& f : cfg.faults.silent) silence_at(f.id, f.at);
  for (const auto& f : cfg.faults.stuck) stick_at(f.id, f.at);
  for (const auto& f : cfg.faults.alarms) alarm_at(f.id, f.kind, f.at);
  for (const auto& f : cfg.faults.torque_off) torque_off_at(f.id, f.at);
  for (const auto& f : cfg.faults.brownout) brownout_at(f.id, f.at);
}

void Chain::refit_servos() {
  servos_.clear();
  servos_.reserve(servo_configs_.size());
  bad_checksum_.clear();
  const auto listed = [](const std::vector<std::uint8_t>& ids, std::uint8_t id) {
    return std::find(ids.begin(), ids.end(), id) != ids.end();
  };
  for (const auto& sc : servo_configs_) {
    Ax12Servo s(sc.id, servo_options_);
    auto regs = sc.registers;
    std::stable_sort(regs.begin(), regs.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& [addr, value] : regs) (void)s.poke(addr, value);
    s.set_ignores_return_delay(listed(faults_.ignore_return_delay, sc.id));
    s.set_answers_broadcast(listed(faults_.answer_broadcast, sc.id));
    for (const auto& f : faults_.worn_eeprom) {
      if (f.id == sc.id) (void)s.set_worn_eeprom(f.address);  // checked when the config was read
    }
    double bad = 0.0;
    for (const auto& f : faults_.bad_checksum) {
      if (f.id == sc.id) bad = f.probability;
    }
    servos_.push_back(s);
    bad_checksum_.push_back(bad);
  }
  decoder_.reset();
}

void Chain::power_cycle() {
  for (auto& s : servos_) s.power_cycle();
  decoder_.reset();
}

Ax12Servo* Chain::find(std::uint8_t id) {
  for (auto& s : servos_) {
    if (s.id() == id) return &s;
  }
  return nullptr;
}

void Chain::add_event(TimedEvent e) {
  // Events already applied stay in front; insert the new one in time order after them.
  auto it =
      std::upper_bound(events_.begin() + static_cast<std::ptrdiff_t>(next_event_), events_.end(),
                       e.at, [](hal::Nanos t, const TimedEvent& x) { return t < x.at; });
  events_.insert(it, e);
  if (e.at <= now_) advance_to(now_);  // due already: apply at once
}

void Chain::silence_at(std::uint8_t id, hal::Nanos at) {
  add_event({at, TimedEvent::Kind::kSilent, id, AlarmKind::kOverload});
}
void Chain::stick_at(std::uint8_t id, hal::Nanos at) {
  add_event({at, TimedEvent::Kind::kStuck, id, AlarmKind::kOverload});
}
void Chain::alarm_at(std::uint8_t id, AlarmKind kind, hal::Nanos at) {
  add_event({at, TimedEvent::Kind::kAlarm, id, kind});
}

void Chain::torque_off_at(std::uint8_t id, hal::Nanos at) {
  add_event({at, TimedEvent::Kind::kTorqueOff, id, AlarmKind::kOverload});
}
void Chain::brownout_at(std::uint8_t id, hal::Nanos at) {
  add_event({at, TimedEvent::Kind::kBrownout, id, AlarmKind::kOverload});
}

void Chain::apply_event(const TimedEvent& e) {
  Ax12Servo* s = find(e.id);
  if (s == nullptr) return;
  switch (e.kind) {
    case TimedEvent::Kind::kSilent:
      s->set_silent(true);
      break;
    case TimedEvent::Kind::kStuck:
      s->set_stuck(true);
      break;
    case TimedEvent::Kind::kAlarm:
      s->force_alarm(e.alarm, true);
      break;
    case TimedEvent::Kind::kTorqueOff:
      s->torque_off();
      break;
    case TimedEvent::Kind::kBrownout:
      s->power_cycle();
      break;
  }
}

void Chain::push_input(std::uint8_t byte, hal::Nanos t) {
  in_.push_back({t, byte});
  if (echo_) insert_output({t, byte}, hal::Nanos{0});
}

std::optional<hal::Nanos> Chain::next_event() const {
  std::optional<hal::Nanos> t;
  const auto take = [&](hal::Nanos x) {
    if (!t || x < *t) t = x;
  };
  if (!in_.empty()) take(in_.front().t);
  if (!out_.empty()) take(out_.front().t);
  if (next_event_ < events_.size()) take(events_[next_event_].at);
  return t;
}

std::optional<hal::Nanos> Chain::next_input_or_fault() const {
  std::optional<hal::Nanos> t;
  if (!in_.empty()) t = in_.front().t;
  if (next_event_ < events_.size() && (!t || events_[next_event_].at < *t)) {
    t = events_[next_event_].at;
  }
  return t;
}

std::optional<hal::Nanos> Chain::next_output_time() const {
  if (out_.empty()) return std::nullopt;
  return out_.front().t;
}

std::optional<hal::Nanos> Chain::output_burst_end(hal::Nanos gap) const {
  if (out_.empty()) return std::nullopt;
  hal::Nanos end = out_.front().t;
  for (const auto& b : out_) {
    if (b.t > end + gap) break;
    end = std::max(end, b.t);
  }
  return end;
}

void Chain::advance_to(hal::Nanos t) {
  if (t < now_) t = now_;
  for (;;) {
    const bool have_in = !in_.empty() && in_.front().t <= t;
    const bool have_ev = next_event_ < events_.size() && events_[next_event_].at <= t;
    if (!have_in && !have_ev) break;
    if (have_ev && (!have_in || events_[next_event_].at <= in_.front().t)) {
      const TimedEvent e = events_[next_event_++];
      step_motion(e.at);
      apply_event(e);
      continue;
    }
    const TimedByte tb = in_.front();
    in_.pop_front();
    if (auto pkt = decoder_.feed(tb.b, tb.t)) {
      step_motion(tb.t);
      handle_packet(*pkt, tb.t);
    }
  }
  // Motion is exact for any step (constant-speed approach), so between packets it is only
  // brought up to date every kLazyMotion: the load model and alarms are sampled that often,
  // and a byte-by-byte read costs no motion step. settle() brings it to now for observers.
  if (t - motion_t_ >= kLazyMotion) step_motion(t);
  now_ = t;
}

void Chain::settle() {
  step_motion(now_);
}

void Chain::step_motion(hal::Nanos t) {
  while (motion_t_ < t) {
    const hal::Nanos next = std::min(t, motion_t_ + kMaxMotionStep);
    motion_piece(next);
    motion_t_ = next;
  }
}

void Chain::motion_piece(hal::Nanos t) {
  for (std::size_t i = 0; i < servos_.size(); ++i) {
    const Ax12Servo& s = servos_[i];
    joints_[i] =
        JointState{s.id(),
                   s.position_units(),
                   s.reference_units(),
                   s.velocity_units_per_s(),
                   0.5 * (s.reg(reg::kCwComplianceSlope) + s.reg(reg::kCcwComplianceSlope)),
                   s.torque_on()};
  }
  load_model_->back_drive(t, joints_, imposed_);
  for (std::size_t i = 0; i < servos_.size(); ++i) servos_[i].step(t, imposed_[i]);
  for (std::size_t i = 0; i < servos_.size(); ++i) {
    const Ax12Servo& s = servos_[i];
    joints_[i].position_units = s.position_units();
    joints_[i].reference_units = s.reference_units();
    joints_[i].velocity_units_per_s = s.velocity_units_per_s();
    joints_[i].torque_on = s.torque_on();
  }
  load_model_->loads(t, joints_, loads_);
  for (std::size_t i = 0; i < servos_.size(); ++i) servos_[i].set_load(loads_[i]);
}

void Chain::handle_packet(const Instruction& pkt, hal::Nanos t) {
  ++stats_.packets_in;
  if (observer_) {
    std::array<std::uint8_t, kMaxPacketBytes> raw{};
    const std::size_t n = pkt.serialize(raw);
    observer_(PacketEvent{t, true, std::span<const std::uint8_t>(raw.data(), n), ""});
  }
  for (std::size_t i = 0; i < servos_.size(); ++i) {
    Ax12Servo& s = servos_[i];
    if (s.silent()) continue;
    if (!baud_compatible(s.bps(), bus_baud_)) {
      ++stats_.unheard;
      continue;
    }
    // A servo answers a SYNC_WRITE only through its own entry; every other packet by ID.
    if (pkt.id != kBroadcast && pkt.id != s.id()) continue;
    if (auto r = s.execute(pkt, t)) schedule_reply(*r, t, bad_checksum_[i]);
  }
}

void Chain::schedule_reply(const Reply& r, hal::Nanos t_end, double bad_checksum) {
  StatusBytes sb = encode_status(r.id, r.error, std::span(r.params.data(), r.param_count));
  const hal::Nanos bt = hal::wire_time(1, bus_baud_);
  const hal::Nanos start = t_end + faults_.reply_delay + (wire_timing_ ? r.latency : hal::Nanos{0});
  if (faults_.drop_probability > 0.0 && rng_.uniform() < faults_.drop_probability) {
    ++stats_.dropped;
    if (observer_) observer_(PacketEvent{start, false, sb.span(), "dropped (fault)"});
    return;
  }
  bool corrupted = false;
  if (faults_.corrupt_reply_probability > 0.0 &&
      rng_.uniform() < faults_.corrupt_reply_probability) {
    const std::size_t k = static_cast<std::size_t>(rng_.next() % sb.size);
    sb.bytes[k] = static_cast<std::uint8_t>(sb.bytes[k] ^ (1U << (rng_.next() % 8U)));
    ++stats_.corrupted_bytes;
    corrupted = true;
  }
  if (faults_.corrupt_probability > 0.0) {
    for (std::size_t k = 0; k < sb.size; ++k) {
      if (rng_.uniform() < faults_.corrupt_probability) {
        sb.bytes[k] = static_cast<std::uint8_t>(sb.bytes[k] ^ (1U << (rng_.next() % 8U)));
        ++stats_.corrupted_bytes;
        corrupted = true;
      }
    }
  }
  if (bad_checksum > 0.0 && rng_.uniform() < bad_checksum) {
    sb.bytes[sb.size - 1] = static_cast<std::uint8_t>(sb.bytes[sb.size - 1] ^ 0xA5U);
    ++stats_.bad_checksums;
    corrupted = true;
  }
  ++stats_.replies;
  if (observer_)
    observer_(PacketEvent{start, false, sb.span(), corrupted ? "corrupted (fault)" : ""});
  for (std::size_t k = 0; k < sb.size; ++k) {
    const hal::Nanos at = wire_timing_ ? start + bt * static_cast<std::int64_t>(k + 1) : start;
    insert_output({at, sb.bytes[k]}, wire_timing_ ? bt : hal::Nanos{0});
  }
}

// Keeps out_ in time order. A byte whose time slot overlaps one already queued (another servo
// talking at the same moment) collides with it: the receiver gets the AND of the two.
void Chain::insert_output(TimedByte tb, hal::Nanos byte_time) {
  if (byte_time > hal::Nanos{0}) {
    for (auto& q : out_) {
      const hal::Nanos d = q.t > tb.t ? q.t - tb.t : tb.t - q.t;
      if (d < byte_time) {
        q.b = static_cast<std::uint8_t>(q.b & tb.b);
        ++stats_.collisions;
        return;
      }
    }
  }
  auto it = std::upper_bound(out_.begin(), out_.end(), tb.t,
                             [](hal::Nanos t, const TimedByte& x) { return t < x.t; });
  out_.insert(it, tb);
}

std::size_t Chain::pop_output(hal::Nanos t, std::span<std::uint8_t> out) {
  std::size_t n = 0;
  while (n < out.size() && !out_.empty() && out_.front().t <= t) {
    out[n++] = out_.front().b;
    out_.pop_front();
  }
  return n;
}

void Chain::discard_output(hal::Nanos t) {
  while (!out_.empty() && out_.front().t <= t) out_.pop_front();
}

}  // namespace snake3::sim
