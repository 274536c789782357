#pragma once
// The logic of the maintenance commands (set-id, set-baud, calibrate --write) on a bus master,
// apart from their flags, so tests run it against the in-process virtual chain and then look at
// the chain itself.
//
// Replies get lost (noise, a loaded host): a lone PING without a reply proves nothing. An ID is
// "present" when one of kPresencePings PINGs (each with the bus's retries) is answered, and
// "free" only when none is. Writes that are harmless to repeat (the same value to the same
// address) go with Retry::kIdempotent, and a write whose reply is lost is judged by reading or
// pinging afterwards, never by its reply alone.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "snake3/core/result.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::app {

// PINGs before an ID counts as free: at 50 % reply loss and 2 retries a present servo stays
// unheard with probability 0.5^(8 x 3), about 6e-8.
inline constexpr int kPresencePings = 8;

// True at the first of up to `pings` PINGs that `id` answers.
[[nodiscard]] bool answers(dxl::Bus& bus, std::uint8_t id, int pings = kPresencePings);

// What a maintenance command ends with: its exit code and the lines to print (on stdout when
// the code is 0, as errors otherwise).
struct Outcome {
  int exit_code = 0;
  std::vector<std::string> lines;
};

// One register of one servo set to `value` and read back (torque off before an EEPROM write,
// for example); true when the read-back value is `value`.
[[nodiscard]] bool write_byte_verified(dxl::Bus& bus, std::uint8_t id, std::uint8_t address,
                                       std::uint8_t value);

// Servo `from` becomes ID `to`. `to` must be free and `from` present first (else nothing is
// written, exit 5); afterwards the servo must answer at `to` and nothing at `from` (else exit
// 3 saying where it answers). Never writes an ID that another servo answers at.
[[nodiscard]] Outcome set_servo_id(dxl::Bus& bus, std::uint8_t from, std::uint8_t to);

// Every servo of `ids` moves from the port's rate `from_bps` to `to_bps` (with the AX register
// value `reg`), the port with them. Each must answer at `from_bps` first (else nothing is
// written, exit 5) and at `to_bps` afterwards; a servo found still at `from_bps` is written
// again. On failure (exit 3) the lines say which servos answer at which rate and how to
// recover; the port is left at `to_bps`.
[[nodiscard]] Outcome set_chain_baud(dxl::Bus& bus, hal::SerialPort& port,
                                     std::span<const std::uint8_t> ids, std::uint32_t from_bps,
                                     std::uint32_t to_bps, std::uint8_t reg);

// Looks for `ids` at every AX-12 rate `rates` lists and moves every servo found to `to_bps`
// (register `reg`); exit 0 when each one found answers at `to_bps` afterwards (the lines say
// which were found where, and which of `ids` were not found at all: exit 3).
[[nodiscard]] Outcome recover_chain_baud(dxl::Bus& bus, hal::SerialPort& port,
                                         std::span<const std::uint8_t> ids,
                                         std::span<const std::uint32_t> rates, std::uint32_t to_bps,
                                         std::uint8_t reg);

// The configuration text with each servo's `offset:` set, everything else (comments, order,
// spacing) kept. Servo entries are the items of the top-level `servos:` list, flow style
// (`- {id: 1, offset: 0, direction: 1}`) or block style (`- id: 1` then `offset: 0`). An error
// names an ID without an entry or an entry without an `offset:` key.
struct ServoOffset {
  int id;
  int offset;
};
[[nodiscard]] Result<std::string, std::string> with_servo_offsets(
    std::string_view yaml, std::span<const ServoOffset> offsets);

}  // namespace snake3::app
