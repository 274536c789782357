#pragma once
// The description of a simulated chain: which servos, their initial registers, the faults, the
// seed. Built from flags (dxl-sim) or from a YAML file:
//
//   seed: 7
//   bus_baud: 1000000          # bps the master uses (in-process: the port's set_baud wins)
//   echo: false                # TX/RX-tied wiring: the master hears its own bytes
//   wire_timing: true          # in-process default; dxl-sim default false (--wire-timing)
//   ids: 1-8                   # and/or a servos list
//   defaults: {return_delay_time: 0, status_return_level: 1}   # register name or address
//   servos:
//     - {id: 3, registers: {present_position: 300, baud_rate: 34}}
//   faults:
//     drop: 0.01               # probability a reply is lost
//     corrupt: 0.001           # probability a reply byte has a bit flipped
//     delay_us: 0              # extra delay before every reply
//     silent: [{id: 3, at: 2.5}]            # s of simulated (dxl-sim: real) time
//     stuck:  [{id: 4, at: 1.0}]
//     alarm:  [{id: 2, kind: overload, at: 0.5}]   # overload | overheat | voltage
//     torque_off: [{id: 5, at: 3.0}]        # Torque Enable 0, as another program would write
//     brownout:   [{id: 6, at: 3.0}]        # RAM back to its power-on values, EEPROM kept
//     vanish_at: 10.0          # the bus disappears (the pty closes)
//     # Servos that break Protocol 1.0 (what `snake3 conformance` must catch):
//     ignore_return_delay: [3]                   # answer at once, whatever register 5 says
//     answer_broadcast: [2]                      # reply to broadcast instructions too
//     bad_checksum: [{id: 4, probability: 0.05}]  # a reply's checksum wrong now and then
//     worn_eeprom: [{id: 2, address: 5}]          # an EEPROM cell a WRITE no longer changes
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "snake3/core/result.hpp"
#include "snake3/hal/clock.hpp"
#include "snake3/sim/ax12_servo.hpp"

namespace snake3::sim {

struct TimedFault {
  std::uint8_t id = 0;
  hal::Nanos at{0};
};
struct AlarmFault {
  std::uint8_t id = 0;
  AlarmKind kind = AlarmKind::kOverload;
  hal::Nanos at{0};
};

// A servo whose replies carry a wrong checksum byte with `probability` each.
struct BadChecksumFault {
  std::uint8_t id = 0;
  double probability = 0.0;
};

// An EEPROM cell of a servo that a WRITE no longer changes (worn out, or a clone that does not
// store it): the write is acknowledged as usual and the cell keeps its value. The servo's own
// RESET still puts the factory value there.
struct WornEepromFault {
  std::uint8_t id = 0;
  std::uint8_t address = 0;
};

struct FaultConfig {
  double drop_probability = 0.0;
  double corrupt_probability = 0.0;  // per reply BYTE: a bit of it flipped
  // Per reply: one bit of one of its bytes (chosen evenly) flipped. "1 % of the replies
  // corrupted" is this at 0.01; corrupt_probability 0.01 garbles about 11 % of 12-byte replies.
  double corrupt_reply_probability = 0.0;
  hal::Nanos reply_delay{0};
  std::vector<TimedFault> silent;
  std::vector<TimedFault> stuck;
  std::vector<AlarmFault> alarms;
  // Torque Enable written 0 at `at`, as if another program on the bus had (the servo goes limp;
  // a later write of Torque Enable 1 by the master turns it back on).
  std::vector<TimedFault> torque_off;
  // A supply dip that resets the servo at `at`: Ax12Servo::power_cycle() (torque off, goal =
  // present, every RAM register back to its power-on value, EEPROM kept).
  std::vector<TimedFault> brownout;
  std::optional<hal::Nanos> vanish_at;
  // Protocol violations, each bound to the servo with that ID at start (they follow it when
  // its ID is written): replies with no return delay (the minimum latency, whatever register 5
  // holds), replies to broadcast packets, replies whose checksum is wrong now and then.
  std::vector<std::uint8_t> ignore_return_delay;
  std::vector<std::uint8_t> answer_broadcast;
  std::vector<BadChecksumFault> bad_checksum;
  std::vector<WornEepromFault> worn_eeprom;
};

struct ServoConfig {
  std::uint8_t id = 1;
  // (address, value) applied in address order after power-on, bypassing access rights.
  std::vector<std::pair<std::uint8_t, std::uint16_t>> registers;
};

struct ChainConfig {
  std::vector<ServoConfig> servos;
  std::uint32_t bus_baud = 1'000'000;
  bool echo = false;
  bool wire_timing = true;
  std::uint64_t seed = 1;
  ServoOptions servo_options{};
  FaultConfig faults;

  // Factory-default servos with these IDs.
  [[nodiscard]] static ChainConfig with_ids(const std::vector<int>& ids);
};

// "1-8", "1,3,5-7" -> sorted unique IDs in 0..253; empty on a malformed list.
[[nodiscard]] std::optional<std::vector<int>> parse_ids(std::string_view s);
// "overload" | "overheat" | "voltage".
[[nodiscard]] std::optional<AlarmKind> parse_alarm_kind(std::string_view s);

// Errors name the file, the line and the key.
[[nodiscard]] Result<ChainConfig, std::string> load_chain_config(const std::string& path);
[[nodiscard]] Result<ChainConfig, std::string> parse_chain_config(const std::string& yaml_text,
                                                                  const std::string& origin);

}  // namespace snake3::sim
