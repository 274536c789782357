#include "runtime.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "config/gait_params.hpp"
#include "config/plan_advice.hpp"
#include "exit_codes.hpp"
#include "realtime.hpp"
#include "signals.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::app {
namespace {

using dxl::BusError;
using std::chrono::duration_cast;
using std::chrono::microseconds;

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Alarm Shutdown: the factory choice, overload (bit 5) + overheating (bit 2): the servo cuts
// its own torque on those, and reports the others only through the error byte.
constexpr std::uint8_t kAlarmShutdownBits = 0x24;
// A servo answers about 20 us after a request with return delay 0 (reference, "Timing").
constexpr std::uint32_t kTurnaroundUs = 20;
// Share of the period the bus may use; the rest is CPU time and wake-up jitter.
constexpr double kBusShareOfPeriod = 0.8;
// Moving Speed is set this much above the planned joint speed so the servo's own speed
// control never lags the trajectory it is asked to follow point by point.
constexpr double kSpeedHeadroom = 1.2;
// A stop (SIGINT, end of --duration) brings the amplitude to zero within this time (issue 5).
constexpr double kMaxStopRampS = 1.0;

double seconds(hal::Nanos d) {
  return std::chrono::duration<double>(d).count();
}
double micros(hal::Nanos d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

// Servos whose status return level is unknown before configuration answer READ at level >= 1.
constexpr std::uint8_t kStatusReturnLevel = 1;

}  // namespace

double JointMap::units_to_rad(std::uint16_t u) const {
  return static_cast<double>(direction) *
         (static_cast<double>(u) - dxl::kCenterPosition - static_cast<double>(offset)) /
         dxl::kUnitsPerRad;
}

std::int32_t JointMap::rad_to_units(double rad) const {
  return dxl::rad_to_position(static_cast<double>(direction) * rad) + offset;
}

std::vector<JointMap> joint_maps(const config::Config& cfg) {
  std::vector<JointMap> v;
  const double half_rad = cfg.limits.joint_range_deg / 2.0 * kDegToRad;
  for (const auto& s : cfg.servos) {
    JointMap j;
    j.id = static_cast<std::uint8_t>(s.id);
    j.offset = s.offset;
    j.direction = s.direction;
    j.limit_rad = half_rad;
    // Inside the range: round the lower end up and the upper end down (+-62.5 deg with the
    // default calibration: 512 -+ 213.1 units -> 299 and 725).
    const double centre = dxl::kCenterPosition + static_cast<double>(s.offset);
    const double lo = std::ceil(centre - half_rad * dxl::kUnitsPerRad - 1e-9);
    const double hi = std::floor(centre + half_rad * dxl::kUnitsPerRad + 1e-9);
    j.min_units = static_cast<std::uint16_t>(std::clamp(lo, 0.0, 1023.0));
    j.max_units = static_cast<std::uint16_t>(std::clamp(hi, 0.0, 1023.0));
    v.push_back(j);
  }
  return v;
}

hal::Nanos tick_wire_time(int servos, int reads, std::uint32_t baud,
                          std::uint32_t return_delay_us) {
  // SYNC_WRITE of L = 4 bytes (goal, speed) to N servos: LEN = 5N + 4, 5N + 8 bytes.
  const auto sync_bytes = static_cast<std::uint64_t>(5 * servos + 8);
  // READ(36, 6): an 8-byte request and a 12-byte status.
  const hal::Nanos one_read =
      hal::wire_time(8 + 12, baud) + microseconds(std::max(return_delay_us, kTurnaroundUs));
  return hal::wire_time(sync_bytes, baud) + reads * one_read;
}

Robot::Robot(hal::SerialPort& port, hal::Clock& clock, hal::DirectionPin& pin, config::Config cfg,
             RunOptions options)
    : port_(port),
      clock_(clock),
      pin_(pin),
      cfg_(std::move(cfg)),
      opt_(std::move(options)),
      bus_(port, clock, pin,
           dxl::BusOptions{.echo = cfg_.bus.echo,
                           .reply_margin = microseconds(cfg_.bus.reply_margin_us),
                           .retries = cfg_.bus.retries}),
      joints_(joint_maps(cfg_)),
      n_(static_cast<int>(joints_.size())),
      sched_(clock,
             duration_cast<hal::Nanos>(std::chrono::duration<double>(1.0 / cfg_.loop.rate_hz)),
             cfg_.loop.missed_deadline_budget),
      monitor_([this] {
        MonitorConfig m;
        m.joints = n_;
        for (int j = 0; j < n_ && j < kMonitorMaxJoints; ++j) {
          m.ids[static_cast<std::size_t>(j)] = joints_[static_cast<std::size_t>(j)].id;
        }
        m.load_limit_nm = cfg_.limits.max_torque_nm;
        m.overload_time_s = cfg_.loop.overload_time_s;
        return m;
      }()) {
  summary_.joints.resize(joints_.size());
  summary_.rate_target_hz = cfg_.loop.rate_hz;
  summary_.period_us = micros(sched_.period());
}

Robot::~Robot() {
  if (realtime_entered_) {
    RealtimeOutcome o;
    o.fifo = rt_fifo_;
    o.locked = rt_locked_;
    leave_realtime(o);
  }
}

StartupStatus Robot::open_and_check() {
  if (n_ < 1 || n_ > kMaxServos) {
    return fail(StartupError{2, fmt::format("servos: {} joints, 1..{} supported", n_, kMaxServos)});
  }
  const std::uint32_t baud =
      opt_.baud != 0 ? opt_.baud : static_cast<std::uint32_t>(cfg_.bus.baud_bps);
  if (!port_.is_open()) {
    if (auto st = port_.open(opt_.port_path, baud); !st) {
      return fail(StartupError{5, fmt::format("cannot open {} at {} bps: {}", opt_.port_path, baud,
                                              hal::to_string(st.error()))});
    }
  } else if (port_.baud() != baud) {
    if (auto st = port_.set_baud(baud); !st) {
      return fail(
          StartupError{5, fmt::format("cannot set {} bps: {}", baud, hal::to_string(st.error()))});
    }
  }
  std::vector<std::uint8_t> ids;
  for (const auto& j : joints_) ids.push_back(j.id);
  const auto hits = bus_.scan(ids);
  std::vector<int> missing;
  std::vector<std::string> wrong;
  for (const auto& j : joints_) {
    auto it = std::find_if(hits.begin(), hits.end(), [&](const auto& h) { return h.id == j.id; });
    if (it == hits.end()) {
      missing.push_back(j.id);
    } else if (it->model != dxl::kAx12ModelNumber) {
      wrong.push_back(fmt::format("ID {} is model {}", j.id, it->model));
    }
  }
  if (bus_.last_port_error() != hal::SerialError::kNotOpen && !port_.is_open()) {
    return fail(StartupError{5, fmt::format("port {} failed: {}", opt_.port_path,
                                            hal::to_string(bus_.last_port_error()))});
  }
  if (!missing.empty()) {
    return fail(
        StartupError{5, fmt::format("servo{} {} did not answer on {} at {} bps ({} of {} found)",
                                    missing.size() > 1 ? "s" : "", fmt::join(missing, ", "),
                                    opt_.port_path, baud, hits.size(), n_)});
  }
  if (!wrong.empty()) {
    return fail(StartupError{5, fmt::format("not an AX-12 (model {}): {}", dxl::kAx12ModelNumber,
                                            fmt::join(wrong, "; "))});
  }
  spdlog::info("found all {} servos (IDs {}) on {} at {} bps", n_, fmt::join(ids, ","),
               opt_.port_path, baud);
  return {};
}

StartupStatus Robot::configure_servos() {
  const auto rd_units =
      dxl::us_to_return_delay(static_cast<std::uint32_t>(cfg_.bus.return_delay_us));
  const auto torque_units = dxl::nm_to_torque_units(cfg_.limits.max_torque_nm);
  auto failure = [&](const JointMap& j, const std::string& what, BusError e) {
    return StartupError{5, fmt::format("servo {}: {}: {}", j.id, what, dxl::to_string(e))};
  };
  for (const auto& j : joints_) {
    const std::uint8_t id = j.id;
    // EEPROM 5..18: return delay, angle limits, temperature/voltage limits, max torque, status
    // return level, alarm LED, alarm shutdown (10 is reserved and reads 0).
    std::array<std::uint8_t, 14> ee{};
    auto r = bus_.read(id, dxl::kReturnDelayTime.address, ee);
    if (!r) {
      // A servo at status return level 0 answers PING only: tell the master, set level 1.
      bus_.set_status_return_level(id, 0);
      const std::array<std::uint8_t, 1> one{kStatusReturnLevel};
      (void)bus_.write(id, dxl::kStatusReturnLevel.address, one);
      ++eeprom_writes_;
      r = bus_.read(id, dxl::kReturnDelayTime.address, ee);
      if (!r) return fail(failure(j, "reading EEPROM", r.error()));
    }
    auto at = [&](const dxl::Register& reg) -> std::size_t {
      return static_cast<std::size_t>(reg.address - dxl::kReturnDelayTime.address);
    };
    bus_.set_status_return_level(id, ee[at(dxl::kStatusReturnLevel)]);
    bus_.set_return_delay(id, dxl::return_delay_to_us(ee[at(dxl::kReturnDelayTime)]));
    // Torque off first: the e-manual allows EEPROM writes only with torque off.
    const std::array<std::uint8_t, 1> zero{0};
    if (auto w = bus_.write(id, dxl::kTorqueEnable.address, zero); !w) {
      return fail(failure(j, "torque off", w.error()));
    }
    struct Want {
      const dxl::Register* reg;
      std::uint16_t value;
    };
    // The status return level goes last: until then every write is confirmed by a reply.
    const std::array<Want, 6> wants{{{&dxl::kReturnDelayTime, rd_units},
                                     {&dxl::kCwAngleLimit, j.min_units},
                                     {&dxl::kCcwAngleLimit, j.max_units},
                                     {&dxl::kMaxTorque, torque_units},
                                     {&dxl::kAlarmShutdown, kAlarmShutdownBits},
                                     {&dxl::kStatusReturnLevel, kStatusReturnLevel}}};
    auto current = [&](const Want& w) -> std::uint16_t {
      const std::size_t i = at(*w.reg);
      return w.reg->size == 2 ? dxl::get_u16(ee[i], ee[i + 1]) : ee[i];
    };
    for (const auto& w : wants) {
      if (current(w) == w.value) continue;  // EEPROM wears out: write only what differs
      std::array<std::uint8_t, 2> data{dxl::lo_byte(w.value), dxl::hi_byte(w.value)};
      auto res = bus_.write(id, w.reg->address, std::span(data.data(), w.reg->size));
      ++eeprom_writes_;
      // A lost confirmation (a late reply on a loaded host) is not a failed write: the
      // register is read to see whether it took, and written once more only if not.
      for (int attempt = 0; !res && res.error() == BusError::kTimeout && attempt < cfg_.bus.retries;
           ++attempt) {
        std::array<std::uint8_t, 2> now{};
        if (auto rr = bus_.read(id, w.reg->address, std::span(now.data(), w.reg->size));
            rr && (w.reg->size == 2 ? dxl::get_u16(now[0], now[1]) : now[0]) == w.value) {
          res = dxl::Reply{};
          break;
        }
        res = bus_.write(id, w.reg->address, std::span(data.data(), w.reg->size));
        ++eeprom_writes_;
      }
      if (!res) return fail(failure(j, fmt::format("writing {}", w.reg->name), res.error()));
      if (res->replied && res->error.any()) {
        return fail(StartupError{5, fmt::format("servo {}: writing {} = {}: error {}", id,
                                                w.reg->name, w.value, res->error.to_string())});
      }
      spdlog::debug("servo {}: {} {} -> {}", id, w.reg->name, current(w), w.value);
    }
    // Read back and verify everything written.
    std::array<std::uint8_t, 14> back{};
    if (auto rb = bus_.read(id, dxl::kReturnDelayTime.address, back); !rb) {
      return fail(failure(j, "reading back EEPROM", rb.error()));
    }
    ee = back;
    for (const auto& w : wants) {
      if (current(w) != w.value) {
        return fail(StartupError{5, fmt::format("servo {}: {} reads back {}, expected {}", id,
                                                w.reg->name, current(w), w.value)});
      }
    }
    // RAM: Torque Limit from the same torque (it is reset to Max Torque at power-on anyway).
    std::array<std::uint8_t, 2> tl{dxl::lo_byte(torque_units), dxl::hi_byte(torque_units)};
    if (auto w = bus_.write(id, dxl::kTorqueLimit.address, tl); !w) {
      return fail(failure(j, "writing Torque Limit", w.error()));
    }
    bus_.set_goal_limits(id, j.min_units, j.max_units);
  }
  summary_.eeprom_writes = eeprom_writes_;
  spdlog::info(
      "servos configured: angle limits {}..{} (joint 1), max torque {} units, return "
      "delay {} us, status return level 1; {} EEPROM register writes",
      joints_[0].min_units, joints_[0].max_units, torque_units, dxl::return_delay_to_us(rd_units),
      eeprom_writes_);
  return {};
}

StartupStatus Robot::plan_gait() {
  auto inputs = config::to_gait(cfg_);
  if (!inputs) return fail(StartupError{2, inputs.error().describe()});
  const auto& rp = inputs->robot;
  auto& gp = inputs->gait;
  if (static_cast<int>(joints_.size()) != rp.links - 1) {
    return fail(StartupError{2, fmt::format("servos: {} entries for {} links (need {})",
                                            joints_.size(), rp.links, rp.links - 1)});
  }
  // The run length: --duration replaces the continuous profile's run length (its end ramp then
  // brings the robot to rest at that time); the paper profile keeps its T and is cut short by a
  // stop ramp when --duration is shorter.
  double cut_s = gait::Trajectory::kNever;
  if (opt_.duration_s >= 0) {
    if (gp.profile == gait::Profile::kContinuous) {
      gp.duration_s = opt_.duration_s;
    } else {
      cut_s = opt_.duration_s;
    }
  }
  if (auto e = gait::validate(rp, gp)) return fail(StartupError{2, *e});
  const auto& contact = inputs->contact;
  const auto& lim = inputs->limits;
  const auto p = gait::plan(rp, gp, contact, lim, cfg_.loop.rate_hz);
  if (p.violation) {
    // A joint-range refusal stands even without the plan check: those goals could never be
    // sent (the last-line check below refuses them).
    if (opt_.plan_check || p.violation->kind == gait::Violation::Kind::kJointRange) {
      return fail(StartupError{4, config::describe(*p.violation)});
    }
    spdlog::warn("--no-plan-check: the planner refuses this gait ({}); running it anyway",
                 config::describe(*p.violation));
  }
  predicted_peak_nm_.assign(joints_.size(), 0.0);
  const auto& peaks = p.plan.peaks();
  for (std::size_t j = 0; j < joints_.size() && j < peaks.size(); ++j) {
    predicted_peak_nm_[j] = peaks[j].torque_nm;
    summary_.joints[j].peak_predicted_torque_nm = peaks[j].torque_nm;
  }
  trajectory_ = std::make_unique<gait::Trajectory>(rp, gp);
  plan_ = std::make_unique<gait::Plan>(p.plan);
  stop_ramp_s_ =
      std::min(kMaxStopRampS, gp.profile == gait::Profile::kContinuous ? gp.ramp_s : kMaxStopRampS);
  run_end_s_ = trajectory_->end_time_s();
  if (cut_s < run_end_s_) {
    trajectory_->stop_at(std::max(0.0, cut_s - stop_ramp_s_), stop_ramp_s_);
    run_end_s_ = cut_s;
  }
  spdlog::info(
      "gait planned: {} samples, peak predicted torque {:.3f} N·m (limit {:.2f}); run "
      "length {}",
      p.plan.size(), *std::max_element(predicted_peak_nm_.begin(), predicted_peak_nm_.end()),
      lim.usable_torque_nm(),
      std::isinf(run_end_s_) ? std::string("until stopped") : fmt::format("{:.2f} s", run_end_s_));
  return {};
}

StartupStatus Robot::activate() {
  const double approach_radps = cfg_.loop.approach_speed_dps * kDegToRad;
  const std::uint16_t approach_units = dxl::radps_to_speed(approach_radps);
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const auto& jm = joints_[j];
    std::array<std::uint8_t, 2> pos{};
    auto r = bus_.read(jm.id, dxl::kPresentPosition.address, pos);
    if (!r) {
      return fail(StartupError{5, fmt::format("servo {}: reading present position: {}", jm.id,
                                              dxl::to_string(r.error()))});
    }
    const std::uint16_t present = dxl::get_u16(pos[0], pos[1]);
    // A joint outside its range starts from the nearest end of it (the servo then moves there
    // at the approach speed).
    const auto start = std::clamp(present, jm.min_units, jm.max_units);
    approach_from_rad_[j] = jm.units_to_rad(start);
    goal_units_[j] = start;
    sync_data_[j] = {dxl::lo_byte(start), dxl::hi_byte(start), dxl::lo_byte(approach_units),
                     dxl::hi_byte(approach_units)};
    sync_entries_[j] = dxl::SyncEntry{jm.id, std::span<const std::uint8_t>(sync_data_[j])};
  }
  // Goal = where each joint is, before torque on: the servo would otherwise jump to whatever
  // its Goal Position register held.
  const std::span<const dxl::SyncEntry> entries(sync_entries_.data(), joints_.size());
  if (auto w = bus_.sync_write(dxl::kGoalPosition.address, 4, entries); !w) {
    return fail(StartupError{5, fmt::format("initial goals: {}", dxl::to_string(w.error()))});
  }
  last_sent_units_ = goal_units_;
  any_goal_sent_ = true;
  std::array<std::array<std::uint8_t, 1>, kMaxServos> on{};
  std::array<dxl::SyncEntry, kMaxServos> on_entries{};
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    on[j][0] = 1;
    on_entries[j] = dxl::SyncEntry{joints_[j].id, std::span<const std::uint8_t>(on[j])};
  }
  if (auto w = bus_.sync_write(dxl::kTorqueEnable.address, 1,
                               std::span<const dxl::SyncEntry>(on_entries.data(), joints_.size()));
      !w) {
    return fail(StartupError{5, fmt::format("torque on: {}", dxl::to_string(w.error()))});
  }
  spdlog::info("torque on");
  return {};
}

StartupStatus Robot::begin_loop() {
  if (!opt_.telemetry_path.empty()) {
    const auto& extra = opt_.telemetry_extra;
    if (!extra.empty() && !extra.sample) {
      return fail(StartupError{2, "telemetry: extra columns without a sampler"});
    }
    std::string err;
    telemetry_ =
        TelemetryWriter::open(opt_.telemetry_path, n_, opt_.lossless_telemetry, err, extra.columns);
    if (!telemetry_) return fail(StartupError{2, err});
    extra_columns_ = extra.columns.size();
  }
  // The first pose and the approach to it at approach_speed_dps.
  trajectory_->sample(0.0, sample_);
  const double approach_radps = cfg_.loop.approach_speed_dps * kDegToRad;
  double worst = 0;
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    first_pose_rad_[j] = sample_.phi_rad[j];
    worst = std::max(worst, std::fabs(first_pose_rad_[j] - approach_from_rad_[j]));
  }
  approach_s_ = worst / approach_radps;

  // Wire budget at the configured baud and return delay; round-robin when full feedback does
  // not fit the period.
  const auto baud =
      port_.baud() != 0 ? port_.baud() : static_cast<std::uint32_t>(cfg_.bus.baud_bps);
  const auto rd_us = static_cast<std::uint32_t>(cfg_.bus.return_delay_us);
  const hal::Nanos period = sched_.period();
  const auto allowed = duration_cast<hal::Nanos>(period * kBusShareOfPeriod);
  reads_per_tick_ = n_;
  if (cfg_.loop.feedback == config::Feedback::kRoundRobin) reads_per_tick_ = 1;
  while (opt_.adapt_feedback && reads_per_tick_ > 1 &&
         tick_wire_time(n_, reads_per_tick_, baud, rd_us) > allowed) {
    --reads_per_tick_;
  }
  const hal::Nanos full = tick_wire_time(n_, n_, baud, rd_us);
  summary_.bus_budget_us = micros(tick_wire_time(n_, reads_per_tick_, baud, rd_us));
  summary_.servos_read_per_tick = reads_per_tick_;
  if (reads_per_tick_ < n_ && cfg_.loop.feedback == config::Feedback::kFull) {
    spdlog::warn(
        "full feedback needs {:.0f} us of wire a tick at {} bps (return delay {} us), more "
        "than {:.0f}% of the {:.0f} us period: reading {} of {} servos a tick, round-robin",
        micros(full), baud, rd_us, kBusShareOfPeriod * 100, micros(period), reads_per_tick_, n_);
  } else {
    spdlog::info(
        "wire budget: {:.0f} us a tick ({} reads) of the {:.0f} us period at {} bps, "
        "return delay {} us{}",
        summary_.bus_budget_us, reads_per_tick_, micros(period), baud, rd_us,
        reads_per_tick_ < n_ ? " (round-robin feedback)" : "");
  }

  if (opt_.realtime_priority) {
    const auto rt = enter_realtime(50);
    realtime_entered_ = true;
    rt_fifo_ = rt.fifo;
    rt_locked_ = rt.locked;
    if (rt.fifo && rt.locked) {
      spdlog::info("{}", rt.message);
    } else {
      spdlog::warn("{}", rt.message);
    }
  }
  if (opt_.handle_signals && !signals_installed_) {
    clear_stop_requests();
    signals_installed_ = install_stop_signals();
    if (!signals_installed_) spdlog::warn("cannot install SIGINT/SIGTERM handlers");
  }
  sched_.start();
  approach_t0_ = sched_.t0();
  // The gait starts on the first slot after the approach.
  const auto approach_ticks =
      static_cast<std::int64_t>(std::ceil(approach_s_ / seconds(period))) + 1;
  gait_t0_ = approach_t0_ + approach_ticks * period;
  next_status_ = approach_t0_ + std::chrono::seconds(1);
  phase_ = Phase::kApproach;
  loop_begun_ = true;
  spdlog::info("approach to the first pose: {:.2f} s at {:.0f} deg/s, then the gait at {:.0f} Hz",
               approach_s_, cfg_.loop.approach_speed_dps, cfg_.loop.rate_hz);
  return {};
}

void Robot::sample_goals(const TickTiming& timing) {
  if (phase_ == Phase::kApproach) {
    const double u =
        approach_s_ <= 0
            ? 1.0
            : std::clamp(seconds(timing.scheduled - approach_t0_) / approach_s_, 0.0, 1.0);
    const double speed = cfg_.loop.approach_speed_dps * kDegToRad;
    for (int j = 0; j < n_; ++j) {
      const auto k = static_cast<std::size_t>(j);
      goal_rad_[k] = approach_from_rad_[k] + u * (first_pose_rad_[k] - approach_from_rad_[k]);
      speed_radps_[k] = speed;
    }
    return;
  }
  trajectory_->sample(std::min(last_t_s_, run_end_s_), sample_);
  for (int j = 0; j < n_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    goal_rad_[k] = sample_.phi_rad[k];
    speed_radps_[k] = sample_.dphi_radps[k] * kSpeedHeadroom;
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
    auto& js = summary_.joints[k];
    js.peak_load_nm = std::max(js.peak_load_nm, std::fabs(load));
    status_peak_load_nm_ = std::max(status_peak_load_nm_, std::fabs(load));
  }
  rr_next_ = (rr_next_ + reads_per_tick_) % n_;
}

bool Robot::tick() {
  if (!loop_begun_ || phase_ == Phase::kDone || phase_ == Phase::kFault) return false;
  const TickTiming tm = sched_.wait_next();
  last_t_s_ = seconds(tm.scheduled - gait_t0_);
  if (phase_ == Phase::kApproach && tm.scheduled >= gait_t0_) phase_ = Phase::kGait;

  if (opt_.handle_signals) {
    const int s = stop_requests();
    if (s != signals_seen_) {
      signals_seen_ = s;
      stop_requested_ = true;
      if (s >= 2) phase_ = Phase::kDone;  // a second signal: stop where we are
    }
  }
  // `send`: this tick commands motion; `last_tick`: the loop ends after it.
  bool send = phase_ != Phase::kDone;
  bool last_tick = phase_ == Phase::kDone;
  if (stop_requested_ && phase_ == Phase::kApproach) {
    // Not moving with the gait yet: the approach is slow already; hold where it is.
    phase_ = Phase::kDone;
    send = false;
    last_tick = true;
  } else if (stop_requested_ && phase_ == Phase::kGait) {
    if (last_t_s_ + stop_ramp_s_ < run_end_s_) {
      trajectory_->stop_at(last_t_s_, stop_ramp_s_);
      run_end_s_ = last_t_s_ + stop_ramp_s_;
    }
    phase_ = Phase::kStopping;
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

  const hal::Nanos busy = sched_.end_tick();
  if (sched_.budget_exceeded())
    monitor_.on_deadlines_exceeded(sched_.consecutive_misses(), last_t_s_);
  summary_.bus_us_per_tick_max = std::max(summary_.bus_us_per_tick_max, micros(busy));

  if (telemetry_) {
    row_.t_s = last_t_s_;
    for (int j = 0; j < n_; ++j) {
      row_.goal_rad[static_cast<std::size_t>(j)] = goal_rad_[static_cast<std::size_t>(j)];
    }
    row_.tick_us = micros(busy);
    row_.late_us = micros(tm.late);
    if (extra_columns_ > 0)
      opt_.telemetry_extra.sample(std::span(row_.extra.data(), extra_columns_));
    telemetry_->append(row_);
  }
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

std::string Robot::describe_fault() const {
  const Fault& f = monitor_.fault();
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
      what = fmt::format("{} ({})", dxl::to_string(static_cast<BusError>(f.code)),
                         hal::to_string(bus_.last_port_error()));
      break;
    case FaultKind::kDeadlines:
      who = "loop";
      what = fmt::format("{} missed deadlines in a row (budget {})", static_cast<int>(f.value),
                         cfg_.loop.missed_deadline_budget);
      break;
    case FaultKind::kOverload:
      what = fmt::format("measured load {:.2f} N·m above {:.2f} N·m for more than {:.2f} s",
                         f.value, cfg_.limits.max_torque_nm, cfg_.loop.overload_time_s);
      break;
    case FaultKind::kGoalOutOfRange:
      what = fmt::format("goal {:.4f} rad outside +-{:.4f} rad, not sent (internal fault)", f.value,
                         joints_[static_cast<std::size_t>(std::max(f.joint - 1, 0))].limit_rad);
      break;
    case FaultKind::kNone:
      what = "none";
      break;
  }
  return fmt::format("{}: {}: {} at t = {:.3f} s", who, to_string(f.kind), what, f.t_s);
}

void Robot::apply_policy(bool fault) {
  const bool relax = cfg_.loop.on_fault == config::OnFault::kRelax;
  const std::array<std::uint8_t, 1> zero{0};
  if (relax) {
    // Broadcast: every servo executes it, none replies; sent twice in case one was lost.
    for (int i = 0; i < 2; ++i)
      (void)bus_.write(dxl::kBroadcastId, dxl::kTorqueEnable.address, zero);
    spdlog::info("policy relax: torque off on all servos");
    return;
  }
  // hold: the last safe pose, torque on, for the healthy servos; a faulted servo is relaxed.
  std::size_t healthy = 0;
  std::array<dxl::SyncEntry, kMaxServos> entries{};
  std::array<std::array<std::uint8_t, 4>, kMaxServos> data{};
  const auto hold_speed = dxl::radps_to_speed(cfg_.loop.approach_speed_dps * kDegToRad);
  std::vector<int> relaxed;
  for (int j = 0; j < n_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (fault && monitor_.joint_faulted(j)) {
      (void)bus_.write(joints_[k].id, dxl::kTorqueEnable.address, zero);
      relaxed.push_back(joints_[k].id);
      continue;
    }
    if (!any_goal_sent_) continue;
    data[healthy] = {dxl::lo_byte(last_sent_units_[k]), dxl::hi_byte(last_sent_units_[k]),
                     dxl::lo_byte(hold_speed), dxl::hi_byte(hold_speed)};
    entries[healthy] = dxl::SyncEntry{joints_[k].id, std::span<const std::uint8_t>(data[healthy])};
    ++healthy;
  }
  if (healthy > 0) {
    (void)bus_.sync_write(dxl::kGoalPosition.address, 4,
                          std::span<const dxl::SyncEntry>(entries.data(), healthy));
  }
  if (relaxed.empty()) {
    spdlog::info("policy hold: {} servos hold the last pose with torque on", healthy);
  } else {
    spdlog::info("policy hold: {} servos hold the last pose; torque off on servo {}", healthy,
                 fmt::join(relaxed, ", "));
  }
}

int Robot::finish() {
  if (realtime_entered_) {
    RealtimeOutcome o;
    o.fifo = rt_fifo_;
    o.locked = rt_locked_;
    leave_realtime(o);
    realtime_entered_ = false;
  }
  if (signals_installed_) {
    restore_stop_signals();
    signals_installed_ = false;
  }
  const bool fault = monitor_.tripped();
  if (fault) {
    summary_.fault = monitor_.fault();
    summary_.fault_text = describe_fault();
    spdlog::error("fault: {}", summary_.fault_text);
  }
  if (loop_begun_) apply_policy(fault);
  if (telemetry_) {
    if (!telemetry_->close()) spdlog::error("telemetry: writing {} failed", telemetry_->path());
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
  summary_.missed_deadlines = sched_.total_misses();
  summary_.bus_us_per_tick_mean =
      summary_.ticks > 0 ? micros(sched_.total_busy()) / static_cast<double>(summary_.ticks) : 0;
  summary_.bus = bus_.stats();
  summary_.parser_checksum_errors = bus_.parser_stats().checksum_errors;
  if (fault) {
    summary_.outcome = "fault";
    summary_.exit_code = 3;
  } else if (stop_requested_) {
    summary_.outcome = "stopped by signal, at rest";
    summary_.exit_code = 0;
  } else {
    summary_.outcome = "finished";
    summary_.exit_code = 0;
  }
  return summary_.exit_code;
}

int Robot::run() {
  // SIGINT/SIGTERM are caught from the first step, not only once the loop runs: planning a long
  // gait takes seconds on the ARM9 (minutes under qemu), and the default action would kill the
  // process mid start-up, possibly between torque on and the loop. A stop before torque on ends
  // the start-up there (exit 0, the servos never powered); one after it is seen by the loop's
  // first tick, which brings the robot to rest as always.
  if (opt_.handle_signals) {
    clear_stop_requests();
    signals_installed_ = install_stop_signals();
    if (!signals_installed_) spdlog::warn("cannot install SIGINT/SIGTERM handlers");
  }
  auto end_startup = [&](int rc) {
    if (signals_installed_) {
      restore_stop_signals();
      signals_installed_ = false;
    }
    return summary_.exit_code = rc;
  };
  auto step = [&](StartupStatus st) {
    if (!st) spdlog::error("{}", st.error().message);
    return st ? 0 : st.error().exit_code;
  };
  auto stopped_before_torque = [&] {
    if (!signals_installed_ || stop_requests() == 0) return false;
    summary_.outcome = "stopped by signal during start-up, torque never enabled";
    spdlog::info("stop signal during start-up: torque was never enabled");
    return true;
  };
  if (int rc = step(open_and_check())) return end_startup(rc);
  if (stopped_before_torque()) return end_startup(kExitOk);
  if (int rc = step(configure_servos())) return end_startup(rc);
  if (stopped_before_torque()) return end_startup(kExitOk);
  if (int rc = step(plan_gait())) return end_startup(rc);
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
