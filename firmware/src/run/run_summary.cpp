#include "run/run_summary.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <numbers>

#include "run/signals.hpp"

namespace snake3::app {

std::string format_summary(const RunSummary& s, const std::vector<dxl::JointMap>& joints,
                           const std::string& title) {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  std::string o = fmt::format("== {} ==\n", title);
  o += fmt::format("outcome         {} (exit {})\n", s.outcome, s.exit_code);
  if (!s.fault_text.empty()) o += fmt::format("fault           {}\n", s.fault_text);
  o += fmt::format("duration        {:.3f} s on the loop clock ({:.3f} s of gait), {} ticks\n",
                   s.duration_s, s.gait_time_s, s.ticks);
  o += fmt::format("loop rate       {:.2f} Hz achieved, {:.2f} Hz target\n", s.rate_achieved_hz,
                   s.rate_target_hz);
  switch (s.clock) {
    case RunSummary::Clock::kWall:
      o += fmt::format("lateness        worst {:.0f} us, {} missed deadlines\n", s.worst_late_us,
                       s.missed_deadlines);
      break;
    case RunSummary::Clock::kSimulated:
      // The loop's clock only moves when the loop sleeps or the bus waits: nothing to measure.
      o += "lateness        not measured: simulated time (--sim) runs as fast as the CPU allows "
           "(--realtime paces it to the wall clock)\n";
      break;
    case RunSummary::Clock::kPaced:
      // Simulated time stands still while the process does: its lateness says nothing of the
      // pacing, the wall clock does.
      o += fmt::format(
          "lateness        against the wall clock (--realtime): worst {:.0f} us behind, {} "
          "waits 1 ms or more behind; on the simulated clock {} missed deadlines\n",
          s.wall_worst_behind_us, s.wall_late_waits, s.missed_deadlines);
      break;
  }
  if (s.stop_signal != 0) o += fmt::format("stop signal     {}\n", signal_name(s.stop_signal));
  o += fmt::format(
      "bus time/tick   mean {:.0f} us, max {:.0f} us of the {:.0f} us period ({:.0f} %); "
      "wire budget {:.0f} us, {} of {} servos read a tick\n",
      s.bus_us_per_tick_mean, s.bus_us_per_tick_max, s.period_us,
      s.period_us > 0 ? 100.0 * s.bus_us_per_tick_mean / s.period_us : 0.0, s.bus_budget_us,
      s.servos_read_per_tick, joints.size());
  o += fmt::format(
      "reads skipped   {} feedback, {} Torque Enable (not started: they could not end before "
      "the next tick's goals; {} of them after a failed attempt whose retry had no time)\n",
      s.feedback_reads_skipped, s.torque_reads_skipped, s.bus.retries_cut);
  o += fmt::format(
      "packets         {} sent, {} replies; {} timeouts, {} checksum errors, {} retries, "
      "{} wrong IDs, {} truncated, {} late, {} of the wrong length\n",
      s.bus.packets_sent, s.bus.packets_received, s.bus.timeouts, s.bus.checksum_errors,
      s.bus.retries, s.bus.wrong_ids, s.bus.truncated, s.bus.late, s.bus.wrong_lengths);
  if (s.link.samples > 0) {
    o += fmt::format(
        "link            reply latency median {:.0f} us, p99 {:.0f} us over {} replies; "
        "feedback deadline {:.0f} us (floor {:.0f} us), {} quiet waits\n",
        std::chrono::duration<double, std::micro>(s.link.latency_median).count(),
        std::chrono::duration<double, std::micro>(s.link.latency_p99).count(), s.link.samples,
        s.feedback_deadline_us, s.feedback_floor_us, s.bus.quiet_waits);
  }
  o += fmt::format("start-up        {} EEPROM register writes\n", s.eeprom_writes);
  o += "joint  id  peak goal          peak predicted torque  peak measured load  tracking\n";
  for (std::size_t j = 0; j < s.joints.size() && j < joints.size(); ++j) {
    const auto& js = s.joints[j];
    o += fmt::format(
        "{:5d} {:3d}  {:6.3f} rad {:5.1f}°  {:8.3f} N·m             {:7.3f} N·m  {:6.1f}°\n", j + 1,
        joints[j].id, js.peak_goal_rad, js.peak_goal_rad * kRadToDeg, js.peak_predicted_torque_nm,
        js.peak_load_nm, js.peak_tracking_error_rad * kRadToDeg);
  }
  if (!s.final_state.empty()) {
    std::vector<int> on, off, unknown;
    std::string where;
    for (const auto& f : s.final_state) {
      (f.torque_known ? (f.torque_on ? on : off) : unknown).push_back(f.id);
      where += f.position_known ? fmt::format(" {:.3f}", f.pos_rad) : std::string(" ?");
    }
    o +=
        fmt::format("final state     read back: torque on {}, off {}{}\n",
                    on.empty() ? "none" : fmt::format("servo {}", fmt::join(on, ",")),
                    off.empty() ? "none" : fmt::format("servo {}", fmt::join(off, ",")),
                    unknown.empty() ? std::string()
                                    : fmt::format(", no answer servo {}", fmt::join(unknown, ",")));
    o += fmt::format("final pose      rad{}\n", where);
  }
  for (const LiftSummary& l : s.lifts) {
    o += fmt::format("head lift       {}: {} links at {:.0f} deg from {:.2f} s", l.source, l.links,
                     l.angle_rad * 180.0 / std::numbers::pi, l.start_s);
    if (l.held) {
      o += fmt::format(
          ", held {:.2f}..{:.2f} s ({:.2f} s): joint {} measured {:.1f}..{:.1f} deg{}, peak load "
          "{:.3f} N·m (joint {})",
          l.held_from_s, l.held_to_s, l.held_to_s - l.held_from_s, l.links,
          l.hold_angle_min_rad * 180.0 / std::numbers::pi,
          l.hold_angle_max_rad * 180.0 / std::numbers::pi,
          l.links > 1 ? fmt::format(", joints 1..{} within {:.1f} deg of straight", l.links - 1,
                                    l.straight_worst_rad * 180.0 / std::numbers::pi)
                      : std::string(),
          l.peak_load_nm, l.peak_joint);
    } else {
      o += ", not held (the run ended during its blend)";
    }
    o += l.lowered ? fmt::format("; lowered from {:.2f} s\n", l.lower_s) : "; not lowered\n";
  }
  if (!s.maneuver_refused.empty()) o += fmt::format("maneuver        {}\n", s.maneuver_refused);
  if (s.goals_refused > 0) o += fmt::format("goals refused   {}\n", s.goals_refused);
  if (s.telemetry_path.empty()) {
    o += "telemetry       none (--telemetry FILE.csv)\n";
  } else {
    o += fmt::format(
        "telemetry       {} ({} rows{})\n", s.telemetry_path, s.telemetry_rows,
        s.telemetry_dropped > 0 ? fmt::format(", {} dropped", s.telemetry_dropped) : std::string());
  }
  return o;
}

}  // namespace snake3::app
