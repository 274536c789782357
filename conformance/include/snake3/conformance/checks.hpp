#pragma once
// The conformance checks of a chain of AX-12s (or anything that claims to be one) over any
// hal::SerialPort + hal::Clock: a TTY and the wall clock (`snake3 conformance --port`), the
// in-process virtual bus on simulated time (`--sim`), a dxl-sim pty. docs/conformance.md lists
// every check, what it sends, what it expects and the tolerance of each timing figure.
//
// Two kinds of check:
//  - byte-level (framing, checksums, parameters, error bits, echo, silence where the protocol
//    says none replies): judged on the bytes alone, on the first attempt. A reply is waited for
//    up to Options::reply_wait (100 ms by default), far beyond any return delay (508 us at
//    most) or a USB adapter's latency timer (16 ms), so a slow host never turns into a
//    byte-level failure.
//  - timing (the return delay kept against register 5, the reply's inter-byte gaps): the
//    smallest of Options::timing_samples figures (up to five rounds of them while the figure
//    cannot be judged) against a stated tolerance. A reply earlier than the register allows is a
//    FAIL on any host (a host only ever adds latency); a figure whose samples spread wider than
//    the tolerance, or above the tolerance on a host that wakes late, is a SKIP saying "host
//    too slow to judge" with the figures; above the tolerance on a quiet host, a FAIL.
//
// Safe by default: PING, READ, writes of RAM registers that are restored and read back (LED),
// packets a servo must refuse (bad checksum, unknown instruction, out-of-range value). Nothing
// moves a servo and torque is never written. With Options::destructive also EEPROM: an ID, a
// baud and the angle limits changed, checked and restored (read back), and a RESET (the servo
// found again at ID 1, 1 Mbps, factory settings, then its ID, baud and every EEPROM value put
// back and read back); or the check says exactly what is left changed.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "snake3/hal/clock.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::conformance {

enum class Outcome : std::uint8_t { kPass, kFail, kSkip };
[[nodiscard]] std::string_view to_string(Outcome o);

// A measured figure and what it is judged against ("return delay", 21.0, "us").
struct Figure {
  std::string name;
  double value = 0.0;
  std::string unit;
};

struct CheckResult {
  std::string name;  // "id 3: return delay kept", "broadcast READ: no reply"
  Outcome outcome = Outcome::kPass;
  bool timing = false;  // a timing check (else byte-level)
  std::string detail;   // why it failed or was skipped; what was measured
  // The exchange that decided the outcome (on FAIL: what was sent and what came back).
  std::vector<std::uint8_t> sent;
  std::vector<std::uint8_t> received;
  std::vector<Figure> figures;
};

struct Options {
  std::vector<std::uint8_t> ids;  // looked for with PING (the command's --ids / --id)
  bool echo = false;              // the adapter hears its own bytes
  bool destructive = false;       // EEPROM writes (ID, baud, angle limits), RESET; restored
  // The longest a byte-level check waits for a reply, and listens for silence.
  hal::Nanos reply_wait = std::chrono::milliseconds{100};
  // How long the search for servos waits for each PING's reply (two passes over the IDs).
  hal::Nanos discovery_wait = std::chrono::milliseconds{3};
  // Latency the link adds to every reply beyond the OS's (a USB adapter's latency timer:
  // hal::PortInfo::extra_latency), added to the timing tolerances.
  hal::Nanos link_latency{0};
  // The OS's share of a reply's latency (the driver's BusOptions::os_latency).
  hal::Nanos os_latency = std::chrono::microseconds{300};
  int timing_samples = 20;   // exchanges per timing figure
  int repeated_reads = 100;  // READs of the "every reply well formed" check
  // Baud rates the port can be set to (for the destructive baud check); empty: the AX-12's
  // standard rates are tried in order and the first the port accepts is used.
  std::vector<std::uint32_t> bauds;
  // Called with each result as it is made (the command prints it at once).
  std::function<void(const CheckResult&)> on_result;
};

struct Report {
  std::vector<std::uint8_t> found;  // IDs that answered PING
  std::vector<CheckResult> checks;
  std::uint32_t baud = 0;
  // How late this host wakes from a sleep (median of 20; 0 on simulated time): above 100 us a
  // late timing figure is reported as "host too slow to judge", not as a FAIL.
  hal::Nanos host_wake{0};
  std::string port_error;  // the port failed mid-run (then the run stopped)
  [[nodiscard]] std::size_t count(Outcome o) const;
};

// Pings Options::ids, then runs every check that applies to what answered. The port must be
// open at the chain's rate. Never throws; leaves the port at the rate it found.
[[nodiscard]] Report run_checks(hal::SerialPort& port, hal::Clock& clock, const Options& options);

}  // namespace snake3::conformance
