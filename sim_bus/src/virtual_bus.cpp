#include "snake3/sim/virtual_bus.hpp"

#include <algorithm>

namespace snake3::sim {

hal::SerialStatus VirtualPort::open_impl(std::string_view /*path*/, std::uint32_t baud) {
  if (chain_.vanished(clock_.now())) return fail(hal::SerialError::kOpenFailed);
  if (baud == 0) return fail(hal::SerialError::kBadBaud);
  chain_.set_bus_baud(baud);
  open_ = true;
  return {};
}

hal::SerialStatus VirtualPort::set_baud_impl(std::uint32_t baud) {
  if (!open_) return fail(hal::SerialError::kNotOpen);
  if (baud == 0) return fail(hal::SerialError::kBadBaud);
  chain_.set_bus_baud(baud);
  return {};
}

hal::SerialCount VirtualPort::write_impl(std::span<const std::uint8_t> bytes) {
  if (!open_) return fail(hal::SerialError::kNotOpen);
  if (chain_.vanished(clock_.now())) return fail(hal::SerialError::kDisconnected);
  const hal::Nanos bt = hal::wire_time(1, chain_.bus_baud());
  hal::Nanos t = std::max(clock_.now(), tx_free_);
  for (auto b : bytes) {
    t += bt;
    chain_.push_input(b, t);
  }
  tx_free_ = t;
  return bytes.size();
}

hal::SerialCount VirtualPort::read_impl(std::span<std::uint8_t> buf, hal::Nanos deadline) {
  if (!open_) return fail(hal::SerialError::kNotOpen);
  for (;;) {
    const hal::Nanos now = clock_.now();
    chain_.advance_to(now);
    if (chain_.vanished(now)) return fail(hal::SerialError::kDisconnected);
    if (buf.empty()) return std::size_t{0};
    const std::size_t n = chain_.pop_output(now, buf);
    if (n > 0) return n;
    if (now >= deadline) return std::size_t{0};
    hal::Nanos target = deadline;
    if (auto e = chain_.next_event(); e && *e < target) target = *e;
    if (auto v = chain_.vanish_time(); v && *v > now && *v < target) target = *v;
    clock_.sleep_until(std::max(target, now + hal::Nanos{1}));
  }
}

hal::SerialStatus VirtualPort::flush_input_impl() {
  if (!open_) return fail(hal::SerialError::kNotOpen);
  chain_.advance_to(clock_.now());
  chain_.discard_output(clock_.now());
  return {};
}

hal::SerialStatus VirtualPort::drain_output_impl() {
  if (!open_) return fail(hal::SerialError::kNotOpen);
  if (chain_.vanished(clock_.now())) return fail(hal::SerialError::kDisconnected);
  clock_.sleep_until(tx_free_);
  return {};
}

VirtualBus::VirtualBus(const ChainConfig& cfg) : chain_(cfg), port_(chain_, clock_) {
  clock_.set_observer([this](hal::Nanos t) { chain_.advance_to(t); });
}

}  // namespace snake3::sim
