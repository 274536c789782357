#pragma once
// Test doubles for the bus master: a clock that only moves when told to (or when a read waits
// out its deadline), and a scripted serial port that answers each written packet with canned
// bytes, in chosen chunks and at chosen times, optionally echoing what was written.
#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "snake3/hal/clock.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::testing {

using Bytes = std::vector<std::uint8_t>;

class FakeClock final : public hal::Clock {
 public:
  [[nodiscard]] hal::Nanos now() const override { return now_; }
  void sleep_until(hal::Nanos t) override { now_ = std::max(now_, t); }
  void advance(hal::Nanos d) { now_ += d; }

 private:
  hal::Nanos now_{std::chrono::seconds{1}};
};

// One scripted answer: chunks that arrive `at` after the write (all at once by default).
struct Chunk {
  Bytes bytes;
  hal::Nanos at{0};
};
using Script = std::vector<Chunk>;

// Bytes on their way to a reader, each run arriving at its time on the FakeClock and read in
// order: what the scripted ports (ScriptedPort here, LatencyLinkPort in scripted_port.hpp) give
// their read_impl and flush_input_impl.
class ArrivingBytes {
 public:
  explicit ArrivingBytes(FakeClock& clock) : clock_(clock) {}

  void push(Bytes bytes, hal::Nanos arrival) { queue_.push_back({std::move(bytes), arrival}); }
  // Passes over the runs at the front that carry nothing (an empty chunk of a script).
  void skip_empty() {
    while (!queue_.empty() && queue_.front().bytes.empty()) queue_.pop_front();
  }
  // The first run's bytes (as many as fit) once it has arrived by `deadline`, the clock moved to
  // its arrival; else 0 with the clock at the deadline.
  hal::SerialCount read(std::span<std::uint8_t> buf, hal::Nanos deadline) {
    if (queue_.empty() || queue_.front().arrival > deadline) {
      clock_.sleep_until(deadline);
      return std::size_t{0};
    }
    auto& q = queue_.front();
    clock_.sleep_until(q.arrival);
    const std::size_t n = std::min(buf.size(), q.bytes.size());
    std::copy_n(q.bytes.begin(), n, buf.begin());
    q.bytes.erase(q.bytes.begin(), q.bytes.begin() + static_cast<std::ptrdiff_t>(n));
    if (q.bytes.empty()) queue_.pop_front();
    return n;
  }
  // Drops what has arrived by now (later runs are still "on the wire").
  void drop_arrived() {
    std::erase_if(queue_, [&](const Pending& p) { return p.arrival <= clock_.now(); });
  }

 private:
  struct Pending {
    Bytes bytes;
    hal::Nanos arrival;
  };
  FakeClock& clock_;
  std::deque<Pending> queue_;
};

class ScriptedPort final : public hal::SerialPort {
 public:
  explicit ScriptedPort(FakeClock& clock) : clock_(clock), queue_(clock) {}

  // Answers for the next writes, in order; an empty Script = silence.
  void then(Script s) { scripts_.push_back(std::move(s)); }
  void then_bytes(Bytes b, hal::Nanos at = hal::Nanos{0}) { then(Script{Chunk{std::move(b), at}}); }
  void then_silence() { then(Script{}); }
  // Called for writes when no scripted answer is queued (a responder, like a servo).
  std::function<Script(std::span<const std::uint8_t>)> responder;

  // Echo: every written byte comes back first (as a half-duplex adapter does); `corrupt_echo`
  // flips a bit in the echo's byte at that index.
  bool echo = false;
  std::optional<std::size_t> corrupt_echo;
  // Failure injection.
  std::optional<hal::SerialError> fail_read;
  std::optional<hal::SerialError> fail_write;

  // What was sent, packet by packet (one write() each), and the last read deadline.
  std::vector<Bytes> writes;
  std::vector<hal::Nanos> read_deadlines;
  int flushes = 0;

  hal::SerialStatus open_impl(std::string_view /*path*/, std::uint32_t baud) override {
    open_ = true;
    baud_ = baud;
    return {};
  }
  void close_impl() override { open_ = false; }
  [[nodiscard]] bool is_open() const override { return open_; }
  hal::SerialStatus set_baud_impl(std::uint32_t baud) override {
    if (rejected_baud && baud == *rejected_baud) return fail(hal::SerialError::kBadBaud);
    baud_ = baud;
    return {};
  }
  std::optional<std::uint32_t> rejected_baud;
  [[nodiscard]] std::uint32_t baud() const override { return baud_; }

  hal::SerialCount write_impl(std::span<const std::uint8_t> bytes) override {
    if (!open_) return fail(hal::SerialError::kNotOpen);
    if (fail_write) return fail(*fail_write);
    writes.emplace_back(bytes.begin(), bytes.end());
    const hal::Nanos t = clock_.now();
    if (echo) {
      Bytes e(bytes.begin(), bytes.end());
      if (corrupt_echo && *corrupt_echo < e.size()) e[*corrupt_echo] ^= 0x01;
      queue_.push(std::move(e), t);
    }
    Script s;
    if (!scripts_.empty()) {
      s = std::move(scripts_.front());
      scripts_.pop_front();
    } else if (responder) {
      s = responder(bytes);
    }
    for (auto& c : s) queue_.push(std::move(c.bytes), t + c.at);
    return bytes.size();
  }

  hal::SerialCount read_impl(std::span<std::uint8_t> buf, hal::Nanos deadline) override {
    if (!open_) return fail(hal::SerialError::kNotOpen);
    if (fail_read) return fail(*fail_read);
    read_deadlines.push_back(deadline);
    queue_.skip_empty();
    return queue_.read(buf, deadline);
  }

  // Drops what has arrived by now (later chunks are still "on the wire").
  hal::SerialStatus flush_input_impl() override {
    ++flushes;
    queue_.drop_arrived();
    return {};
  }
  hal::SerialStatus drain_output_impl() override { return {}; }

  // Every byte written, in order.
  [[nodiscard]] Bytes all_written() const {
    Bytes all;
    for (const auto& w : writes) all.insert(all.end(), w.begin(), w.end());
    return all;
  }

 private:
  FakeClock& clock_;
  bool open_ = true;
  std::uint32_t baud_ = 1'000'000;
  std::deque<Script> scripts_;
  ArrivingBytes queue_;
};

}  // namespace snake3::testing
