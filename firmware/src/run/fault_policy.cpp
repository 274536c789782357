#include "run/fault_policy.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <numbers>

#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/error_bits.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::app {

namespace {

const char* instruction_name(dxl::Instruction i) {
  switch (i) {
    case dxl::Instruction::kPing:
      return "PING";
    case dxl::Instruction::kRead:
      return "READ";
    case dxl::Instruction::kWrite:
      return "WRITE";
    case dxl::Instruction::kRegWrite:
      return "REG_WRITE";
    case dxl::Instruction::kAction:
      return "ACTION";
    case dxl::Instruction::kReset:
      return "RESET";
    case dxl::Instruction::kSyncWrite:
      return "SYNC_WRITE";
  }
  return "packet";
}

}  // namespace

std::string describe_echo_fault(const dxl::EchoFault& e) {
  const char* what = instruction_name(e.instruction);
  if (e.mismatch_at >= 0) {
    return fmt::format(
        "byte {} of {} of the {}'s echo heard back as 0x{:02X} where 0x{:02X} was sent",
        e.mismatch_at + 1, e.sent, what, e.heard_byte, e.sent_byte);
  }
  return fmt::format(
      "{} of {} bytes of the {}'s echo heard back by its deadline, {:.0f} us after the send (a "
      "late echo: every byte heard matched)",
      e.heard, e.sent, what, std::chrono::duration<double, std::micro>(e.waited).count());
}

std::string describe_fault(const Fault& f, const FaultContext& ctx) {
  std::string who = f.joint > 0 ? fmt::format("servo {} (joint {})", f.id, f.joint) : "bus";
  std::string what;
  switch (f.kind) {
    case FaultKind::kServoError:
      what = fmt::format("error bits 0x{:02X}: {}", f.error_bits,
                         dxl::ErrorBits{f.error_bits}.to_string());
      break;
    case FaultKind::kNoReply:
      what = fmt::format("{} consecutive missing replies", static_cast<int>(f.value));
      break;
    case FaultKind::kBusError: {
      // The reason the bus gave, with what it knows of it: the port's error only when the
      // port failed (its last error is "not open" until then, whatever else went wrong).
      const auto e = static_cast<dxl::BusError>(f.code);
      what = std::string(dxl::to_string(e));
      if (e == dxl::BusError::kPort && !ctx.port_error.empty()) {
        what += fmt::format(" ({})", ctx.port_error);
      } else if (e == dxl::BusError::kCollision && !ctx.echo_error.empty()) {
        what += ": " + ctx.echo_error;
      }
      break;
    }
    case FaultKind::kDeadlines:
      who = "loop";
      what = fmt::format("{} missed deadlines in a row (budget {})", static_cast<int>(f.value),
                         ctx.missed_deadline_budget);
      break;
    case FaultKind::kOverload:
      what = fmt::format("measured load {:.2f} N·m above {:.2f} N·m for more than {:.2f} s",
                         f.value, ctx.max_torque_nm, ctx.overload_time_s);
      break;
    case FaultKind::kGoalOutOfRange: {
      const auto k = static_cast<std::size_t>(std::max(f.joint - 1, 0));
      const double limit = k < ctx.joints.size() ? ctx.joints[k].limit_rad : 0.0;
      what = fmt::format("goal {:.4f} rad outside +-{:.4f} rad, not sent (internal fault)", f.value,
                         limit);
      break;
    }
    case FaultKind::kTracking:
      what = fmt::format(
          "{:.1f} deg off the commanded position beyond the servo's lag, above {:.1f} deg for "
          "more than {:.2f} s",
          f.value * 180.0 / std::numbers::pi, ctx.max_tracking_error_deg, ctx.tracking_fault_s);
      break;
    case FaultKind::kTorqueOff:
      what =
          "Torque Enable reads 0 while the loop drives it (turned off by another master, or the "
          "servo reset: its RAM powers up with the torque off)";
      break;
    case FaultKind::kUnsupervised:
      what = fmt::format(
          "no read of its {} finished for {:.3f} s, above the {:.3f} s bound: the bus had no "
          "time left for it in the ticks since (replies slower than the period allows)",
          f.code == static_cast<int>(ReadKind::kTorqueEnable) ? "Torque Enable" : "feedback",
          f.value, f.bound_s);
      break;
    case FaultKind::kTelemetry:
      who = "telemetry";
      what = ctx.telemetry_error + "; the file holds every row up to the failure, whole";
      break;
    case FaultKind::kGoalTooFast:
      what = fmt::format(
          "a step of {:.1f} deg from the last goal sent, more than limits.max_joint_speed_dps "
          "({:.0f} deg/s) allows since then: refused by the driver's rate guard, not sent "
          "(internal fault)",
          f.value * 180.0 / std::numbers::pi, ctx.max_joint_speed_dps);
      break;
    case FaultKind::kStall:
      // "loop stalled for 2.0 s": the gap first, as the operator reads it.
      return fmt::format(
          "loop stalled for {:.1f} s (more than loop.max_stall_s, {:.2f} s): the process was "
          "stopped or the host stalled; the gait is not resumed where the clock jumped to, at "
          "t = {:.3f} s",
          f.value, ctx.max_stall_s, f.t_s);
    case FaultKind::kNone:
      what = "none";
      break;
  }
  return fmt::format("{}: {}: {} at t = {:.3f} s", who, to_string(f.kind), what, f.t_s);
}

void apply_policy(dxl::Bus& bus, const PolicyInput& in) {
  const std::array<std::uint8_t, 1> zero{0};
  if (in.policy == config::OnFault::kRelax) {
    // Broadcast: every servo executes it, none replies; sent twice in case one was lost.
    for (int i = 0; i < 2; ++i)
      (void)bus.write(dxl::kBroadcastId, dxl::kTorqueEnable.address, zero);
    spdlog::info("policy relax: torque off on all servos");
    return;
  }
  // hold: the last safe pose, torque on, for the healthy servos; a faulted servo is relaxed.
  const std::size_t n = in.joints.size();
  std::vector<dxl::SyncEntry> entries;
  std::vector<std::array<std::uint8_t, 4>> data(n);
  const auto hold_speed = dxl::radps_to_speed(in.hold_speed_radps);
  std::vector<int> relaxed;
  for (std::size_t k = 0; k < n; ++k) {
    const int j = static_cast<int>(k);
    if (in.fault && in.monitor != nullptr && in.monitor->joint_faulted(j)) {
      (void)bus.write(in.joints[k].id, dxl::kTorqueEnable.address, zero);
      relaxed.push_back(in.joints[k].id);
      continue;
    }
    if (k >= in.hold_units.size()) continue;
    data[k] = {dxl::lo_byte(in.hold_units[k]), dxl::hi_byte(in.hold_units[k]),
               dxl::lo_byte(hold_speed), dxl::hi_byte(hold_speed)};
    entries.push_back(dxl::SyncEntry{in.joints[k].id, std::span<const std::uint8_t>(data[k])});
  }
  if (!entries.empty()) (void)bus.sync_write(dxl::kGoalPosition.address, 4, entries);
  if (relaxed.empty()) {
    spdlog::info("policy hold: {} servos hold the last pose with torque on", entries.size());
  } else {
    spdlog::info("policy hold: {} servos hold the last pose; torque off on servo {}",
                 entries.size(), fmt::join(relaxed, ", "));
  }
}

}  // namespace snake3::app
