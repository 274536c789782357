// The planning stage of the runtime: the run's options and the configured gait checked before
// the bus is touched (exit 2), the gait through the planner's bounded check with the configured
// limits (refused: exit 4), the trajectory the loop samples every tick, the run length.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "cli/exit_codes.hpp"
#include "run/runtime.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/maneuver_plan.hpp"
#include "snake3/config/plan_advice.hpp"
#include "snake3/config/terrain_plan.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::app {
namespace {

// A stop (SIGINT, end of --duration) brings the amplitude to zero within this time.
constexpr double kMaxStopRampS = 1.0;

}  // namespace

std::optional<std::string> validate_run(const config::Config& cfg, const RunOptions& opt) {
  const double rate = cfg.loop.rate_hz;
  if (!(rate >= kMinRunRateHz && rate <= kMaxRunRateHz)) {
    return fmt::format("--rate / loop.rate_hz: {:g} Hz is outside {:g}..{:g} Hz", rate,
                       kMinRunRateHz, kMaxRunRateHz);
  }
  const double d = opt.duration_s;
  if (d != kConfiguredDuration && !(std::isfinite(d) && d > 0)) {
    return fmt::format("--duration: {:g} s is not a finite number of seconds > 0", d);
  }
  if (d != kConfiguredDuration && cfg.gait.profile == config::Profile::kContinuous &&
      2 * cfg.gait.ramp_s > d) {
    return fmt::format(
        "gait.ramp ({:g} s) is longer than half of the run (--duration {:g} s): the amplitude "
        "ramps up and down within the run; shorten gait.ramp to {:g} s or run longer",
        cfg.gait.ramp_s, d, 0.5 * d);
  }
  return std::nullopt;
}

StartupStatus Robot::plan_gait() {
  if (auto e = validate_run(cfg_, opt_)) return fail(StartupError{kExitUsage, *e});
  auto inputs = config::to_gait(cfg_);
  if (!inputs) return fail(StartupError{kExitUsage, inputs.error().describe()});
  const auto& rp = inputs->robot;
  auto& gp = inputs->gait;
  if (static_cast<int>(joints_.size()) != rp.links - 1) {
    return fail(StartupError{kExitUsage, fmt::format("servos: {} entries for {} links (need {})",
                                                     joints_.size(), rp.links, rp.links - 1)});
  }
  // The run length: --duration replaces the continuous profile's run length (its end ramp then
  // brings the robot to rest at that time); the paper profile keeps its T and is cut short by a
  // stop ramp when --duration is shorter.
  double cut_s = gait::Trajectory::kNever;
  if (opt_.duration_s != kConfiguredDuration) {
    if (gp.profile == gait::Profile::kContinuous) {
      gp.duration_s = opt_.duration_s;
    } else {
      cut_s = opt_.duration_s;
    }
  }
  if (auto e = gait::validate_ranges(rp, gp)) return fail(StartupError{kExitUsage, *e});
  stop_ramp_s_ =
      std::min(kMaxStopRampS, gp.profile == gait::Profile::kContinuous ? gp.ramp_s : kMaxStopRampS);
  // The check covers the run as it will be sampled: its cut and the stop ramp a signal uses.
  gait::RunSpan span;
  span.cut_s = cut_s;
  span.stop_ramp_s = stop_ramp_s_;
  const auto& lim = inputs->limits;
  // A stop signal during planning ends it at once: run() then sees the signal and ends the
  // start-up before the bus is touched ("stop signal during start-up").
  gait::Cancel cancel;
  if (signals_) cancel = [] { return stop_requests() > 0; };
  // On the board a long gait takes seconds to check: say so before, not only after.
  spdlog::info("planning: checking the gait against the limits");
  const gait::Check c = gait::check(rp, gp, inputs->contact, lim, span, cancel);
  if (c.cancelled) {
    spdlog::info("planning stopped by a signal after {} samples", c.samples);
    return {};
  }
  if (c.violation) {
    // A joint-range refusal stands even without the plan check: those goals could never be
    // sent (the last-line check before every goal refuses them).
    if (opt_.plan_check || c.violation->kind == gait::Violation::Kind::kJointRange) {
      return fail(StartupError{kExitRefused, config::describe(*c.violation)});
    }
    spdlog::warn("--no-plan-check: the planner refuses this gait ({}); running it anyway",
                 config::describe(*c.violation));
  }
  // The terrain's crossing (docs/terrain.md): refused before the bus is touched, with the
  // widest gap / tallest step this body crosses within the limits. The joint-range and balance
  // limits of a crossing stand even without the plan check, as a gait's joint range does.
  if (!cfg_.terrain.empty()) {
    const config::TerrainPlan tp = config::plan_terrain(*inputs, cfg_, false);
    if (tp.refusal) {
      const auto kind = tp.check.violation->kind;
      if (opt_.plan_check || kind != gait::Violation::Kind::kJointTorque) {
        return fail(StartupError{kExitRefused, *tp.refusal});
      }
      spdlog::warn("--no-plan-check: the planner refuses this crossing ({}); running anyway",
                   *tp.refusal);
    }
    for (const auto& line : tp.lines) spdlog::info("{}", line);
  }
  // The head lifts of `maneuvers:` (docs/terrain.md): each held pose and blend checked before
  // the bus is touched; a torque refusal may pass with --no-plan-check, no other.
  if (!cfg_.maneuvers.empty()) {
    const config::ManeuverPlan mp = config::plan_maneuvers(*inputs, cfg_);
    if (mp.refusal) {
      if (opt_.plan_check || !mp.refusal_is_torque) {
        return fail(StartupError{kExitRefused, *mp.refusal});
      }
      spdlog::warn("--no-plan-check: the planner refuses this lift ({}); running anyway",
                   *mp.refusal);
    }
    for (const auto& line : mp.lines) spdlog::info("{}", line);
  }
  // Room for every lift the loop may start (the configured ones and the console's).
  summary_.lifts.reserve(cfg_.maneuvers.size() + kMaxConsoleLifts);
  summary_.maneuver_refused.reserve(96);
  summary_.plan_samples_checked = static_cast<std::int64_t>(c.samples);
  predicted_peak_nm_.assign(joints_.size(), 0.0);
  for (std::size_t j = 0; j < joints_.size() && j < c.peaks.size(); ++j) {
    predicted_peak_nm_[j] = c.peaks[j].torque_nm;
    summary_.joints[j].peak_predicted_torque_nm = c.peaks[j].torque_nm;
  }
  trajectory_ = std::make_unique<gait::Trajectory>(rp, gp);
  live_ = gait::LiveGait(rp, gp);
  run_end_s_ = trajectory_->end_time_s();
  if (cut_s < run_end_s_) {
    trajectory_->stop_at(std::max(0.0, cut_s - stop_ramp_s_), stop_ramp_s_);
    live_.stop_at(std::max(0.0, cut_s - stop_ramp_s_), stop_ramp_s_);
    run_end_s_ = cut_s;
  }
  // The crossing the loop runs over the terrain (docs/terrain.md): scheduled on the wave as it
  // will run from the estimated travel of the head, and checked before the bus is touched.
  if (!cfg_.terrain.empty()) {
    if (!cfg_.crossing.stride_m) {
      spdlog::warn(
          "crossing.stride is not set (the head's travel per wave cycle, calibrated on a "
          "run, docs/terrain.md): the loop runs the plain wave over the terrain");
    } else {
      std::vector<std::string> names;
      for (std::size_t i = 0; i < cfg_.terrain.size(); ++i) {
        names.push_back(config::feature_name(cfg_, static_cast<int>(i)));
      }
      const config::CrossingRunPlan cp =
          config::plan_crossing_run(*inputs, config::crossing_run_options(cfg_, 0.0), live_,
                                    config::to_gait(cfg_.terrain), names);
      if (cp.refusal) {
        if (opt_.plan_check || !cp.refusal_is_torque) {
          return fail(StartupError{kExitRefused, *cp.refusal});
        }
        spdlog::warn("--no-plan-check: the planner refuses the loop's crossing ({}); running it",
                     *cp.refusal);
      }
      if (cp.schedule.error == gait::ScheduleError::kNone) {
        live_.cross(cp.schedule.schedule);
        for (const auto& line : cp.lines) spdlog::info("{}", line);
      }
    }
  }
  spdlog::info(
      "gait planned: {} samples checked (step {:.2f} ms{}), peak predicted torque {:.3f} N·m "
      "(limit {:.2f}); run length {}",
      c.samples, c.finest_step_s * 1e3,
      c.periodic ? fmt::format(", periodic over {} wave periods", c.periods) : std::string(),
      *std::max_element(predicted_peak_nm_.begin(), predicted_peak_nm_.end()),
      lim.usable_torque_nm(),
      std::isinf(run_end_s_) ? std::string("until stopped") : fmt::format("{:.2f} s", run_end_s_));
  return {};
}

}  // namespace snake3::app
