#pragma once
// Bringing the chain up, before the loop: open the port and find every configured servo (open),
// write the EEPROM where it differs from the configuration and read it back (provision and
// verify), then set the goals to where the joints are and turn the torque on (activate). Each
// step returns a StartupError with the exit code it ends the run with; none of them runs inside
// the tick.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "snake3/core/result.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/joint_map.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::app {

using dxl::JointMap;

struct StartupError {
  int exit_code = 5;  // kExitStartup, or kExitUsage / kExitRefused where the cause is those
  std::string message;
};
using StartupStatus = Result<void, StartupError>;

// Per-joint calibration and limits, derived once from the configuration.
[[nodiscard]] std::vector<JointMap> joint_maps(const config::Config& cfg);

// Opens `port` at `baud` (or sets the rate of an already open port) and pings every joint's ID,
// checking that each is an AX-12.
[[nodiscard]] StartupStatus open_chain(hal::SerialPort& port, dxl::Bus& bus,
                                       const std::vector<JointMap>& joints,
                                       const std::string& port_path, std::uint32_t baud);

// The driver's rate guard on every goal (dxl::Bus::set_goal_rate_limit): the joint speed
// limit (limits.max_joint_speed_dps) in position units a second, and its slack: one loop
// period of motion at that limit plus kGoalRateRoundingUnits.
struct GoalRateGuard {
  std::uint32_t units_per_s = 0;
  std::uint16_t slack_units = 0;
};
inline constexpr double kGoalRateRoundingUnits = 1.0;
[[nodiscard]] GoalRateGuard goal_rate_guard(const config::Config& cfg);

// Writes the EEPROM registers the firmware relies on (return delay, angle limits, max torque,
// alarm shutdown, status return level) only where they differ, reads them back, sets the RAM
// Torque Limit and sets the bus's goal guards (the range, and the rate: goal_rate_guard()).
// `eeprom_writes` counts the register writes.
[[nodiscard]] StartupStatus provision_servos(dxl::Bus& bus, const std::vector<JointMap>& joints,
                                             const config::Config& cfg,
                                             std::uint64_t& eeprom_writes);

// Goal = present position (clamped into the joint range) at `approach_radps`, then torque on.
// `from_rad` receives each joint's starting angle, `outside_rad` how far outside its range the
// joint was (0 inside it) and `goal_units` the goal sent.
[[nodiscard]] StartupStatus activate_servos(dxl::Bus& bus, const std::vector<JointMap>& joints,
                                            double approach_radps, std::span<double> from_rad,
                                            std::span<double> outside_rad,
                                            std::span<std::uint16_t> goal_units);

}  // namespace snake3::app
