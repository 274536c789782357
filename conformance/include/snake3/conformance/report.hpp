#pragma once
// The conformance report: one line per check for a terminal, and the same as JSON for a lab
// that keeps its servos' reports (docs/conformance.md gives both formats).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "snake3/conformance/checks.hpp"

namespace snake3::conformance {

// "FF FF 01 02 00 FC" (empty: "").
[[nodiscard]] std::string hex(std::span<const std::uint8_t> bytes);

// "PASS  name: detail" / "FAIL  name: detail  sent [..] received [..]  (figures)" / "SKIP  name:
// why  (figures)".
[[nodiscard]] std::string format_line(const CheckResult& r);

// The report as one JSON object: {"port", "baud", "found", "summary", "checks": [{"check",
// "outcome", "kind", "detail", "sent", "received", "figures": [{"name", "value", "unit"}]}]}.
// Written by hand (the board's build has no JSON library): strings escaped per RFC 8259.
[[nodiscard]] std::string to_json(const Report& report, std::string_view port);

// A JSON string literal of `s`, quotes included.
[[nodiscard]] std::string json_string(std::string_view s);

}  // namespace snake3::conformance
