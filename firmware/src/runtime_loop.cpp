// The loop stage of the runtime: begin_loop() (telemetry, wire budget, real time, the
// schedule) and the tick: sample the goals, the last-line range check, one SYNC_WRITE, the
// feedback reads, the fault monitor, one telemetry row. The tick never allocates, throws or
// logs; the once-a-second status line runs between ticks.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "exit_codes.hpp"
#include "runtime.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"
#include "snake3/dxl/wire_budget.hpp"

namespace snake3::app {
namespace {

using dxl::BusError;
using std::chrono::duration_cast;

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Share of the period the bus may use; the rest is CPU time and wake-up jitter.
constexpr double kBusShareOfPeriod = 0.8;
// Moving Speed is set this much above the planned joint speed so the servo's own speed
// control never lags the trajectory it is asked to follow point by point.
constexpr double kSpeedHeadroom = 1.2;
// Telemetry rows go to the file at least this often: what a SIGKILL can lose.
constexpr hal::Nanos kTelemetryBatch = std::chrono::milliseconds(100);
// Every servo's Torque Enable is read back at least this often (s).
constexpr double kTorqueCheckPeriodS = 0.25;
// SCHED_FIFO priority of the loop thread: above ordinary work, below the kernel's own threads.
constexpr int kLoopPriority = 50;

double seconds(hal::Nanos d) {
  return std::chrono::duration<double>(d).count();
}
double micros(hal::Nanos d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

}  // namespace

StartupStatus Robot::open_telemetry() {
  if (opt_.telemetry_path.empty() || telemetry_) return {};
  const auto& extra = opt_.telemetry_extra;
  if (!extra.empty() && !extra.sample) {
    return fail(StartupError{kExitUsage, "telemetry: extra columns without a sampler"});
  }
  std::string err;
  telemetry_ =
      TelemetryWriter::open(opt_.telemetry_path, n_, opt_.lossless_telemetry, err, extra.columns);
  if (!telemetry_) return fail(StartupError{kExitUsage, err});
  extra_columns_ = extra.columns.size();
  return {};
}

StartupStatus Robot::begin_loop() {
  if (auto st = open_telemetry(); !st) return st;
  if (opt_.console != nullptr && opt_.telemetry_extra.sample) {
    // The console shows the backend's columns (the physics body's CoM) with or without a file.
    extra_columns_ =
        std::min(opt_.telemetry_extra.columns.size(), static_cast<std::size_t>(kMaxExtraColumns));
  }
  // The first pose and the approach to it at approach_speed_dps.
  live_.sample(0.0, sample_);
  const double approach_radps = cfg_.loop.approach_speed_dps * kDegToRad;
  double worst = 0;
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    first_pose_rad_[j] = sample_.phi_rad[j];
    worst = std::max(worst, std::fabs(first_pose_rad_[j] - approach_from_rad_[j]));
  }
  approach_s_ = worst / approach_radps;

  // Wire budget at the configured baud and return delay, plus the reply latency the bus has
  // measured on this link at start-up (a pty or a USB adapter answers milliseconds later than
  // a bare servo); round-robin when full feedback does not fit the period.
  const auto baud =
      port_.baud() != 0 ? port_.baud() : static_cast<std::uint32_t>(cfg_.bus.baud_bps);
  const auto rd_us = static_cast<std::uint32_t>(cfg_.bus.return_delay_us);
  const hal::Nanos period = sched_.period();
  const auto allowed = duration_cast<hal::Nanos>(period * kBusShareOfPeriod);
  const dxl::LinkTiming link = bus_.link_timing();
  // What one reply costs beyond its wire time and return delay: the smoothed latency and two
  // variations (about the 95th percentile of a steady link), nothing before any sample.
  const hal::Nanos latency = link.samples > 0 ? link.smoothed + 2 * link.variation : hal::Nanos{0};
  // Torque Enable of every servo, round-robin: each one within kTorqueCheckPeriodS, as one
  // read every torque_every_ticks_ ticks when the rate allows (fewer reads in each tick).
  const double torque_reads_needed = n_ / (cfg_.loop.rate_hz * kTorqueCheckPeriodS);
  torque_reads_per_tick_ =
      std::clamp(static_cast<int>(std::ceil(torque_reads_needed)), 1, std::max(n_, 1));
  torque_every_ticks_ =
      torque_reads_needed < 1.0 ? std::max(1, static_cast<int>(1.0 / torque_reads_needed)) : 1;
  const hal::Nanos torque_wire =
      torque_reads_per_tick_ * (dxl::torque_read_wire_time(baud, rd_us) + latency);
  auto wire = [&](int reads) {
    return dxl::tick_wire_time(n_, reads, baud, rd_us) + reads * latency + torque_wire;
  };
  reads_per_tick_ = n_;
  if (cfg_.loop.feedback == config::Feedback::kRoundRobin) reads_per_tick_ = 1;
  while (opt_.adapt_feedback && reads_per_tick_ > 1 && wire(reads_per_tick_) > allowed) {
    --reads_per_tick_;
  }
  const hal::Nanos full = wire(n_);
  summary_.bus_budget_us = micros(wire(reads_per_tick_));
  // A servo follows its goal one period behind (the goal sent this tick is read back at once)
  // plus the time its feedback takes on the wire; a second period covers wake-up jitter.
  tracking_lag_s_ = 2.0 * seconds(period) + micros(wire(reads_per_tick_)) * 1e-6;
  summary_.servos_read_per_tick = reads_per_tick_;
  if (!joints_.empty()) {
    const std::uint8_t id = joints_.front().id;
    summary_.feedback_deadline_us = micros(bus_.reply_timeout(id, 8, 12));
    summary_.feedback_floor_us = micros(bus_.reply_floor(id, 8, 12));
  }
  if (link.samples > 0) {
    spdlog::info(
        "link: reply latency median {:.0f} us, p99 {:.0f} us over {} replies (beyond wire "
        "time and return delay); a feedback read's deadline {:.0f} us (floor {:.0f} us)",
        micros(link.latency_median), micros(link.latency_p99), link.samples,
        summary_.feedback_deadline_us, summary_.feedback_floor_us);
  }
  if (reads_per_tick_ < n_ && cfg_.loop.feedback == config::Feedback::kFull) {
    spdlog::warn(
        "full feedback needs {:.0f} us of wire a tick at {} bps (return delay {} us, measured "
        "latency {:.0f} us a reply), more than {:.0f}% of the {:.0f} us period: reading {} of "
        "{} servos a tick, round-robin (each servo every {:.0f} ms)",
        micros(full), baud, rd_us, micros(latency), kBusShareOfPeriod * 100, micros(period),
        reads_per_tick_, n_,
        seconds(period) * 1e3 * std::ceil(static_cast<double>(n_) / reads_per_tick_));
  } else {
    spdlog::info(
        "wire budget: {:.0f} us a tick ({} reads, {} Torque Enable every {} tick{}) of the "
        "{:.0f} us period at {} bps, return delay {} us{}",
        summary_.bus_budget_us, reads_per_tick_, torque_reads_per_tick_, torque_every_ticks_,
        torque_every_ticks_ == 1 ? "" : "s", micros(period), baud, rd_us,
        reads_per_tick_ < n_ ? " (round-robin feedback)" : "");
  }

  if (opt_.realtime_priority) {
    const auto& rt = realtime_.emplace(kLoopPriority).outcome();
    if (rt.fifo && rt.locked) {
      spdlog::info("{}", rt.message);
    } else {
      spdlog::warn("{}", rt.message);
    }
  }
  install_signals();
  sched_.start();
  // The gait starts on the first slot after the approach.
  approach_ticks_ = static_cast<std::int64_t>(std::ceil(approach_s_ / seconds(period))) + 1;
  start_approach(sched_.t0());
  next_status_ = sched_.t0() + std::chrono::seconds(1);
  last_batch_ = sched_.t0();
  console_window_start_ = sched_.t0();
  phase_ = opt_.wait_for_start ? Phase::kWaiting : Phase::kApproach;
  loop_begun_ = true;
  if (opt_.wait_for_start) {
    spdlog::info("holding the present pose until the console's POST /api/start");
  }
  spdlog::info("approach to the first pose: {:.2f} s at {:.0f} deg/s, then the gait at {:.0f} Hz",
               approach_s_, cfg_.loop.approach_speed_dps, cfg_.loop.rate_hz);
  return {};
}

void Robot::start_approach(hal::Nanos at) {
  approach_t0_ = at;
  gait_t0_ = approach_t0_ + approach_ticks_ * sched_.period();
}

void Robot::sample_goals(const TickTiming& timing) {
  if (phase_ == Phase::kApproach || phase_ == Phase::kWaiting) {
    // Waiting for the console's start: the approach's first point (the present pose) each tick.
    const double u =
        approach_s_ <= 0
            ? 1.0
            : std::clamp(seconds(timing.scheduled - approach_t0_) / approach_s_, 0.0, 1.0);
    const double speed = cfg_.loop.approach_speed_dps * kDegToRad;
    for (int j = 0; j < n_; ++j) {
      const auto k = static_cast<std::size_t>(j);
      goal_rad_[k] = approach_from_rad_[k] + u * (first_pose_rad_[k] - approach_from_rad_[k]);
      speed_radps_[k] = speed;
      // A joint that started outside its range is still on its way into it.
      track_allow_rad_[k] = approach_offset_rad_[k] + speed * tracking_lag_s_;
    }
    return;
  }
  live_.sample(std::min(last_t_s_, run_end_s_), sample_);
  for (int j = 0; j < n_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    goal_rad_[k] = sample_.phi_rad[k];
    speed_radps_[k] = sample_.dphi_radps[k] * kSpeedHeadroom;
    track_allow_rad_[k] = std::fabs(sample_.dphi_radps[k]) * tracking_lag_s_;
  }
}

bool Robot::send_goals() {
  // Last-line limit check: whatever computed a goal, one outside the joint range is never
  // encoded, never sent, and is an internal fault.
  for (int j = 0; j < n_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const auto& jm = joints_[k];
    const double g = goal_rad_[k];
    const std::int32_t u = std::isfinite(g) ? jm.rad_to_units(g) : -1;
    if (!(std::fabs(g) <= jm.limit_rad + 1e-9) || u < jm.min_units || u > jm.max_units) {
      monitor_.on_goal_out_of_range(j, g, last_t_s_);
      ++summary_.goals_refused;
      return false;
    }
    goal_units_[k] = static_cast<std::uint16_t>(u);
    const std::uint16_t speed = dxl::radps_to_speed(speed_radps_[k]);
    sync_data_[k] = {dxl::lo_byte(goal_units_[k]), dxl::hi_byte(goal_units_[k]),
                     dxl::lo_byte(speed), dxl::hi_byte(speed)};
    sync_entries_[k] = dxl::SyncEntry{jm.id, std::span<const std::uint8_t>(sync_data_[k])};
  }
  const std::span<const dxl::SyncEntry> entries(sync_entries_.data(), static_cast<std::size_t>(n_));
  auto w = bus_.sync_write(dxl::kGoalPosition.address, 4, entries);
  if (!w) {
    if (w.error() == BusError::kRefused) {
      // The driver's goal guard caught what this check did not: still an internal fault.
      ++summary_.goals_refused;
      monitor_.on_goal_out_of_range(0, goal_rad_[0], last_t_s_);
    } else {
      monitor_.on_bus_error(static_cast<int>(w.error()), last_t_s_);
    }
    return false;
  }
  last_sent_units_ = goal_units_;
  for (int j = 0; j < n_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    auto& js = summary_.joints[k];
    js.peak_goal_rad = std::max(js.peak_goal_rad, std::fabs(goal_rad_[k]));
  }
  return true;
}

void Robot::read_feedback(double t_s) {
  for (int r = 0; r < reads_per_tick_; ++r) {
    const int j = (rr_next_ + r) % n_;
    const auto k = static_cast<std::size_t>(j);
    const auto& jm = joints_[k];
    std::array<std::uint8_t, 6> b{};
    auto res = bus_.read(jm.id, dxl::kPresentPosition.address, b);
    if (!res) {
      if (res.error() == BusError::kPort || res.error() == BusError::kPin) {
        monitor_.on_bus_error(static_cast<int>(res.error()), t_s);
        break;
      }
      monitor_.on_missing(j, t_s);
      continue;
    }
    const std::uint16_t pos = dxl::get_u16(b[0], b[1]);
    const double dir = static_cast<double>(jm.direction);
    const double speed = dir * dxl::present_speed_to_radps(dxl::get_u16(b[2], b[3]));
    const double load = dir * dxl::load_to_nm(dxl::get_u16(b[4], b[5]));
    row_.pos_rad[k] = jm.units_to_rad(pos);
    row_.speed_radps[k] = speed;
    row_.load_nm[k] = load;
    row_.err[k] = res->error.raw;
    row_.have_feedback[k] = true;
    monitor_.on_reply(j, res->error.raw, load, t_s);
    if (any_goal_sent_) {
      const double off = std::fabs(row_.pos_rad[k] - goal_rad_[k]) - track_allow_rad_[k];
      monitor_.on_tracking(j, off, t_s);
      if (off > tracking_worst_rad_[k]) tracking_worst_rad_[k] = off;
    }
    auto& js = summary_.joints[k];
    js.peak_load_nm = std::max(js.peak_load_nm, std::fabs(load));
    status_peak_load_nm_ = std::max(status_peak_load_nm_, std::fabs(load));
  }
  rr_next_ = (rr_next_ + reads_per_tick_) % n_;
}

void Robot::check_torque(double t_s) {
  if (++torque_tick_ < torque_every_ticks_) return;
  torque_tick_ = 0;
  for (int r = 0; r < torque_reads_per_tick_; ++r) {
    const int j = torque_rr_next_;
    torque_rr_next_ = (torque_rr_next_ + 1) % n_;
    std::array<std::uint8_t, 1> b{};
    auto res = bus_.read(joints_[static_cast<std::size_t>(j)].id, dxl::kTorqueEnable.address, b);
    if (!res) {
      if (res.error() == BusError::kPort || res.error() == BusError::kPin) {
        monitor_.on_bus_error(static_cast<int>(res.error()), t_s);
        return;
      }
      monitor_.on_missing(j, t_s);
      continue;
    }
    monitor_.on_torque_enable(j, b[0] != 0, t_s);
  }
}

bool Robot::tick() {
  if (!loop_begun_ || phase_ == Phase::kDone || phase_ == Phase::kFault) return false;
  const TickTiming tm = sched_.wait_next();
  // Waiting for the start: the approach begins at this tick until the console says go.
  if (phase_ == Phase::kWaiting) start_approach(tm.scheduled);
  last_t_s_ = seconds(tm.scheduled - gait_t0_);
  if (opt_.console != nullptr) take_console_commands(tm);
  if (phase_ == Phase::kApproach && tm.scheduled >= gait_t0_) phase_ = Phase::kGait;

  if (opt_.handle_signals) {
    const int s = stop_requests();
    if (s != signals_seen_) {
      signals_seen_ = s;
      stop_requested_ = true;
      if (s >= 2 && stop_kind_ != StopKind::kAtOnce) {
        // A second signal: no more ramp, the policy at once where the robot is. A third one
        // finds the loop over and changes nothing.
        stop_kind_ = StopKind::kAtOnce;
        phase_ = Phase::kDone;
      }
    }
  }
  // `send`: this tick commands motion; `last_tick`: the loop ends after it.
  bool send = phase_ != Phase::kDone;
  bool last_tick = phase_ == Phase::kDone;
  if (relax_requested_) {
    // The console's emergency stop: nothing more is sent; finish() switches torque off now.
    phase_ = Phase::kDone;
    send = false;
    last_tick = true;
  } else if (stop_requested_ && (phase_ == Phase::kApproach || phase_ == Phase::kWaiting)) {
    // Not moving with the gait yet: the approach is slow already; hold where it is.
    if (stop_kind_ == StopKind::kNone) stop_kind_ = StopKind::kDuringApproach;
    phase_ = Phase::kDone;
    send = false;
    last_tick = true;
  } else if (stop_requested_ && phase_ == Phase::kGait) {
    if (last_t_s_ + stop_ramp_s_ < run_end_s_) {
      trajectory_->stop_at(last_t_s_, stop_ramp_s_);
      live_.stop_at(last_t_s_, stop_ramp_s_);
      run_end_s_ = last_t_s_ + stop_ramp_s_;
    }
    phase_ = Phase::kStopping;
    if (stop_kind_ == StopKind::kNone) stop_kind_ = StopKind::kRamp;
  }
  if ((phase_ == Phase::kGait || phase_ == Phase::kStopping) && last_t_s_ >= run_end_s_) {
    last_tick = true;  // this tick sends the rest pose
  }

  row_.have_feedback.fill(false);
  if (send) {
    sample_goals(tm);
    if (!monitor_.tripped()) (void)send_goals();
  }
  if (!monitor_.tripped()) read_feedback(last_t_s_);
  if (!monitor_.tripped()) check_torque(last_t_s_);

  const hal::Nanos busy = sched_.end_tick();
  if (sched_.budget_exceeded())
    monitor_.on_deadlines_exceeded(sched_.consecutive_misses(), last_t_s_);
  summary_.bus_us_per_tick_max = std::max(summary_.bus_us_per_tick_max, micros(busy));

  if (telemetry_ || opt_.console != nullptr) {
    row_.t_s = last_t_s_;
    for (int j = 0; j < n_; ++j) {
      row_.goal_rad[static_cast<std::size_t>(j)] = goal_rad_[static_cast<std::size_t>(j)];
    }
    row_.tick_us = micros(busy);
    row_.late_us = micros(tm.late);
    if (extra_columns_ > 0)
      opt_.telemetry_extra.sample(std::span(row_.extra.data(), extra_columns_));
  }
  if (opt_.console != nullptr) publish_console(tm, busy);
  if (telemetry_) {
    telemetry_->append(row_);
    if (tm.scheduled - last_batch_ >= kTelemetryBatch) {
      telemetry_->flush_batch();
      last_batch_ = tm.scheduled;
    }
    if (telemetry_->failed()) monitor_.on_telemetry_failed(last_t_s_);
  }
  if (opt_.on_tick) opt_.on_tick(last_t_s_);
  ++status_ticks_;
  status_worst_late_ = std::max(status_worst_late_, tm.late);

  if (monitor_.tripped()) {
    phase_ = Phase::kFault;
    return false;
  }
  if (last_tick) {
    phase_ = Phase::kDone;
    return false;
  }
  status_line_if_due();
  return true;
}

void Robot::status_line_if_due() {
  if (!opt_.status_line) return;
  const hal::Nanos now = clock_.now();
  if (now < next_status_) return;
  // Outside the tick's work: one line a second from the counters.
  const double window = 1.0 + seconds(now - next_status_);
  spdlog::info(
      "t {:7.2f} s  rate {:6.1f} Hz  worst late {:6.0f} us  peak load {:.2f} N·m  "
      "missing {}  faults {}",
      last_t_s_, static_cast<double>(status_ticks_) / window, micros(status_worst_late_),
      status_peak_load_nm_, monitor_.missing_total(), monitor_.tripped() ? 1 : 0);
  status_ticks_ = 0;
  status_worst_late_ = hal::Nanos{0};
  status_peak_load_nm_ = 0;
  next_status_ = now + std::chrono::seconds(1);
}

}  // namespace snake3::app
