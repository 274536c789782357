#pragma once
// The run summary `snake3 run` prints on stdout at the end: duration, ticks, achieved loop rate
// against the target, worst lateness, per-joint peak commanded angle, peak predicted torque and
// peak measured load, packets, timeouts, checksum errors, bus time per tick against the period,
// and where the telemetry went.
#include <cstdint>
#include <string>
#include <vector>

#include "fault_monitor.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/joint_map.hpp"

namespace snake3::app {

struct JointSummary {
  double peak_goal_rad = 0;             // max |commanded angle|
  double peak_predicted_torque_nm = 0;  // max |tau| of the plan
  double peak_load_nm = 0;              // max |measured load|
  // max tracking error beyond what the servo's lag explains (rad)
  double peak_tracking_error_rad = 0;
};

// One servo as read back after the loop's policy (hold or relax).
struct ServoReadBack {
  int id = 0;
  bool torque_known = false;  // Torque Enable answered
  bool torque_on = false;
  bool position_known = false;  // Present Position answered
  double pos_rad = 0;           // joint angle
};

struct RunSummary {
  int exit_code = 0;
  std::string outcome;    // "finished", "stopped by signal", "fault: ..."
  double duration_s = 0;  // loop time on the run's clock (approach + gait)
  double gait_time_s = 0;
  std::int64_t ticks = 0;
  double rate_target_hz = 0;
  double rate_achieved_hz = 0;
  double worst_late_us = 0;
  std::int64_t missed_deadlines = 0;
  std::vector<JointSummary> joints;
  dxl::BusStats bus{};
  std::uint64_t parser_checksum_errors = 0;
  double bus_us_per_tick_mean = 0;
  double bus_us_per_tick_max = 0;
  double bus_budget_us = 0;  // nominal wire time a tick needs (start-up estimate)
  double period_us = 0;
  std::int64_t plan_samples_checked = 0;  // the start-up plan check's work (bounded by the gait)
  int servos_read_per_tick = 0;
  // What the bus learnt of the link's reply timing, and a feedback read's deadline at the end.
  dxl::LinkTiming link{};
  double feedback_deadline_us = 0;
  double feedback_floor_us = 0;
  std::string telemetry_path;
  std::int64_t telemetry_rows = 0;
  std::int64_t telemetry_dropped = 0;
  std::int64_t goals_refused = 0;
  Fault fault{};
  std::string fault_text;
  std::uint64_t eeprom_writes = 0;  // registers written at start-up (0 on a configured chain)
  std::vector<ServoReadBack> final_state;  // read back after the policy
};

[[nodiscard]] std::string format_summary(const RunSummary& s,
                                         const std::vector<dxl::JointMap>& joints,
                                         const std::string& title);

}  // namespace snake3::app
