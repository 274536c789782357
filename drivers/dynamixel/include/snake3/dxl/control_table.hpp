#pragma once
// The AX-12 / AX-12A control table (model number 12) as one constexpr description
//, used by the driver's range checks, the typed servo view and the docs.
// Source: docs/protocol.md, "Control table". EEPROM is 0..18, RAM 24..49;
// 10, 19 and 45 are reserved and 20..23 are calibration, so they have no entry here.
#include <array>
#include <cstdint>
#include <string_view>

namespace snake3::dxl {

enum class Area : std::uint8_t { kEeprom, kRam };
enum class Access : std::uint8_t { kRead, kReadWrite };

struct Register {
  std::string_view name;
  std::uint8_t address;
  std::uint8_t size;  // bytes, 1 or 2 (little-endian on the wire)
  Area area;
  Access access;
  std::uint16_t default_value;  // meaningful only when has_default
  std::uint16_t min;            // raw units, inclusive; for read-only registers the value range
  std::uint16_t max;
  bool has_default;

  [[nodiscard]] constexpr bool writable() const { return access == Access::kReadWrite; }
  [[nodiscard]] constexpr bool in_range(std::uint32_t v) const { return v >= min && v <= max; }
  // Last address covered by the register.
  [[nodiscard]] constexpr std::uint8_t last_address() const {
    return static_cast<std::uint8_t>(address + size - 1);
  }
};

inline constexpr std::uint16_t kAx12ModelNumber = 12;
// Bytes in the table (addresses 0..49): no READ can return more.
inline constexpr std::uint8_t kAx12TableSize = 50;

// clang-format off
//                                        name                         addr size area           access             default min  max   has_default
inline constexpr Register kModelNumber            {"Model Number",              0, 2, Area::kEeprom, Access::kRead,       12,   0, 65535, true};
inline constexpr Register kFirmwareVersion        {"Firmware Version",          2, 1, Area::kEeprom, Access::kRead,        0,   0,  255, false};
inline constexpr Register kId                     {"ID",                        3, 1, Area::kEeprom, Access::kReadWrite,   1,   0,  253, true};
inline constexpr Register kBaudRate               {"Baud Rate",                 4, 1, Area::kEeprom, Access::kReadWrite,   1,   0,  254, true};
inline constexpr Register kReturnDelayTime        {"Return Delay Time",         5, 1, Area::kEeprom, Access::kReadWrite, 250,   0,  254, true};
inline constexpr Register kCwAngleLimit           {"CW Angle Limit",            6, 2, Area::kEeprom, Access::kReadWrite,   0,   0, 1023, true};
inline constexpr Register kCcwAngleLimit          {"CCW Angle Limit",           8, 2, Area::kEeprom, Access::kReadWrite, 1023,  0, 1023, true};
// Range: the old manual's 0..150 (the e-manual gives none).
inline constexpr Register kHighestLimitTemperature{"Highest Limit Temperature",11, 1, Area::kEeprom, Access::kReadWrite,  70,   0,  150, true};
inline constexpr Register kLowestLimitVoltage     {"Lowest Limit Voltage",     12, 1, Area::kEeprom, Access::kReadWrite,  60,  50,  250, true};
inline constexpr Register kHighestLimitVoltage    {"Highest Limit Voltage",    13, 1, Area::kEeprom, Access::kReadWrite, 140,  50,  250, true};
inline constexpr Register kMaxTorque              {"Max Torque",               14, 2, Area::kEeprom, Access::kReadWrite, 1023,  0, 1023, true};
inline constexpr Register kStatusReturnLevel      {"Status Return Level",      16, 1, Area::kEeprom, Access::kReadWrite,   2,   0,    2, true};
inline constexpr Register kAlarmLed               {"Alarm LED",                17, 1, Area::kEeprom, Access::kReadWrite,  36,   0,  127, true};
inline constexpr Register kAlarmShutdown          {"Alarm Shutdown",           18, 1, Area::kEeprom, Access::kReadWrite,  36,   0,  127, true};
inline constexpr Register kTorqueEnable           {"Torque Enable",            24, 1, Area::kRam,    Access::kReadWrite,   0,   0,    1, true};
inline constexpr Register kLed                    {"LED",                      25, 1, Area::kRam,    Access::kReadWrite,   0,   0,    1, true};
inline constexpr Register kCwComplianceMargin     {"CW Compliance Margin",     26, 1, Area::kRam,    Access::kReadWrite,   1,   0,  254, true};
inline constexpr Register kCcwComplianceMargin    {"CCW Compliance Margin",    27, 1, Area::kRam,    Access::kReadWrite,   1,   0,  254, true};
inline constexpr Register kCwComplianceSlope      {"CW Compliance Slope",      28, 1, Area::kRam,    Access::kReadWrite,  32,   1,  254, true};
inline constexpr Register kCcwComplianceSlope     {"CCW Compliance Slope",     29, 1, Area::kRam,    Access::kReadWrite,  32,   1,  254, true};
// Goal Position has no default: at power-on it equals Present Position.
inline constexpr Register kGoalPosition           {"Goal Position",            30, 2, Area::kRam,    Access::kReadWrite,   0,   0, 1023, false};
inline constexpr Register kMovingSpeed            {"Moving Speed",             32, 2, Area::kRam,    Access::kReadWrite,   0,   0, 1023, false};
// Torque Limit has no fixed default: it is copied from Max Torque (14) at power-on.
inline constexpr Register kTorqueLimit            {"Torque Limit",             34, 2, Area::kRam,    Access::kReadWrite,   0,   0, 1023, false};
inline constexpr Register kPresentPosition        {"Present Position",         36, 2, Area::kRam,    Access::kRead,        0,   0, 1023, false};
// Present Speed / Load: bit 10 = direction (CW), bits 0..9 magnitude (see units.hpp).
inline constexpr Register kPresentSpeed           {"Present Speed",            38, 2, Area::kRam,    Access::kRead,        0,   0, 2047, false};
inline constexpr Register kPresentLoad            {"Present Load",             40, 2, Area::kRam,    Access::kRead,        0,   0, 2047, false};
inline constexpr Register kPresentVoltage         {"Present Voltage",          42, 1, Area::kRam,    Access::kRead,        0,   0,  255, false};
inline constexpr Register kPresentTemperature     {"Present Temperature",      43, 1, Area::kRam,    Access::kRead,        0,   0,  255, false};
inline constexpr Register kRegistered             {"Registered",               44, 1, Area::kRam,    Access::kRead,        0,   0,    1, true};
inline constexpr Register kMoving                 {"Moving",                   46, 1, Area::kRam,    Access::kRead,        0,   0,    1, true};
// Lock: only 1 has an effect (a power cycle clears it); EEPROM writes then get a Range error.
inline constexpr Register kLock                   {"Lock",                     47, 1, Area::kRam,    Access::kReadWrite,   0,   0,    1, true};
// Range: the e-manual's 32..1023 (the old manual allows 0..1023).
inline constexpr Register kPunch                  {"Punch",                    48, 2, Area::kRam,    Access::kReadWrite,  32,  32, 1023, true};
// clang-format on

inline constexpr std::array<Register, 32> kAx12Table{kModelNumber,
                                                     kFirmwareVersion,
                                                     kId,
                                                     kBaudRate,
                                                     kReturnDelayTime,
                                                     kCwAngleLimit,
                                                     kCcwAngleLimit,
                                                     kHighestLimitTemperature,
                                                     kLowestLimitVoltage,
                                                     kHighestLimitVoltage,
                                                     kMaxTorque,
                                                     kStatusReturnLevel,
                                                     kAlarmLed,
                                                     kAlarmShutdown,
                                                     kTorqueEnable,
                                                     kLed,
                                                     kCwComplianceMargin,
                                                     kCcwComplianceMargin,
                                                     kCwComplianceSlope,
                                                     kCcwComplianceSlope,
                                                     kGoalPosition,
                                                     kMovingSpeed,
                                                     kTorqueLimit,
                                                     kPresentPosition,
                                                     kPresentSpeed,
                                                     kPresentLoad,
                                                     kPresentVoltage,
                                                     kPresentTemperature,
                                                     kRegistered,
                                                     kMoving,
                                                     kLock,
                                                     kPunch};

// The register starting at `address`, or nullptr (reserved, calibration, the high byte of a
// 2-byte register, or past the table).
[[nodiscard]] constexpr const Register* find_register(std::uint8_t address) {
  for (const auto& r : kAx12Table) {
    if (r.address == address) return &r;
  }
  return nullptr;
}

// The register named `name` exactly as in the table ("Goal Position"), or nullptr.
[[nodiscard]] constexpr const Register* find_register(std::string_view name) {
  for (const auto& r : kAx12Table) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

}  // namespace snake3::dxl
