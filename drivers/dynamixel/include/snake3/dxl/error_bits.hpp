#pragma once
// The status packet's error byte, decoded into its seven named bits (all of them, never only
// the first). Source: docs/protocol.md, "Error byte".
#include <cstdint>
#include <string>

namespace snake3::dxl {

struct ErrorBits {
  std::uint8_t raw = 0;

  static constexpr std::uint8_t kInputVoltage = 1U << 0U;
  static constexpr std::uint8_t kAngleLimit = 1U << 1U;  // goal written outside CW..CCW limits
  static constexpr std::uint8_t kOverheating = 1U << 2U;
  static constexpr std::uint8_t kRange = 1U << 3U;  // value or address out of range
  static constexpr std::uint8_t kChecksum = 1U << 4U;
  static constexpr std::uint8_t kOverload = 1U << 5U;
  static constexpr std::uint8_t kInstruction = 1U << 6U;  // undefined, or ACTION with none held
  static constexpr std::uint8_t kUndefined = 1U << 7U;    // always 0 on a healthy servo

  [[nodiscard]] constexpr bool any() const { return raw != 0; }
  [[nodiscard]] constexpr bool input_voltage() const { return (raw & kInputVoltage) != 0; }
  [[nodiscard]] constexpr bool angle_limit() const { return (raw & kAngleLimit) != 0; }
  [[nodiscard]] constexpr bool overheating() const { return (raw & kOverheating) != 0; }
  [[nodiscard]] constexpr bool range() const { return (raw & kRange) != 0; }
  [[nodiscard]] constexpr bool checksum() const { return (raw & kChecksum) != 0; }
  [[nodiscard]] constexpr bool overload() const { return (raw & kOverload) != 0; }
  [[nodiscard]] constexpr bool instruction() const { return (raw & kInstruction) != 0; }
  [[nodiscard]] constexpr bool undefined_bit() const { return (raw & kUndefined) != 0; }

  // Every set bit, lowest first, joined by ", " ("overheating, overload"); "none" when clear.
  [[nodiscard]] std::string to_string() const;

  friend constexpr bool operator==(ErrorBits, ErrorBits) = default;
};

}  // namespace snake3::dxl
