// The loop stage of the runtime: begin_loop() (telemetry, wire budget, real time, the
// schedule) and the tick: sample the goals, the last-line range check, one SYNC_WRITE, the
// feedback reads, the fault monitor, one telemetry row. The tick never allocates, throws or
// logs; the once-a-second status line runs between ticks.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "cli/exit_codes.hpp"
#include "run/runtime.hpp"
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
// A tick's reads end within this share of the period: a read that could not end by then is
// not started (the next tick's goals go out on time whatever the replies do); the rest of the
// period is the tick's own work after its reads and the next tick's wake-up.
constexpr double kReadsEndOfPeriod = 0.9;
// Supervision bounds: every servo's Torque Enable read (answered or missing) at least every
// kTorqueBoundChecks check periods, its feedback at least every kFeedbackBoundCycles
// round-robin cycles and never less than kMinFeedbackBoundS; beyond either, a fault.
constexpr double kTorqueBoundChecks = 2.0;
constexpr double kFeedbackBoundCycles = 4.0;
constexpr double kMinFeedbackBoundS = 0.5;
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
  telemetry_ = TelemetryWriter::open(opt_.telemetry_path, n_, opt_.lossless_telemetry, err,
                                     extra.columns, opt_.telemetry_inputs);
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
  read_window_ = duration_cast<hal::Nanos>(period * kReadsEndOfPeriod);
  const double feedback_cycle_s =
      seconds(period) * std::ceil(static_cast<double>(n_) / std::max(reads_per_tick_, 1));
  monitor_.set_supervision_bounds(
      std::max(kMinFeedbackBoundS, kFeedbackBoundCycles * feedback_cycle_s),
      kTorqueBoundChecks * kTorqueCheckPeriodS);
  if (!joints_.empty()) {
    const std::uint8_t id = joints_.front().id;
    summary_.feedback_deadline_us = micros(bus_.reply_timeout(id, 8, 12));
    summary_.feedback_floor_us = micros(bus_.reply_floor(id, 8, 12));
    // A floor (bus.reply_margin_us, the OS latency, the wire) longer than the tick's share for
    // reads leaves no read that could ever be bounded by the period: every one would be
    // skipped and no servo supervised. Such a configuration (an emulated board under qemu, a
    // margin raised by hand) gets reads that are not bounded: a slow reply makes the tick late
    // and counts toward loop.missed_deadline_budget, as it did before reads were bounded.
    if (const hal::Nanos floor = bus_.reply_floor(id, 8, 12); floor > read_window_) {
      spdlog::warn(
          "reads not bounded by the period: a feedback read needs at least {} us (bus.reply_margin_"
          "us, the OS latency and the wire), more than the {} us a tick leaves for reads at {:.0f} "
          "Hz; slow replies will make ticks late (lower loop.rate_hz or the margin)",
          micros(floor), micros(read_window_), 1.0 / seconds(period));
      read_window_ = kUnboundedReadWindow;
    }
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
      // Every goal is inside its range (checked above): the driver's rate guard refused a step
      // faster than the joint speed limit. Named by the joint with the largest step.
      ++summary_.goals_refused;
      int worst = 0;
      int worst_step = -1;
      for (int j = 0; j < n_; ++j) {
        const auto k = static_cast<std::size_t>(j);
        const int step = std::abs(static_cast<int>(goal_units_[k]) - last_sent_units_[k]);
        if (step > worst_step) {
          worst_step = step;
          worst = j;
        }
      }
      monitor_.on_goal_too_fast(worst, worst_step / dxl::kUnitsPerRad, last_t_s_);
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
  if (out_of_time_) {
    summary_.feedback_reads_skipped += reads_per_tick_;
    return;
  }
  int done = 0;  // servos whose read finished (answered or missing): the round-robin moves on
  for (int r = 0; r < reads_per_tick_; ++r) {
    const int j = (rr_next_ + r) % n_;
    const auto k = static_cast<std::size_t>(j);
    const auto& jm = joints_[k];
    std::array<std::uint8_t, 6> b{};
    auto res = bus_.read(jm.id, dxl::kPresentPosition.address, b, read_limit_);
    if (!res) {
      if (res.error() == BusError::kNoTime) {
        // Not read this tick (not started, or an attempt failed and its retry had no time
        // left): never a missing reply. This servo is the first one read next tick.
        summary_.feedback_reads_skipped += reads_per_tick_ - r;
        out_of_time_ = true;
        break;
      }
      if (res.error() == BusError::kPort || res.error() == BusError::kPin) {
        monitor_.on_bus_error(static_cast<int>(res.error()), t_s);
        break;
      }
      ++done;
      monitor_.on_read(j, ReadKind::kFeedback, t_s);
      monitor_.on_missing(j, t_s);
      continue;
    }
    ++done;
    monitor_.on_read(j, ReadKind::kFeedback, t_s);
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
  rr_next_ = (rr_next_ + done) % n_;
}

void Robot::check_torque(double t_s) {
  if (!torque_overdue_ && ++torque_tick_ < torque_every_ticks_) return;
  torque_tick_ = 0;
  torque_overdue_ = false;
  if (out_of_time_) {
    summary_.torque_reads_skipped += torque_reads_per_tick_;
    torque_overdue_ = true;
    return;
  }
  for (int r = 0; r < torque_reads_per_tick_; ++r) {
    const int j = torque_rr_next_;
    std::array<std::uint8_t, 1> b{};
    auto res = bus_.read(joints_[static_cast<std::size_t>(j)].id, dxl::kTorqueEnable.address, b,
                         read_limit_);
    if (!res && res.error() == BusError::kNoTime) {
      // Not read this tick (not started, or no time to retry): due again next tick, read
      // before the feedback then.
      summary_.torque_reads_skipped += torque_reads_per_tick_ - r;
      torque_overdue_ = true;
      out_of_time_ = true;
      return;
    }
    torque_rr_next_ = (torque_rr_next_ + 1) % n_;
    if (!res) {
      if (res.error() == BusError::kPort || res.error() == BusError::kPin) {
        monitor_.on_bus_error(static_cast<int>(res.error()), t_s);
        return;
      }
      monitor_.on_read(j, ReadKind::kTorqueEnable, t_s);
      monitor_.on_missing(j, t_s);
      continue;
    }
    monitor_.on_read(j, ReadKind::kTorqueEnable, t_s);
    monitor_.on_torque_enable(j, b[0] != 0, t_s);
  }
}

bool Robot::tick() {
  if (!loop_begun_ || phase_ == Phase::kDone || phase_ == Phase::kFault) return false;
  const TickTiming tm = sched_.wait_next();
  // Waiting for the start: the approach begins at this tick until the console says go.
  if (phase_ == Phase::kWaiting) start_approach(tm.scheduled);
  last_t_s_ = seconds(tm.scheduled - gait_t0_);
  // The loop was away longer than loop.max_stall_s (stopped, swapped, starved): the trajectory
  // at the slot the clock jumped to may be far from the last goal sent. Nothing is sampled or
  // sent: a fault, and the policy holds the last goal (where the servos went meanwhile).
  if (tm.stalled) monitor_.on_stall(seconds(tm.gap), last_t_s_);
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
    if (stop_kind_ == StopKind::kNone) {
      stop_kind_ = phase_ == Phase::kWaiting ? StopKind::kWhileWaiting : StopKind::kDuringApproach;
    }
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
  if (!monitor_.tripped() && (phase_ == Phase::kGait || phase_ == Phase::kStopping)) {
    run_maneuvers(seconds(sched_.period()));
  }
  // A tick that found a fault (a stall) samples nothing: the goals stay the last ones sent.
  if (send && !monitor_.tripped()) {
    sample_goals(tm);
    (void)send_goals();
  }
  // The reads end by read_limit_, whatever the replies do: one that could not is not started.
  // A Torque Enable read that had no time last tick goes first.
  // Once one read had no time, the tick's other reads are skipped too: a read in what is
  // left could only be a probe cut to a sliver, and its late reply would owe the next tick's
  // first read a quiet wait, a loop in which a slow link's servo goes unread.
  read_limit_ = tm.scheduled + read_window_;
  out_of_time_ = false;
  const bool torque_first = torque_overdue_;
  if (torque_first && !monitor_.tripped()) check_torque(last_t_s_);
  if (!monitor_.tripped()) read_feedback(last_t_s_);
  if (!torque_first && !monitor_.tripped()) check_torque(last_t_s_);
  if (!monitor_.tripped()) monitor_.check_supervision(last_t_s_);
  measure_lift();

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
