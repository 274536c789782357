#pragma once
// A line to one responder whose replies come as late as the test says: a pty, a USB adapter,
// another process on a loaded host. Each written request is answered (or not) by `answer`,
// after `latency` from the end of the request's last byte on the wire; the reply then takes its
// own wire time and is delivered whole when its last byte is in (as a pty delivers), and a reply
// never overtakes the one before it. Nothing a late reply carries says which request it
// answers, exactly as on a Protocol 1.0 bus. Time is the FakeClock's.
#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "fake_port.hpp"
#include "snake3/hal/clock.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::testing {

class LatencyLinkPort final : public hal::SerialPort {
 public:
  explicit LatencyLinkPort(FakeClock& clock) : clock_(clock), queue_(clock) {}

  // The reply to request number `seq` (0, 1, ...), or nothing (a lost reply).
  std::function<std::optional<Bytes>(std::span<const std::uint8_t> request, std::uint64_t seq)>
      answer;
  // How long after the request's last byte the reply's first byte goes on the line.
  std::function<hal::Nanos(std::uint64_t seq)> latency = [](std::uint64_t) {
    return hal::Nanos{0};
  };

  [[nodiscard]] std::uint64_t requests() const { return seq_; }

  hal::SerialStatus open_impl(std::string_view /*path*/, std::uint32_t baud) override {
    baud_ = baud;
    return {};
  }
  void close_impl() override {}
  [[nodiscard]] bool is_open() const override { return true; }
  hal::SerialStatus set_baud_impl(std::uint32_t baud) override {
    baud_ = baud;
    return {};
  }
  [[nodiscard]] std::uint32_t baud() const override { return baud_; }

  hal::SerialCount write_impl(std::span<const std::uint8_t> bytes) override {
    const std::uint64_t seq = seq_++;
    const hal::Nanos sent = clock_.now() + hal::wire_time(bytes.size(), baud_);
    if (!answer) return bytes.size();
    auto reply = answer(bytes, seq);
    if (!reply) return bytes.size();
    const hal::Nanos start = std::max(sent + latency(seq), line_free_);
    const hal::Nanos done = start + hal::wire_time(reply->size(), baud_);
    line_free_ = done;
    queue_.push(std::move(*reply), done);
    return bytes.size();
  }

  hal::SerialCount read_impl(std::span<std::uint8_t> buf, hal::Nanos deadline) override {
    return queue_.read(buf, deadline);
  }

  // Drops what has arrived by now; replies still on the wire stay.
  hal::SerialStatus flush_input_impl() override {
    queue_.drop_arrived();
    return {};
  }
  hal::SerialStatus drain_output_impl() override { return {}; }

 private:
  FakeClock& clock_;
  std::uint32_t baud_ = 1'000'000;
  std::uint64_t seq_ = 0;
  hal::Nanos line_free_{0};
  ArrivingBytes queue_;
};

// An in-memory line to one AX-12 at ID 1 that answers at once, in fixed storage (no
// allocation): READ with bytes 0x10 + address.., PING / WRITE / REG_WRITE with an empty
// status. `drop_every` = n > 0 loses every n-th reply. For the benchmarks and the
// no-allocation tests.
class InMemoryServoPort final : public hal::SerialPort {
 public:
  explicit InMemoryServoPort(FakeClock& clock) : clock_(clock) {}

  unsigned drop_every = 0;

  hal::SerialStatus open_impl(std::string_view /*path*/, std::uint32_t /*baud*/) override {
    return {};
  }
  void close_impl() override {}
  [[nodiscard]] bool is_open() const override { return true; }
  hal::SerialStatus set_baud_impl(std::uint32_t /*baud*/) override { return {}; }
  [[nodiscard]] std::uint32_t baud() const override { return 1'000'000; }

  hal::SerialCount write_impl(std::span<const std::uint8_t> bytes) override {
    size_ = 0;
    ++count_;
    if (bytes.size() < 6 || bytes[2] != 1) return bytes.size();
    if (drop_every != 0 && count_ % drop_every == 0) return bytes.size();
    std::uint8_t n = 0;
    reply_[0] = 0xFF;
    reply_[1] = 0xFF;
    reply_[2] = 1;
    reply_[4] = 0;
    if (bytes[4] == 0x02 && bytes.size() >= 8) {
      n = bytes[6];
      for (std::uint8_t k = 0; k < n; ++k)
        reply_[5U + k] = static_cast<std::uint8_t>(0x10U + bytes[5] + k);
    }
    reply_[3] = static_cast<std::uint8_t>(n + 2);
    unsigned sum = 0;
    for (std::size_t i = 2; i < 5U + n; ++i) sum += reply_[i];
    reply_[5U + n] = static_cast<std::uint8_t>(~sum & 0xFFU);
    size_ = 6U + n;
    return bytes.size();
  }

  hal::SerialCount read_impl(std::span<std::uint8_t> buf, hal::Nanos deadline) override {
    if (size_ == 0) {
      clock_.sleep_until(deadline);
      return std::size_t{0};
    }
    const std::size_t n = std::min(buf.size(), size_);
    std::copy_n(reply_.begin(), n, buf.begin());
    size_ = 0;
    return n;
  }
  hal::SerialStatus flush_input_impl() override {
    size_ = 0;
    return {};
  }
  hal::SerialStatus drain_output_impl() override { return {}; }

 private:
  FakeClock& clock_;
  std::array<std::uint8_t, 64> reply_{};
  std::size_t size_ = 0;
  unsigned count_ = 0;
};

// A status packet: FF FF id LEN err params.. CK.
inline Bytes status_packet(std::uint8_t id, std::span<const std::uint8_t> params,
                           std::uint8_t error = 0) {
  Bytes p{0xFF, 0xFF, id, static_cast<std::uint8_t>(params.size() + 2), error};
  for (const std::uint8_t b : params) p.push_back(b);
  unsigned sum = 0;
  for (std::size_t i = 2; i < p.size(); ++i) sum += p[i];
  p.push_back(static_cast<std::uint8_t>(~sum & 0xFFU));
  return p;
}

}  // namespace snake3::testing
