#pragma once
// The Protocol 1.0 bus master over the hal interfaces (serial port, clock, direction pin).
//
// Timing: a reply is waited for only when one will come (broadcast: never; status return
// level 0: PING only; 1: PING and READ; 2: everything), and only for as long as it can take:
//
//   timeout = wire(instruction) + return delay + wire(reply) + reply_margin + os_latency
//
// at the port's current baud (10 bit times a byte). The return delay is what the master knows
// of the servo's register 5 (factory 500 us until told otherwise with set_return_delay() or a
// write to register 5 through this bus). So an absent servo costs about a millisecond at
// 1 Mbps with factory settings, ~0.6 ms with return delay 0, never tens of milliseconds.
//
// Not thread-safe: one Bus per port, used from one thread (the control loop).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "snake3/core/result.hpp"
#include "snake3/dxl/error_bits.hpp"
#include "snake3/dxl/latency_histogram.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/dxl/status_parser.hpp"
#include "snake3/hal/clock.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::dxl {

enum class BusError : std::uint8_t {
  kTimeout,    // no reply (nothing, or only garbage) by the deadline
  kChecksum,   // a reply came with a wrong checksum (and no good one after it)
  kWrongId,    // a well-formed reply from another ID
  kCollision,  // echo mode: the bytes heard back were not the bytes sent (or too few)
  kTruncated,  // the deadline passed in the middle of a reply
  kBadReply,   // a well-formed reply of the wrong length for the request
  kPort,       // the serial port failed: see Bus::last_port_error()
  kPin,        // the direction pin failed
  kRefused,    // nothing sent: a bad argument, a value outside a register's range, or a goal
               // outside the guards set with set_goal_limits() / set_goal_rate_limit()
  kNoTime,     // not finished: the exchange could not end by the caller's `not_after` (see
               // read(id, address, out, not_after)); nothing sent, or an attempt failed and
               // its retry had no time left
};
[[nodiscard]] std::string_view to_string(BusError e);

// Whether a write may be sent again when its reply is lost or garbled. kIdempotent: the caller
// states that repeating it is harmless (the same value to the same address, not a counter or
// a toggle); it then gets the retry budget of PING and READ (BusOptions::retries).
enum class Retry : std::uint8_t { kNo, kIdempotent };

// What a servo said: its error bits, or (replied == false) nothing because no reply was due.
struct Reply {
  ErrorBits error{};
  bool replied = false;
};
using BusResult = Result<Reply, BusError>;

struct BusOptions {
  // The adapter hears its own bytes (TX tied to RX): read them back, verify, discard.
  bool echo = false;
  // Added to wire time + return delay (config bus.reply_margin_us).
  hal::Nanos reply_margin = std::chrono::microseconds{200};
  // Allowance for the OS between the last byte on the wire and read() returning it: the tty
  // flip-buffer work and a wake-up, ~50..300 us on a Mini2440 UART or a pty. A USB adapter
  // needs its latency timer (FTDI: 16 ms by default; set 1 ms) added here.
  hal::Nanos os_latency = std::chrono::microseconds{300};
  // Extra attempts for idempotent requests (PING, READ, writes sent with Retry::kIdempotent)
  // after a timeout or a bad reply.
  int retries = 2;
  // What the master assumes of a servo it has not been told about: the factory settings.
  std::uint8_t default_status_return_level = 2;
  std::uint32_t default_return_delay_us = 500;
  // Wait for the transmit queue to drain before reading the reply. Required with a pin that
  // switches a line driver (it must not turn to RX before the last stop bit has left; forced
  // on then), and kept by default otherwise: a request sent right after a write that expects
  // no reply (the tick's SYNC_WRITE) would otherwise queue behind it, and its reply deadline,
  // counted from the send, would be short by that write's wire time.
  bool drain_before_rx = true;
};

struct BusStats {
  std::uint64_t packets_sent = 0;
  std::uint64_t bytes_sent = 0;
  std::uint64_t packets_received = 0;  // good replies
  std::uint64_t bytes_received = 0;    // everything read, echo included
  std::uint64_t timeouts = 0;
  std::uint64_t checksum_errors = 0;
  std::uint64_t wrong_ids = 0;
  std::uint64_t truncated = 0;
  std::uint64_t collisions = 0;
  std::uint64_t retries = 0;
  std::uint64_t refused = 0;
  std::uint64_t port_errors = 0;  // see Bus::last_port_error()
  // Status packets heard while waiting for the line to go quiet after a failed exchange:
  // replies that came after their deadline (each one would have been taken as the answer to
  // the next request without that wait). late_bytes: every byte heard there, noise included.
  std::uint64_t late = 0;
  std::uint64_t late_bytes = 0;
  // Status packets from the addressed ID with the wrong parameter count for the request
  // (skipped; the wait for the right one went on).
  std::uint64_t wrong_lengths = 0;
  // Waits for a quiet line (after a failed exchange, or after one that needed a retry).
  std::uint64_t quiet_waits = 0;
  // Bounded reads (read(id, address, out, not_after)) whose attempt failed and whose retry
  // (or the quiet wait before it) could not end by the limit: answered kNoTime, not finished.
  std::uint64_t retries_cut = 0;
};

// What the master has learnt of the link's reply timing (see the file comment).
struct LinkTiming {
  // Reply latency (end of the request's last byte -> start of the reply, less the servo's
  // return delay) over every unambiguous sample: median and 99th percentile (6 % buckets).
  hal::Nanos latency_median{0};
  hal::Nanos latency_p99{0};
  // The running estimate (RFC 6298's SRTT and RTTVAR) of that latency.
  hal::Nanos smoothed{0};
  hal::Nanos variation{0};
  // The longest latency seen lately (decaying by 1/256 a sample): a quiet wait lasts at least
  // this beyond the wire time, so a reply as late as recent ones cannot answer a later request.
  hal::Nanos ceiling{0};
  // What a deadline allows beyond the wire time and the return delay:
  // max(reply_margin + os_latency, smoothed + 4 variation), doubled per backoff step.
  hal::Nanos deadline_allowance{0};
  int backoff = 0;  // late replies heard since the last clean sample (each doubles the allowance)
  std::uint64_t samples = 0;       // unambiguous latency samples taken
  std::uint64_t late_samples = 0;  // of which from late replies heard in a quiet wait
};

// What the last echo check that failed heard (BusError::kCollision): how many of the packet's
// bytes came back by the deadline, and where the first one that differed was. `heard <
// sent` with no mismatch is an echo that came late (a loaded host pacing a pty, or a line
// driver that never turned round), not a corrupted one.
struct EchoFault {
  Instruction instruction = Instruction::kPing;
  std::size_t sent = 0;   // bytes of the packet
  std::size_t heard = 0;  // of them, heard back by the deadline
  // First byte heard back that was not the byte sent (0-based), or -1: all heard ones matched.
  int mismatch_at = -1;
  std::uint8_t sent_byte = 0;   // at mismatch_at
  std::uint8_t heard_byte = 0;  // at mismatch_at
  hal::Nanos waited{0};         // from the start of the send to the echo's deadline
};
struct ScanHit {
  std::uint8_t id;
  std::uint16_t model;
  std::uint8_t firmware;
  std::uint32_t baud;       // the port's rate when found
  ErrorBits error;          // the error bits of the reply
  bool model_read = false;  // Model Number and Firmware Version answered (else both 0)
};

class Bus {
 public:
  Bus(hal::SerialPort& port, hal::Clock& clock, hal::DirectionPin& pin, BusOptions options = {});

  // PING: replies at every status return level (unless broadcast).
  BusResult ping(std::uint8_t id);
  // Pings each ID; for each that answers, reads Model Number and Firmware Version.
  [[nodiscard]] std::vector<ScanHit> scan(std::span<const std::uint8_t> ids);
  // scan() at every AX rate the port accepts (kAxStandardBauds), then restores the baud.
  [[nodiscard]] std::vector<ScanHit> scan_all_bauds(std::span<const std::uint8_t> ids);

  // READ out.size() bytes from `address` into `out` (1..50 bytes).
  BusResult read(std::uint8_t id, std::uint8_t address, std::span<std::uint8_t> out);
  // The same, bounded in time: nothing of it runs past `not_after` on the bus's clock. An
  // attempt (the request and the whole of its reply deadline) is started only if it can end
  // by then, and a quiet wait still owed to an earlier failed exchange is listened out only up
  // to then. If the first attempt cannot start, the answer is kNoTime and nothing was sent
  // (what the control loop counts as "not read this tick"). If a retry cannot, the read was
  // not finished either: kNoTime too (counted in BusStats::retries_cut), never the failure of
  // the attempts made, which is the answer only when every attempt had its time. A quiet
  // wait cut short stays owed.
  BusResult read(std::uint8_t id, std::uint8_t address, std::span<std::uint8_t> out,
                 hal::Nanos not_after);
  // WRITE / REG_WRITE `data` at `address`. Sent once unless `retry` is Retry::kIdempotent.
  BusResult write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                  Retry retry = Retry::kNo);
  BusResult reg_write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                      Retry retry = Retry::kNo);
  BusResult action(std::uint8_t id = kBroadcastId);
  // Factory reset: afterwards the servo has ID 1 and factory settings (the master's
  // assumptions about `id` go back to the defaults).
  BusResult reset(std::uint8_t id);
  // One packet to all: each entry's data is `data_len` bytes from `address`. Never a reply.
  BusResult sync_write(std::uint8_t address, std::uint8_t data_len,
                       std::span<const SyncEntry> entries);

  // What the master assumes about a servo (it does not write the servo). A write through this
  // bus to register 16 or 5 updates them itself.
  void set_status_return_level(std::uint8_t id, std::uint8_t level);
  void set_return_delay(std::uint8_t id, std::uint32_t us);
  [[nodiscard]] std::uint8_t status_return_level(std::uint8_t id) const;
  [[nodiscard]] std::uint32_t return_delay_us(std::uint8_t id) const;

  // Goal guard: any WRITE / REG_WRITE / SYNC_WRITE putting Goal Position (30) of `id` outside
  // [min_units, max_units] is refused with kRefused before a byte is sent.
  void set_goal_limits(std::uint8_t id, std::uint16_t min_units, std::uint16_t max_units);
  void clear_goal_limits(std::uint8_t id);
  // Rate guard, beside it: a goal for `id` further from the last goal this bus sent to that
  // servo than `max_units_per_s` x the time since it went (capped at kRateGuardMaxSpan), plus
  // `slack_units`, is refused with kRefused before a byte is sent, whatever asked for it. The
  // first goal after this call is checked by the range guard alone and starts the record; a
  // broadcast goal counts for every servo. `max_units_per_s` 0: off (the default); at most
  // kMaxGoalRate. Integer arithmetic only (the board has no FPU).
  void set_goal_rate_limit(std::uint8_t id, std::uint32_t max_units_per_s,
                           std::uint16_t slack_units);
  static constexpr std::uint32_t kMaxGoalRate = 1'000'000;
  static constexpr hal::Nanos kRateGuardMaxSpan = std::chrono::seconds{10};

  // Whether a servo at `id` replies to `instruction` at its (assumed) status return level.
  [[nodiscard]] bool expects_reply(std::uint8_t id, Instruction instruction) const;
  // How long after starting to send `instruction_bytes` the master waits for a reply of
  // `reply_bytes` from `id` at the current baud: the floor, raised by what the master has
  // learnt of the link (see the file comment).
  [[nodiscard]] hal::Nanos reply_timeout(std::uint8_t id, std::size_t instruction_bytes,
                                         std::size_t reply_bytes) const;
  // The floor alone: wire time + return delay + reply_margin + os_latency.
  [[nodiscard]] hal::Nanos reply_floor(std::uint8_t id, std::size_t instruction_bytes,
                                       std::size_t reply_bytes) const;
  // The longest any deadline gets (the vendor SDK's fixed timeout is 34 ms).
  static constexpr hal::Nanos kMaxDeadline = std::chrono::milliseconds{50};
  // Doublings of the allowance after consecutive failed exchanges (x128 reaches the cap from
  // any margin of at least 0.4 ms).
  static constexpr int kMaxBackoff = 7;

  [[nodiscard]] LinkTiming link_timing() const;

  [[nodiscard]] const BusStats& stats() const { return stats_; }
  [[nodiscard]] const ParserStats& parser_stats() const { return parser_.stats(); }
  [[nodiscard]] hal::SerialError last_port_error() const { return last_port_error_; }
  // The last failed echo check (meaningful after a kCollision).
  [[nodiscard]] const EchoFault& last_echo_fault() const { return echo_fault_; }
  [[nodiscard]] const BusOptions& options() const { return options_; }
  [[nodiscard]] hal::SerialPort& port() { return port_; }

 private:
  struct ServoAssumptions {
    std::uint8_t status_return_level;
    std::uint32_t return_delay_us;
    bool guarded = false;
    std::uint16_t goal_min = 0;
    std::uint16_t goal_max = 1023;
    // The rate guard: units/s (0: off), slack, and the last goal sent and when.
    std::uint32_t rate_units_per_s = 0;
    std::uint16_t rate_slack = 0;
    bool goal_known = false;
    std::uint16_t last_goal = 0;
    hal::Nanos last_goal_at{0};
  };

  // Sends `packet`; if a reply is due, waits for it and copies its parameters to `out`
  // (which must then be exactly the reply's parameter count).
  // `not_after`: see read(id, address, out, not_after); kNoLimit for no bound.
  BusResult transact(const Packet& packet, std::span<std::uint8_t> out, bool idempotent,
                     hal::Nanos not_after = kNoLimit);
  static constexpr hal::Nanos kNoLimit = hal::Nanos::max();
  // One attempt. `may_sample`: no earlier attempt of this request can still be answered, so a
  // reply's latency is unambiguous (Karn's rule).
  BusResult transact_once(const Packet& packet, std::span<std::uint8_t> out, bool may_sample);
  // Before the next packet that expects a reply (or an echo): listen until the line has been
  // quiet for a deadline. Not quiet by `cut`: kNoTime, and the wait stays owed.
  BusResult quiet_wait(hal::Nanos cut = kNoLimit);
  // A reply (or its absence) from the last exchange may still be on its way.
  // `sampleable`: a late reply heard then can only be to that request (a latency sample).
  // `at_least`: the shortest quiet span to wait for (else a deadline).
  void arm_quiet(std::uint8_t id, std::size_t request_bytes, std::size_t reply_params,
                 hal::Nanos send_end, bool sampleable, hal::Nanos at_least);
  void add_sample(hal::Nanos latency, bool late);
  // max(reply_margin + os_latency, srtt + 4 rttvar) << backoff: kept in allowance_, made again
  // whenever the estimate or the backoff changes (not per deadline).
  void update_allowance();
  [[nodiscard]] hal::Nanos allowance() const { return allowance_; }
  // The deadline's length beyond `base` (wire times and return delay): the floor's margins or
  // the learnt allowance, capped (see reply_timeout()).
  [[nodiscard]] hal::Nanos deadline_from(hal::Nanos base) const {
    const hal::Nanos floor = base + margins_;
    return std::max(floor, std::min(base + allowance_, kMaxDeadline));
  }
  BusResult send(const Packet& packet);
  // hal::wire_time(bytes, port_.baud()), from a table made once per rate.
  [[nodiscard]] hal::Nanos wire(std::size_t bytes) const;
  // The table for the port's current rate (one port_.baud() call): index 0..kMaxPacketSize.
  const std::array<hal::Nanos, kMaxPacketSize + 1>& wire_table() const;
  void make_wire_table(std::uint32_t baud) const;
  // Verifies the echo of `packet`, then returns any bytes after it in rx_[0..*extra).
  BusResult consume_echo(const Packet& packet, hal::Nanos sent_at, hal::Nanos deadline,
                         std::size_t& extra);
  BusResult port_failure(hal::SerialError e);
  // Both goal guards for a write of `data` at `address` to `id` at time `now`.
  [[nodiscard]] bool goal_allowed(std::uint8_t id, std::uint8_t address,
                                  std::span<const std::uint8_t> data, hal::Nanos now) const;
  // After the write went: the goal it carried (if any) is the rate guard's new reference.
  void note_goal(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                 hal::Nanos now);
  BusResult write_like(Instruction instruction, std::uint8_t id, std::uint8_t address,
                       std::span<const std::uint8_t> data, Retry retry);
  void note_written(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data);
  BusResult refuse();
  BusResult no_time_to_retry();

  hal::SerialPort& port_;
  hal::Clock& clock_;
  hal::DirectionPin& pin_;
  BusOptions options_;
  BusStats stats_{};
  StatusParser parser_{};
  hal::SerialError last_port_error_ = hal::SerialError::kNotOpen;
  EchoFault echo_fault_{};
  std::array<ServoAssumptions, kMaxId + 1> servos_{};
  std::array<std::uint8_t, kMaxPacketSize> rx_{};
  Packet tx_{};  // the request being sent (encoded in place: no packet copied per request)
  // Wire time of 0..kMaxPacketSize bytes at wire_baud_ (0: not made yet).
  mutable std::array<hal::Nanos, kMaxPacketSize + 1> wire_{};
  mutable std::uint32_t wire_baud_ = 0;

  // RFC 6298 estimator of the latency beyond the return delay, in nanoseconds.
  bool estimated_ = false;
  std::int64_t srtt_ = 0;
  std::int64_t rttvar_ = 0;
  std::int64_t ceiling_ = 0;
  int backoff_ = 0;
  hal::Nanos margins_{0};    // options_.reply_margin + options_.os_latency
  hal::Nanos allowance_{0};  // see update_allowance()
  std::uint64_t late_samples_ = 0;
  LatencyHistogram histogram_{};
  hal::Nanos last_send_end_{0};
  bool switches_ = true;  // pin_.switches_direction(), asked once

  // The pending quiet wait: set by a failed (or retried) exchange, done before the next send.
  struct Quiet {
    bool pending = false;
    bool sampleable = false;
    hal::Nanos since{0};     // when the exchange gave up (or ended)
    hal::Nanos send_end{0};  // end of the last request's last byte
    hal::Nanos at_least{0};
    std::uint8_t id = 0;  // what a late answer to it looks like
    std::size_t request_bytes = 0;
    std::size_t reply_params = 0;
  } quiet_{};
};

}  // namespace snake3::dxl
