#pragma once
// The conformance vectors of docs/protocol.md as a table, and the checks that
// use them: the encoder and the parser byte for byte (no I/O), and a run over any
// hal::SerialPort + hal::Clock pair: this suite's scripted golden servo, the in-process virtual
// bus of sim_bus, a dxl-sim pty, or a real chain (label hil).
//
// The run sends each vector's request through dxl::Bus and records the bytes that cross the
// port: what was written must equal the vector's instruction exactly; what came back must
// equal its reply exactly (or, with exact_values off, agree in ID, LEN and error byte: a real
// servo's temperature is not the manual's 32 degC). A vector without a reply must meet silence.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "snake3/dxl/bus.hpp"
#include "snake3/hal/clock.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::conformance {

using Bytes = std::vector<std::uint8_t>;

// What running a vector does to a servo, so a run on hardware can leave the harmful ones out.
enum class Effect : std::uint8_t {
  kNone,    // PING, READ
  kMotion,  // moves servos (goal writes)
  kEeprom,  // changes EEPROM or identity: ID, reset, limits, return delay, status level, lock
};

enum class ReplyCheck : std::uint8_t {
  kExact,      // the reply column, byte for byte
  kSilence,    // "none": nothing may come back
  kAnyEmpty,   // the manual gives no reply: an empty status from the addressed ID
  kParseOnly,  // a status-only vector (no instruction): for the parser check
};

struct Vector {
  std::string_view name;
  Bytes instruction;  // empty for kParseOnly
  Bytes reply;
  ReplyCheck check;
  Effect effect;
  // For "lock": a second request whose reply proves the first took effect.
  Bytes followup_instruction{};
  Bytes followup_reply{};
};

// Every vector of the reference file, in its order.
[[nodiscard]] const std::vector<Vector>& vectors();

// Builds each instruction with the dxl encoder; one message per mismatch (empty = all pass).
[[nodiscard]] std::vector<std::string> check_encoder();
// Feeds each reply to the status parser; checks ID, error byte and parameters.
[[nodiscard]] std::vector<std::string> check_parser();

struct RunOptions {
  bool exact_values = true;  // compare reply bytes exactly (false for a real servo)
  bool allow_motion = false;
  bool allow_eeprom = false;
  bool echo = false;  // the port hears its own bytes
  std::uint32_t baud = 1'000'000;
  // The driver's allowance past the computed reply time (BusOptions::reply_margin): the
  // factory 200 us, more where both ends are emulated (a pty between two qemu processes).
  hal::Nanos reply_margin = dxl::BusOptions{}.reply_margin;
  // Called before each vector that is run (e.g. to recreate a fresh simulated chain).
  std::function<void(const Vector&)> before_vector;
};

struct RunReport {
  std::vector<std::string> failures;
  std::vector<std::string_view> ran;
  std::vector<std::string_view> skipped;
};

// Runs every vector allowed by `options` over an open `port`.
[[nodiscard]] RunReport run_on_port(hal::SerialPort& port, hal::Clock& clock,
                                    const RunOptions& options);

// A golden servo for the scripted port: the reply the vectors say a servo gives to
// `instruction` (empty when none, or when the request is not one of the vectors).
[[nodiscard]] Bytes golden_reply(std::span<const std::uint8_t> instruction);

}  // namespace snake3::conformance
