#include "fault_policy.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <numbers>

#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/error_bits.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::app {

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
    case FaultKind::kBusError:
      what = fmt::format("{} ({})", dxl::to_string(static_cast<dxl::BusError>(f.code)),
                         ctx.port_error);
      break;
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
    case FaultKind::kTelemetry:
      who = "telemetry";
      what = ctx.telemetry_error + "; the file holds every row up to the failure, whole";
      break;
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
