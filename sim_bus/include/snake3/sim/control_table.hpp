#pragma once
// The simulator's own AX-12 control table, written from
// docs/protocol.md apart from the driver's
// (drivers/dynamixel/control_table.hpp), so that a mistake shared by the two cannot hide: the
// conformance vectors check each side against the manual.
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace snake3::sim {

enum class RegArea : std::uint8_t { kEeprom, kRam };
enum class RegAccess : std::uint8_t { kRead, kReadWrite };

struct RegSpec {
  std::string_view name;  // snake_case, used by chain YAML files ("goal_position")
  std::uint8_t address;
  std::uint8_t size;  // bytes, little-endian
  RegArea area;
  RegAccess access;
  std::uint16_t factory;  // factory default (RESET restores it)
  std::uint16_t min, max;
};

// Memory image size: addresses 0..49 (the last register, Punch, is 48..49).
inline constexpr std::size_t kTableBytes = 50;

namespace reg {
inline constexpr std::uint8_t kModelNumber = 0, kFirmwareVersion = 2, kId = 3, kBaudRate = 4,
                              kReturnDelayTime = 5, kCwAngleLimit = 6, kCcwAngleLimit = 8,
                              kHighestLimitTemperature = 11, kLowestLimitVoltage = 12,
                              kHighestLimitVoltage = 13, kMaxTorque = 14, kStatusReturnLevel = 16,
                              kAlarmLed = 17, kAlarmShutdown = 18, kTorqueEnable = 24, kLed = 25,
                              kCwComplianceMargin = 26, kCcwComplianceMargin = 27,
                              kCwComplianceSlope = 28, kCcwComplianceSlope = 29, kGoalPosition = 30,
                              kMovingSpeed = 32, kTorqueLimit = 34, kPresentPosition = 36,
                              kPresentSpeed = 38, kPresentLoad = 40, kPresentVoltage = 42,
                              kPresentTemperature = 43, kRegistered = 44, kMoving = 46, kLock = 47,
                              kPunch = 48;
}  // namespace reg

// Firmware version reported by the model (AX-12A units in the field read 24..51; any is valid).
inline constexpr std::uint16_t kSimFirmwareVersion = 24;
inline constexpr std::uint16_t kAx12Model = 12;

// Ranges: the reference table. Moving Speed's 0..1023 is the joint-mode range; in wheel mode bit
// 10 is the direction and 0..2047 is accepted (checked in Ax12Servo). Present values have a
// factory value used at power-on (centre, 12.0 V, 32 °C as in the manual's READ example).
inline constexpr std::array<RegSpec, 32> kTable{{
    {"model_number", 0, 2, RegArea::kEeprom, RegAccess::kRead, kAx12Model, 0, 65535},
    {"firmware_version", 2, 1, RegArea::kEeprom, RegAccess::kRead, kSimFirmwareVersion, 0, 255},
    {"id", 3, 1, RegArea::kEeprom, RegAccess::kReadWrite, 1, 0, 253},
    {"baud_rate", 4, 1, RegArea::kEeprom, RegAccess::kReadWrite, 1, 0, 254},
    {"return_delay_time", 5, 1, RegArea::kEeprom, RegAccess::kReadWrite, 250, 0, 254},
    {"cw_angle_limit", 6, 2, RegArea::kEeprom, RegAccess::kReadWrite, 0, 0, 1023},
    {"ccw_angle_limit", 8, 2, RegArea::kEeprom, RegAccess::kReadWrite, 1023, 0, 1023},
    {"highest_limit_temperature", 11, 1, RegArea::kEeprom, RegAccess::kReadWrite, 70, 0, 150},
    {"lowest_limit_voltage", 12, 1, RegArea::kEeprom, RegAccess::kReadWrite, 60, 50, 250},
    {"highest_limit_voltage", 13, 1, RegArea::kEeprom, RegAccess::kReadWrite, 140, 50, 250},
    {"max_torque", 14, 2, RegArea::kEeprom, RegAccess::kReadWrite, 1023, 0, 1023},
    {"status_return_level", 16, 1, RegArea::kEeprom, RegAccess::kReadWrite, 2, 0, 2},
    {"alarm_led", 17, 1, RegArea::kEeprom, RegAccess::kReadWrite, 36, 0, 127},
    {"alarm_shutdown", 18, 1, RegArea::kEeprom, RegAccess::kReadWrite, 36, 0, 127},
    {"torque_enable", 24, 1, RegArea::kRam, RegAccess::kReadWrite, 0, 0, 1},
    {"led", 25, 1, RegArea::kRam, RegAccess::kReadWrite, 0, 0, 1},
    {"cw_compliance_margin", 26, 1, RegArea::kRam, RegAccess::kReadWrite, 1, 0, 254},
    {"ccw_compliance_margin", 27, 1, RegArea::kRam, RegAccess::kReadWrite, 1, 0, 254},
    {"cw_compliance_slope", 28, 1, RegArea::kRam, RegAccess::kReadWrite, 32, 1, 254},
    {"ccw_compliance_slope", 29, 1, RegArea::kRam, RegAccess::kReadWrite, 32, 1, 254},
    {"goal_position", 30, 2, RegArea::kRam, RegAccess::kReadWrite, 512, 0, 1023},
    {"moving_speed", 32, 2, RegArea::kRam, RegAccess::kReadWrite, 0, 0, 1023},
    {"torque_limit", 34, 2, RegArea::kRam, RegAccess::kReadWrite, 1023, 0, 1023},
    {"present_position", 36, 2, RegArea::kRam, RegAccess::kRead, 512, 0, 1023},
    {"present_speed", 38, 2, RegArea::kRam, RegAccess::kRead, 0, 0, 2047},
    {"present_load", 40, 2, RegArea::kRam, RegAccess::kRead, 0, 0, 2047},
    {"present_voltage", 42, 1, RegArea::kRam, RegAccess::kRead, 120, 0, 255},
    {"present_temperature", 43, 1, RegArea::kRam, RegAccess::kRead, 32, 0, 255},
    {"registered", 44, 1, RegArea::kRam, RegAccess::kRead, 0, 0, 1},
    {"moving", 46, 1, RegArea::kRam, RegAccess::kRead, 0, 0, 1},
    {"lock", 47, 1, RegArea::kRam, RegAccess::kReadWrite, 0, 0, 1},
    {"punch", 48, 2, RegArea::kRam, RegAccess::kReadWrite, 32, 32, 1023},
}};

// The register that starts at `address`, or none (reserved bytes 10, 19, 45, calibration
// 20..23, the high byte of a 2-byte register).
[[nodiscard]] constexpr const RegSpec* find_reg(std::uint8_t address) {
  for (const auto& r : kTable) {
    if (r.address == address) return &r;
  }
  return nullptr;
}

// The register covering `address` (either byte of a 2-byte register), or none.
[[nodiscard]] constexpr const RegSpec* reg_covering(std::uint8_t address) {
  for (const auto& r : kTable) {
    if (address >= r.address && address < r.address + r.size) return &r;
  }
  return nullptr;
}

[[nodiscard]] constexpr const RegSpec* find_reg(std::string_view name) {
  for (const auto& r : kTable) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

// The error byte of a status packet (reference "Error byte").
namespace err {
inline constexpr std::uint8_t kInputVoltage = 0x01, kAngleLimit = 0x02, kOverheating = 0x04,
                              kRange = 0x08, kChecksum = 0x10, kOverload = 0x20,
                              kInstruction = 0x40, kUndefined = 0x80;
}  // namespace err

// Baud register <-> bits per second: bps = 2 000 000 / (value + 1).
[[nodiscard]] constexpr std::uint32_t baud_reg_to_bps(std::uint8_t v) {
  return 2'000'000U / (static_cast<std::uint32_t>(v) + 1U);
}
// The register value whose rate is nearest to `bps` (bps > 0).
[[nodiscard]] constexpr std::uint8_t bps_to_baud_reg(std::uint32_t bps) {
  std::uint8_t best = 0;
  std::uint32_t best_err = 0xFFFFFFFFU;
  for (std::uint32_t v = 0; v <= 254; ++v) {
    const std::uint32_t r = 2'000'000U / (v + 1U);
    const std::uint32_t e = r > bps ? r - bps : bps - r;
    if (e < best_err) {
      best_err = e;
      best = static_cast<std::uint8_t>(v);
    }
  }
  return best;
}
// A UART samples correctly within about 3 % of its rate (reference "Timing": "Below 3 % error is
// tolerated"). A servo whose rate differs more from the master's hears only framing garbage.
[[nodiscard]] constexpr bool baud_compatible(std::uint32_t servo_bps, std::uint32_t bus_bps) {
  const std::uint64_t d = servo_bps > bus_bps ? servo_bps - bus_bps : bus_bps - servo_bps;
  return d * 100U <= static_cast<std::uint64_t>(servo_bps) * 3U;
}

}  // namespace snake3::sim
