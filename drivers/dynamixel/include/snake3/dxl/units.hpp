#pragma once
// AX-12 unit conversions: the one place raw register units meet SI.
// Source: docs/protocol.md, "Units" and "Timing".
//
// Sign convention: positive angles and speeds are counter-clockwise (CCW), the direction in
// which Present Position grows; bit 10 of Present Speed / Present Load set means CW, so it is
// decoded as negative.
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>

namespace snake3::dxl {

// Position: 0..1023 over 0..300 degrees (the e-manual's 1023 / 300 deg, about 0.29 deg a unit).
inline constexpr double kPositionRangeRad = 300.0 * std::numbers::pi / 180.0;
inline constexpr double kUnitsPerRad = 1023.0 / kPositionRangeRad;  // ~195.37 units/rad
inline constexpr std::uint16_t kCenterPosition = 512;               // 150 deg = 0 rad
inline constexpr std::uint16_t kMaxPosition = 1023;

// Speed: 0.111 rpm a unit (Moving Speed and the magnitude of Present Speed).
inline constexpr double kRpmPerSpeedUnit = 0.111;
inline constexpr double kRadpsPerSpeedUnit = kRpmPerSpeedUnit * 2.0 * std::numbers::pi / 60.0;
inline constexpr std::uint16_t kMaxSpeedUnits = 1023;

// Torque: 1023 = 100 % of the maximum, the AX-12's stall torque of 1.5 N m at 12 V. Present
// Load is about 0.1 % a unit of the same scale (an estimate from the motor current).
inline constexpr double kStallTorqueNm = 1.5;
inline constexpr std::uint16_t kMaxTorqueUnits = 1023;

inline constexpr double kVoltsPerUnit = 0.1;
inline constexpr double kReturnDelayUsPerUnit = 2.0;

// Raw position -> rad about the centre (512 = 0 rad).
[[nodiscard]] constexpr double position_to_rad(std::uint16_t units) {
  return (static_cast<double>(units) - kCenterPosition) / kUnitsPerRad;
}
// rad about the centre -> raw position, rounded to nearest, NOT clamped: a result outside
// 0..1023 is a goal the servo cannot reach, and the caller (or Ax12's range check) must see it.
[[nodiscard]] inline std::int32_t rad_to_position(double rad) {
  return static_cast<std::int32_t>(std::lround(rad * kUnitsPerRad)) + kCenterPosition;
}

// Bits 0..9 magnitude, bit 10 set = CW -> negative. Used for Present Speed and Present Load.
[[nodiscard]] constexpr std::int32_t decode_signed_11(std::uint16_t raw) {
  const auto magnitude = static_cast<std::int32_t>(raw & 0x3FFU);
  return (raw & 0x400U) != 0 ? -magnitude : magnitude;
}
// The inverse: |value| clamped to 1023, sign into bit 10.
[[nodiscard]] constexpr std::uint16_t encode_signed_11(std::int32_t value) {
  const std::int32_t magnitude = value < 0 ? -value : value;
  const auto m = static_cast<std::uint16_t>(magnitude > 1023 ? 1023 : magnitude);
  return value < 0 ? static_cast<std::uint16_t>(m | 0x400U) : m;
}

// Moving Speed units -> rad/s. Note: 0 means "as fast as it can" (no speed control), which
// this returns as 0; callers that show it must say so.
[[nodiscard]] constexpr double speed_to_radps(std::uint16_t units) {
  return static_cast<double>(units) * kRadpsPerSpeedUnit;
}
// |rad/s| -> Moving Speed units, rounded, clamped to 1..1023. Never 0: 0 would mean "no speed
// limit", the opposite of asking for a slow move.
[[nodiscard]] inline std::uint16_t radps_to_speed(double radps) {
  const long u = std::lround(std::fabs(radps) / kRadpsPerSpeedUnit);
  return static_cast<std::uint16_t>(u < 1 ? 1 : (u > kMaxSpeedUnits ? kMaxSpeedUnits : u));
}
// Present Speed (signed 11-bit) -> rad/s, CCW positive.
[[nodiscard]] constexpr double present_speed_to_radps(std::uint16_t raw) {
  return static_cast<double>(decode_signed_11(raw)) * kRadpsPerSpeedUnit;
}

// Present Load (signed 11-bit) -> fraction of the maximum torque, -1..1, CCW positive.
[[nodiscard]] constexpr double load_to_fraction(std::uint16_t raw) {
  return static_cast<double>(decode_signed_11(raw)) / kMaxTorqueUnits;
}
[[nodiscard]] constexpr double load_to_nm(std::uint16_t raw) {
  return load_to_fraction(raw) * kStallTorqueNm;
}
// Max Torque / Torque Limit units (0..1023) <-> fraction and N m.
[[nodiscard]] constexpr double torque_units_to_fraction(std::uint16_t units) {
  return static_cast<double>(units) / kMaxTorqueUnits;
}
[[nodiscard]] constexpr double torque_units_to_nm(std::uint16_t units) {
  return torque_units_to_fraction(units) * kStallTorqueNm;
}
// Fraction -> units, rounded, clamped to 0..1023.
[[nodiscard]] inline std::uint16_t fraction_to_torque_units(double fraction) {
  const long u = std::lround(fraction * kMaxTorqueUnits);
  return static_cast<std::uint16_t>(u < 0 ? 0 : (u > kMaxTorqueUnits ? kMaxTorqueUnits : u));
}
[[nodiscard]] inline std::uint16_t nm_to_torque_units(double nm) {
  return fraction_to_torque_units(nm / kStallTorqueNm);
}

// Present Voltage and the voltage limits: 0.1 V a unit.
[[nodiscard]] constexpr double voltage_to_v(std::uint8_t units) {
  return static_cast<double>(units) * kVoltsPerUnit;
}
[[nodiscard]] inline std::uint8_t v_to_voltage_units(double volts) {
  const long u = std::lround(volts / kVoltsPerUnit);
  return static_cast<std::uint8_t>(u < 0 ? 0 : (u > 255 ? 255 : u));
}
// Present Temperature and the temperature limit: 1 degC a unit.
[[nodiscard]] constexpr double temperature_to_c(std::uint8_t units) {
  return static_cast<double>(units);
}

// Return Delay Time: 2 us a unit, 0..254.
[[nodiscard]] constexpr std::uint32_t return_delay_to_us(std::uint8_t units) {
  return static_cast<std::uint32_t>(units) * 2U;
}
// us -> units, rounded up (never shorter than asked), clamped to 254.
[[nodiscard]] constexpr std::uint8_t us_to_return_delay(std::uint32_t us) {
  const std::uint32_t u = (us + 1U) / 2U;
  return static_cast<std::uint8_t>(u > 254U ? 254U : u);
}

// Baud Rate register: bps = 2 000 000 / (value + 1).
[[nodiscard]] constexpr std::uint32_t baud_register_to_bps(std::uint8_t value) {
  return 2'000'000U / (static_cast<std::uint32_t>(value) + 1U);
}
struct BaudRegister {
  std::uint8_t value;
  std::uint32_t actual_bps;  // what the servo really runs at
  double error;              // (actual - asked) / asked; the servo tolerates |error| < 3 %
};
// The register value whose rate is nearest `bps` (bps > 0).
[[nodiscard]] BaudRegister bps_to_baud_register(std::uint32_t bps);

// The AX-12's rule for a line rate, in one place: at most 1 Mbps (the fastest it runs), and a
// register value whose rate is within 3 % of `bps` (the error its UART tolerates). The register
// and the rate the servo really makes, or nullopt when an AX-12 cannot run at `bps`.
inline constexpr std::uint32_t kAxMaxBps = 1'000'000;
inline constexpr double kAxBaudTolerance = 0.03;
[[nodiscard]] std::optional<BaudRegister> ax12_baud(std::uint32_t bps);

// The rates the AX-12 documents (register 1, 3, 4, 7, 9, 16, 34, 103, 207), fastest first.
// A termios port cannot set 400 000, 250 000 and 200 000 (no B-constant): see hal::TermiosPort.
inline constexpr std::uint32_t kAxStandardBauds[] = {1'000'000, 500'000, 400'000, 250'000, 200'000,
                                                     115'200,   57'600,  19'200,  9'600};

// Little-endian helpers for 2-byte registers.
[[nodiscard]] constexpr std::uint16_t get_u16(std::uint8_t lo, std::uint8_t hi) {
  return static_cast<std::uint16_t>(lo | (hi << 8U));
}
[[nodiscard]] constexpr std::uint8_t lo_byte(std::uint16_t v) {
  return static_cast<std::uint8_t>(v & 0xFFU);
}
[[nodiscard]] constexpr std::uint8_t hi_byte(std::uint16_t v) {
  return static_cast<std::uint8_t>(v >> 8U);
}

}  // namespace snake3::dxl
