// The runtime's lifecycle: construction, the start-up steps in order (each delegating to its
// stage), finish() and run().
#include "run/runtime.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <numbers>

#include "cli/exit_codes.hpp"
#include "run/fault_policy.hpp"
#include "snake3/config/bus_options.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::app {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

double seconds(hal::Nanos d) {
  return std::chrono::duration<double>(d).count();
}
double micros(hal::Nanos d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

}  // namespace

Robot::Robot(hal::SerialPort& port, hal::Clock& clock, hal::DirectionPin& pin, config::Config cfg,
             RunOptions options)
    : port_(port),
      clock_(clock),
      pin_(pin),
      cfg_(std::move(cfg)),
      opt_(std::move(options)),
      bus_(port, clock, pin, config::bus_options(cfg_, port.info().extra_latency)),
      joints_(joint_maps(cfg_)),
      n_(static_cast<int>(joints_.size())),
      sched_(clock,
             std::chrono::duration_cast<hal::Nanos>(
                 std::chrono::duration<double>(1.0 / cfg_.loop.rate_hz)),
             cfg_.loop.missed_deadline_budget,
             std::chrono::duration_cast<hal::Nanos>(
                 std::chrono::duration<double>(cfg_.loop.max_stall_s))),
      monitor_([this] {
        MonitorConfig m;
        m.joints = n_;
        for (int j = 0; j < n_ && j < kMonitorMaxJoints; ++j) {
          m.ids[static_cast<std::size_t>(j)] = joints_[static_cast<std::size_t>(j)].id;
        }
        m.load_limit_nm = cfg_.limits.max_torque_nm;
        m.overload_time_s = cfg_.loop.overload_time_s;
        m.tracking_limit_rad = cfg_.loop.max_tracking_error_deg * kDegToRad;
        m.tracking_time_s = cfg_.loop.tracking_fault_s;
        return m;
      }()) {
  summary_.joints.resize(joints_.size());
  summary_.rate_target_hz = cfg_.loop.rate_hz;
  summary_.period_us = micros(sched_.period());
}

Robot::~Robot() = default;

StartupStatus Robot::open_and_check() {
  if (n_ < 1 || n_ > kMaxServos) {
    return fail(StartupError{kExitUsage,
                             fmt::format("servos: {} joints, 1..{} supported", n_, kMaxServos)});
  }
  // Every output is checked before the first byte goes on the bus.
  if (auto st = open_telemetry(); !st) return st;
  const std::uint32_t baud =
      opt_.baud != 0 ? opt_.baud : static_cast<std::uint32_t>(cfg_.bus.baud_bps);
  return open_chain(port_, bus_, joints_, opt_.port_path, baud);
}

StartupStatus Robot::configure_servos() {
  auto st = provision_servos(bus_, joints_, cfg_, eeprom_writes_);
  summary_.eeprom_writes = eeprom_writes_;
  return st;
}

StartupStatus Robot::activate() {
  auto st = activate_servos(bus_, joints_, cfg_.loop.approach_speed_dps * kDegToRad,
                            std::span(approach_from_rad_.data(), joints_.size()),
                            std::span(approach_offset_rad_.data(), joints_.size()),
                            std::span(goal_units_.data(), joints_.size()));
  if (!st) return st;
  last_sent_units_ = goal_units_;
  any_goal_sent_ = true;
  return {};
}

void Robot::install_signals() {
  if (!opt_.handle_signals || signals_) return;
  if (!signals_.emplace().installed()) {
    spdlog::warn("cannot install the stop signals' handlers (signals.hpp): {}",
                 std::strerror(errno));
  }
}

std::string Robot::describe_fault() const {
  FaultContext ctx;
  ctx.joints = joints_;
  ctx.missed_deadline_budget = cfg_.loop.missed_deadline_budget;
  ctx.max_torque_nm = cfg_.limits.max_torque_nm;
  ctx.overload_time_s = cfg_.loop.overload_time_s;
  ctx.max_tracking_error_deg = cfg_.loop.max_tracking_error_deg;
  ctx.tracking_fault_s = cfg_.loop.tracking_fault_s;
  ctx.max_stall_s = cfg_.loop.max_stall_s;
  ctx.max_joint_speed_dps = cfg_.limits.max_joint_speed_dps;
  ctx.port_error = hal::to_string(bus_.last_port_error());
  if (bus_.stats().collisions > 0) ctx.echo_error = describe_echo_fault(bus_.last_echo_fault());
  if (telemetry_) {
    const int e = telemetry_->write_errno();
    ctx.telemetry_error =
        telemetry_->path() == "-"
            ? fmt::format("writing standard output (--telemetry -) failed: {}{}", std::strerror(e),
                          e == EPIPE ? " (its reader went away)" : "")
            : fmt::format("writing {} failed: {}", telemetry_->path(), std::strerror(e));
  }
  return app::describe_fault(monitor_.fault(), ctx);
}

void Robot::apply_policy(bool fault) {
  PolicyInput in;
  // The console's relax is an emergency stop: torque off on every servo, whatever on_fault says.
  in.policy = relax_requested_ ? config::OnFault::kRelax : cfg_.loop.on_fault;
  in.fault = fault;
  in.joints = joints_;
  in.monitor = &monitor_;
  if (any_goal_sent_) in.hold_units = std::span(last_sent_units_.data(), joints_.size());
  in.hold_speed_radps = cfg_.loop.approach_speed_dps * kDegToRad;
  app::apply_policy(bus_, in);
}

void Robot::read_back_final_state() {
  // What the servos say after the policy, never what the policy meant to do.
  summary_.final_state.clear();
  for (std::size_t k = 0; k < joints_.size(); ++k) {
    ServoReadBack rb;
    rb.id = joints_[k].id;
    std::array<std::uint8_t, 1> te{};
    std::array<std::uint8_t, 2> pos{};
    auto t = bus_.read(joints_[k].id, dxl::kTorqueEnable.address, te);
    auto p = bus_.read(joints_[k].id, dxl::kPresentPosition.address, pos);
    rb.torque_known = static_cast<bool>(t);
    rb.torque_on = t && te[0] != 0;
    rb.position_known = static_cast<bool>(p);
    if (p) rb.pos_rad = joints_[k].units_to_rad(dxl::get_u16(pos[0], pos[1]));
    summary_.final_state.push_back(rb);
  }
  for (std::size_t k = 0; k < joints_.size() && k < summary_.joints.size(); ++k) {
    summary_.joints[k].peak_tracking_error_rad = std::max(0.0, tracking_worst_rad_[k]);
  }
}

int Robot::finish() {
  realtime_.reset();
  // The stop handlers stay until the Robot goes: a signal during the policy, the telemetry
  // flush or the summary is counted, never the default action's kill mid-way.
  bool fault = monitor_.tripped();
  if (fault) {
    summary_.fault = monitor_.fault();
    summary_.fault_text = describe_fault();
    spdlog::error("fault: {}", summary_.fault_text);
  }
  if (loop_begun_) {
    apply_policy(fault);
    read_back_final_state();
  }
  if (telemetry_) {
    if (!telemetry_->close()) {
      spdlog::error("telemetry: writing {} failed: {}",
                    telemetry_->path() == "-" ? std::string("standard output") : telemetry_->path(),
                    std::strerror(telemetry_->write_errno()));
      if (!fault) {
        // The last batch did not reach the file: still a write error of the run.
        monitor_.on_telemetry_failed(last_t_s_);
        fault = true;
        summary_.fault = monitor_.fault();
        summary_.fault_text = describe_fault();
        spdlog::error("fault: {}", summary_.fault_text);
      }
    }
    summary_.telemetry_path = telemetry_->path();
    summary_.telemetry_rows = telemetry_->rows_written();
    summary_.telemetry_dropped = telemetry_->rows_dropped();
  }
  summary_.ticks = sched_.ticks();
  const double loop_s = summary_.ticks > 0 ? seconds(clock_.now() - sched_.t0()) : 0.0;
  summary_.duration_s = loop_s;
  summary_.gait_time_s = std::max(0.0, last_t_s_);
  summary_.rate_achieved_hz = loop_s > 0 ? static_cast<double>(summary_.ticks) / loop_s : 0.0;
  summary_.worst_late_us = micros(sched_.worst_late());
  summary_.worst_gap_us = micros(sched_.worst_gap());
  summary_.missed_deadlines = sched_.total_misses();
  summary_.bus_us_per_tick_mean =
      summary_.ticks > 0 ? micros(sched_.total_busy()) / static_cast<double>(summary_.ticks) : 0;
  summary_.bus = bus_.stats();
  summary_.link = bus_.link_timing();
  if (!joints_.empty()) {
    summary_.feedback_deadline_us = micros(bus_.reply_timeout(joints_.front().id, 8, 12));
    summary_.feedback_floor_us = micros(bus_.reply_floor(joints_.front().id, 8, 12));
  }
  summary_.parser_checksum_errors = bus_.parser_stats().checksum_errors;
  if (fault) {
    summary_.outcome = "fault";
    summary_.exit_code = kExitFault;
  } else if (relax_requested_) {
    summary_.outcome =
        fmt::format("relaxed by the console (POST /api/relax from {}): torque off where it was",
                    console_from_.data());
    summary_.exit_code = kExitOk;
  } else if (stop_requested_) {
    summary_.stop_signal = signals_seen_ > 0 ? last_stop_signal() : 0;
    const bool relax = cfg_.loop.on_fault == config::OnFault::kRelax;
    // Who stopped it: the console (and from where) or a signal.
    const std::string by =
        console_stop_ ? fmt::format("the console (POST /api/stop from {})", console_from_.data())
                      : std::string("signal");
    switch (stop_kind_) {
      case StopKind::kAtOnce:
        summary_.outcome = fmt::format(
            "stopped by a second signal during the stop ramp, not at rest: {} where it stopped "
            "(final pose below, read back)",
            relax ? "torque off" : "holding");
        break;
      case StopKind::kDuringApproach:
        summary_.outcome =
            fmt::format("stopped by {} during the approach, holding where it was", by);
        break;
      case StopKind::kWhileWaiting:
        summary_.outcome = fmt::format(
            "stopped by {} while waiting for the start (no approach, no gait), holding where it "
            "was",
            by);
        break;
      case StopKind::kRamp:
      case StopKind::kNone:
        summary_.outcome = console_stop_ ? fmt::format("stopped by {}, at rest, {}", by,
                                                       relax ? "torque off" : "holding")
                                         : std::string("stopped by signal, at rest");
        break;
    }
    summary_.exit_code = kExitOk;
  } else {
    summary_.outcome = "finished";
    summary_.exit_code = kExitOk;
  }
  if (opt_.console != nullptr) publish_final();
  return summary_.exit_code;
}

int Robot::run() {
  // The stop signals (SIGINT, SIGTERM, SIGHUP, ...: signals.hpp) are caught from the first step,
  // not only once the loop runs: start-up takes a while on the ARM9 (longer under qemu), and the
  // default action would kill the process mid start-up, possibly between torque on and the loop. A
  // stop before torque on ends the start-up there (exit 0, the servos never powered); one after it
  // is seen by the loop's first tick, which brings the robot to rest as always.
  install_signals();
  auto end_startup = [&](int rc) {
    signals_.reset();
    return summary_.exit_code = rc;
  };
  auto step = [&](StartupStatus st) {
    if (!st) spdlog::error("{}", st.error().message);
    return st ? 0 : st.error().exit_code;
  };
  auto stopped_before_torque = [&] {
    if (!signals_ || stop_requests() == 0) return false;
    summary_.outcome = "stopped by signal during start-up, torque never enabled";
    summary_.stop_signal = last_stop_signal();
    spdlog::info("stop signal ({}) during start-up: torque was never enabled",
                 signal_name(summary_.stop_signal));
    return true;
  };
  // Everything that needs no bus is decided before its first byte: the gait is planned (and
  // refused) before any servo is written.
  if (int rc = step(plan_gait())) return end_startup(rc);
  if (stopped_before_torque()) return end_startup(kExitOk);
  if (int rc = step(open_and_check())) return end_startup(rc);
  if (stopped_before_torque()) return end_startup(kExitOk);
  if (int rc = step(configure_servos())) return end_startup(rc);
  if (stopped_before_torque()) return end_startup(kExitOk);
  if (int rc = step(activate())) return end_startup(rc);
  if (int rc = step(begin_loop())) {
    (void)finish();
    return summary_.exit_code = rc;
  }
  while (tick()) {
  }
  return finish();
}

}  // namespace snake3::app
