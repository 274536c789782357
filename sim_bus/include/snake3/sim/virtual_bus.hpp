#pragma once
// The in-process virtual bus: a hal::SerialPort joined to a simulated AX-12 chain on a SimClock.
// The caller runs the control loop: every SimClock::sleep_until and every blocking
// port().read(buf, deadline) advances simulated time (to the arrival of the next reply byte, or
// to the deadline) and steps the servos to that time. Writes take wire time (10 bit times a byte
// at the port's baud); drain_output() waits for them. Runs as fast as the CPU allows; the same
// config and seed give the same run.
#include <cstdint>
#include <memory>

#include "snake3/hal/serial_port.hpp"
#include "snake3/sim/chain.hpp"
#include "snake3/sim/chain_config.hpp"
#include "snake3/sim/sim_clock.hpp"

namespace snake3::sim {

class VirtualPort final : public hal::SerialPort {
 public:
  VirtualPort(Chain& chain, SimClock& clock) : chain_(chain), clock_(clock) {}

  // Any path is accepted ("sim:", "/dev/ttyS0"): the port is the simulated bus. Fails with
  // kOpenFailed once the bus has vanished.
  hal::SerialStatus open(std::string_view path, std::uint32_t baud) override;
  void close() override { open_ = false; }
  [[nodiscard]] bool is_open() const override { return open_; }
  hal::SerialStatus set_baud(std::uint32_t baud) override;
  [[nodiscard]] std::uint32_t baud() const override { return chain_.bus_baud(); }
  hal::SerialCount write(std::span<const std::uint8_t> bytes) override;
  hal::SerialCount read(std::span<std::uint8_t> buf, hal::Nanos deadline) override;
  hal::SerialStatus flush_input() override;
  hal::SerialStatus drain_output() override;

  // When the last byte written so far leaves the wire.
  [[nodiscard]] hal::Nanos tx_busy_until() const { return tx_free_; }

 private:
  Chain& chain_;
  SimClock& clock_;
  bool open_ = false;
  hal::Nanos tx_free_{0};
};

class VirtualBus {
 public:
  explicit VirtualBus(const ChainConfig& cfg);
  VirtualBus(const VirtualBus&) = delete;
  VirtualBus& operator=(const VirtualBus&) = delete;

  [[nodiscard]] hal::SerialPort& port() { return port_; }
  [[nodiscard]] VirtualPort& virtual_port() { return port_; }
  [[nodiscard]] SimClock& clock() { return clock_; }
  [[nodiscard]] Chain& chain() { return chain_; }
  // The servo that now has this ID (IDs change with WRITE and RESET); nullptr if none.
  // Settled to the clock's time first.
  [[nodiscard]] Ax12Servo* servo(std::uint8_t id) {
    chain_.settle();
    return chain_.find(id);
  }
  // Not owned; nullptr restores the simple model.
  void set_load_model(LoadModel* m) { chain_.set_load_model(m); }

  void power_cycle() { chain_.power_cycle(); }

  // Fault calls (the in-process twins of dxl-sim's flags). Times are simulated.
  void drop_replies(double p) { chain_.set_drop_probability(p); }
  void corrupt_replies(double p) { chain_.set_corrupt_probability(p); }
  void delay_replies(hal::Nanos d) { chain_.set_reply_delay(d); }
  void silence(std::uint8_t id, hal::Nanos at) { chain_.silence_at(id, at); }
  void raise_alarm(std::uint8_t id, AlarmKind kind, hal::Nanos at) {
    chain_.alarm_at(id, kind, at);
  }
  void stick(std::uint8_t id, hal::Nanos at) { chain_.stick_at(id, at); }
  void torque_off(std::uint8_t id, hal::Nanos at) { chain_.torque_off_at(id, at); }
  void brownout(std::uint8_t id, hal::Nanos at) { chain_.brownout_at(id, at); }
  void vanish(hal::Nanos at) { chain_.vanish_at(at); }

 private:
  SimClock clock_;
  Chain chain_;
  VirtualPort port_;
};

}  // namespace snake3::sim
