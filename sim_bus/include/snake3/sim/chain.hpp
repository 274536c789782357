#pragma once
// The bus as the servos see it: bytes from the master arrive at known times, the servos decode
// and execute them, and their replies leave at known times. Shared by the in-process port
// (VirtualBus, on a SimClock) and the dxl-sim daemon (on CLOCK_MONOTONIC), so both transports
// have exactly the same servo behaviour and faults.
//
// Timing model: a master byte is "received" at the end of its stop bit (the port computes that
// from the bus baud, 10 bit times a byte). A reply starts response_latency() after the last
// byte of its instruction (+ the delay fault) and its k-th byte is at the master 10·(k+1) bit
// times later. With wire_timing off (dxl-sim default) replies are immediate and whole.
// Replies that overlap on the wire (two servos answering at once) collide: overlapping bytes
// are ANDed, as an open-collector-like TTL line would mangle them.
// A servo whose baud register gives a rate more than 3 % from the bus baud hears nothing and so
// never answers (the rate mismatch makes its UART see framing garbage).
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "snake3/sim/ax12_servo.hpp"
#include "snake3/sim/chain_config.hpp"
#include "snake3/sim/load_model.hpp"
#include "snake3/sim/packet.hpp"

namespace snake3::sim {

struct TimedByte {
  hal::Nanos t{0};
  std::uint8_t b = 0;
};

// A packet seen on the bus, for logs (the library never prints: dxl-sim logs these).
struct PacketEvent {
  hal::Nanos t{0};
  bool from_master = true;
  std::span<const std::uint8_t> bytes;
  std::string_view note;  // "", "dropped (fault)", "corrupted (fault)", "collision", ...
};

// Deterministic pseudo-random numbers (splitmix64): the same seed gives the same run on every
// platform, unlike std:: distributions.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t s_;
};

class Chain {
 public:
  using PacketObserver = std::function<void(const PacketEvent&)>;
  static constexpr hal::Nanos kMaxMotionStep = std::chrono::milliseconds(5);
  static constexpr hal::Nanos kLazyMotion = std::chrono::milliseconds(1);

  explicit Chain(const ChainConfig& cfg);

  // Servos, by current ID (IDs change with WRITE(3) and RESET).
  [[nodiscard]] Ax12Servo* find(std::uint8_t id);
  [[nodiscard]] std::span<Ax12Servo> servos() {
    settle();
    return servos_;
  }
  [[nodiscard]] std::span<const Ax12Servo> servos() const { return servos_; }

  // Every servo powered off and on (EEPROM kept, RAM to power-on values).
  void power_cycle();
  // Every servo replaced by a new one as the chain's config describes it (a test's fresh
  // start). Time, timed faults still to come and the fault draws carry on; faults already
  // applied to the old servos go with them.
  void refit_servos();

  // The load model (not owned; nullptr restores the built-in SimpleLoadModel).
  void set_load_model(LoadModel* m) { load_model_ = m != nullptr ? m : &simple_; }

  void set_bus_baud(std::uint32_t bps) { bus_baud_ = bps; }
  [[nodiscard]] std::uint32_t bus_baud() const { return bus_baud_; }
  void set_wire_timing(bool on) { wire_timing_ = on; }
  [[nodiscard]] bool echo() const { return echo_; }
  void set_echo(bool on) { echo_ = on; }

  // A byte from the master fully on the wire at time t (non-decreasing). Queued; processed by
  // advance_to(). With echo on, the master also hears it back at t.
  void push_input(std::uint8_t byte, hal::Nanos t);
  // Processes every input byte and fault due by t, steps motion and loads to t.
  void advance_to(hal::Nanos t);
  [[nodiscard]] hal::Nanos now() const { return now_; }
  // Steps motion, loads and alarms exactly to now() (advance_to() may leave them up to
  // kLazyMotion behind between packets). servos() settles; find() does not (VirtualBus::servo
  // does).
  void settle();
  // The earliest time something will happen on its own: a pending input byte, a reply byte
  // reaching the master, a timed fault. None when the chain is idle.
  [[nodiscard]] std::optional<hal::Nanos> next_event() const;
  // next_event() without the output bytes: a pending input byte or a timed fault.
  [[nodiscard]] std::optional<hal::Nanos> next_input_or_fault() const;

  // Reply (and echo) bytes at the master by time t: pop up to out.size() of them.
  std::size_t pop_output(hal::Nanos t, std::span<std::uint8_t> out);
  void discard_output(hal::Nanos t);
  [[nodiscard]] std::optional<hal::Nanos> next_output_time() const;
  // Time of the last byte of the burst at the head of the output: the bytes that follow the
  // first one back to back (each at most `gap` after the one before). A reply packet is one
  // burst; dxl-sim hands a burst to the pty in one write once its last byte has "arrived".
  [[nodiscard]] std::optional<hal::Nanos> output_burst_end(hal::Nanos gap) const;
  [[nodiscard]] std::size_t pending_output() const { return out_.size(); }

  // Faults (deterministic: probabilities draw from the seeded Rng in bus order).
  void set_drop_probability(double p) { faults_.drop_probability = p; }
  void set_corrupt_probability(double p) { faults_.corrupt_probability = p; }
  void set_corrupt_reply_probability(double p) { faults_.corrupt_reply_probability = p; }
  void set_reply_delay(hal::Nanos d) { faults_.reply_delay = d; }
  void silence_at(std::uint8_t id, hal::Nanos at);
  void stick_at(std::uint8_t id, hal::Nanos at);
  void alarm_at(std::uint8_t id, AlarmKind kind, hal::Nanos at);
  void torque_off_at(std::uint8_t id, hal::Nanos at);  // FaultConfig::torque_off
  void brownout_at(std::uint8_t id, hal::Nanos at);    // FaultConfig::brownout
  void vanish_at(hal::Nanos at) { vanish_at_ = at; }
  [[nodiscard]] bool vanished(hal::Nanos t) const { return vanish_at_ && t >= *vanish_at_; }
  [[nodiscard]] std::optional<hal::Nanos> vanish_time() const { return vanish_at_; }

  void set_packet_observer(PacketObserver o) { observer_ = std::move(o); }

  // Counters for tests and the daemon's summary.
  struct Stats {
    std::uint64_t packets_in = 0, replies = 0, dropped = 0, corrupted_bytes = 0, collisions = 0,
                  unheard = 0, bad_checksums = 0;
  };
  [[nodiscard]] const Stats& stats() const { return stats_; }

 private:
  struct TimedEvent {
    hal::Nanos at{0};
    enum class Kind { kSilent, kStuck, kAlarm, kTorqueOff, kBrownout } kind = Kind::kSilent;
    std::uint8_t id = 0;
    AlarmKind alarm = AlarmKind::kOverload;
  };
  void step_motion(hal::Nanos t);
  void motion_piece(hal::Nanos t);
  void handle_packet(const Instruction& pkt, hal::Nanos t);
  void schedule_reply(const Reply& r, hal::Nanos t_end, double bad_checksum);
  void insert_output(TimedByte tb, hal::Nanos byte_time);
  void apply_event(const TimedEvent& e);
  void add_event(TimedEvent e);

  std::vector<ServoConfig> servo_configs_;
  ServoOptions servo_options_;
  std::vector<Ax12Servo> servos_;
  std::vector<double> bad_checksum_;  // per servo: FaultConfig::bad_checksum's probability
  SimpleLoadModel simple_;
  LoadModel* load_model_ = &simple_;
  std::vector<JointState> joints_;
  std::vector<double> loads_, imposed_;

  InstructionDecoder decoder_;
  std::deque<TimedByte> in_;
  std::deque<TimedByte> out_;
  std::vector<TimedEvent> events_;  // sorted by time, consumed from the front
  std::size_t next_event_ = 0;

  std::uint32_t bus_baud_;
  bool echo_;
  bool wire_timing_;
  FaultConfig faults_;
  std::optional<hal::Nanos> vanish_at_;
  Rng rng_;
  hal::Nanos now_{0};
  hal::Nanos motion_t_{0};
  PacketObserver observer_;
  Stats stats_;
};

}  // namespace snake3::sim
