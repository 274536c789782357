#pragma once
// The run summary `snake3 run` prints on stdout (stderr with --telemetry -) at the end: duration,
// ticks, achieved loop rate against the target, worst lateness, per-joint peak commanded angle,
// peak predicted torque and peak measured load, packets, timeouts, checksum errors, bus time per
// tick against the period, and where the telemetry went.
#include <cstdint>
#include <string>
#include <vector>

#include "run/fault_monitor.hpp"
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

// A head lift the loop ran (cfg.maneuvers or the console): when it started and was held, what
// the servos measured while it was held: the holding joint's angle, the worst of the lifted
// links' joints off straight, the peak load.
struct LiftSummary {
  std::string source;  // "maneuvers[0]" or "console"
  int links = 0;
  double angle_rad = 0;
  double start_s = 0;
  double held_from_s = 0, held_to_s = 0;  // the hold: after the lift's blend, before the lowering's
  bool held = false;                      // some tick was in the hold
  bool lowered = false;
  double lower_s = 0;
  double hold_angle_min_rad = 0, hold_angle_max_rad = 0;  // measured at joint `links`
  double straight_worst_rad = 0;  // joints 1..links-1: the largest |measured| while held
  double peak_load_nm = 0;
  int peak_joint = 0;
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
  double worst_gap_us = 0;  // the longest a tick started after its own slot
  std::int64_t missed_deadlines = 0;
  // What the loop's clock is: the run's lateness is measured on it. kSimulated: --sim without
  // --realtime (simulated time as fast as the CPU: lateness not measured); kPaced: --sim
  // --realtime (simulated time paced to the wall clock: the pacing is measured against it).
  enum class Clock { kWall, kSimulated, kPaced } clock = Clock::kWall;
  double wall_worst_behind_us = 0;   // kPaced: the farthest the simulation fell behind the wall
  std::int64_t wall_late_waits = 0;  // kPaced: waits that found the wall 1 ms or more past
  int stop_signal = 0;               // the signal that stopped the run (0: none)
  std::vector<JointSummary> joints;
  dxl::BusStats bus{};
  std::uint64_t parser_checksum_errors = 0;
  double bus_us_per_tick_mean = 0;
  double bus_us_per_tick_max = 0;
  double bus_budget_us = 0;  // nominal wire time a tick needs (start-up estimate)
  double period_us = 0;
  std::int64_t plan_samples_checked = 0;  // the start-up plan check's work (bounded by the gait)
  int servos_read_per_tick = 0;
  // Reads not started because they could not end before the next tick's goals ("not read this
  // tick"): feedback reads and Torque Enable reads.
  std::int64_t feedback_reads_skipped = 0;
  std::int64_t torque_reads_skipped = 0;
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
  std::vector<LiftSummary> lifts;          // reserved before the loop (no allocation in it)
  std::string maneuver_refused;            // a scheduled maneuver the loop could not start
};

[[nodiscard]] std::string format_summary(const RunSummary& s,
                                         const std::vector<dxl::JointMap>& joints,
                                         const std::string& title);

}  // namespace snake3::app
