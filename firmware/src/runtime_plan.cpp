// The planning stage of the runtime: the run's options and the configured gait checked before
// the bus is touched (exit 2), the gait through the planner's bounded check with the configured
// limits (refused: exit 4), the trajectory the loop samples every tick, the run length.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "exit_codes.hpp"
#include "runtime.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/plan_advice.hpp"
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
  if (auto e = gait::validate(rp, gp)) return fail(StartupError{kExitUsage, *e});
  stop_ramp_s_ =
      std::min(kMaxStopRampS, gp.profile == gait::Profile::kContinuous ? gp.ramp_s : kMaxStopRampS);
  // The check covers the run as it will be sampled: its cut and the stop ramp a signal uses.
  gait::RunSpan span;
  span.cut_s = cut_s;
  span.stop_ramp_s = stop_ramp_s_;
  const auto& lim = inputs->limits;
  const gait::Check c = gait::check(rp, gp, inputs->contact, lim, span);
  if (c.violation) {
    // A joint-range refusal stands even without the plan check: those goals could never be
    // sent (the last-line check before every goal refuses them).
    if (opt_.plan_check || c.violation->kind == gait::Violation::Kind::kJointRange) {
      return fail(StartupError{kExitRefused, config::describe(*c.violation)});
    }
    spdlog::warn("--no-plan-check: the planner refuses this gait ({}); running it anyway",
                 config::describe(*c.violation));
  }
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
