// The planning stage of the runtime: the configured gait through the planner with the
// configured limits (refused: exit 4), the trajectory the loop samples, the run length.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "config/gait_params.hpp"
#include "exit_codes.hpp"
#include "runtime.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::app {
namespace {

// A stop (SIGINT, end of --duration) brings the amplitude to zero within this time.
constexpr double kMaxStopRampS = 1.0;

}  // namespace

StartupStatus Robot::plan_gait() {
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
  if (opt_.duration_s >= 0) {
    if (gp.profile == gait::Profile::kContinuous) {
      gp.duration_s = opt_.duration_s;
    } else {
      cut_s = opt_.duration_s;
    }
  }
  if (auto e = gait::validate(rp, gp)) return fail(StartupError{kExitUsage, *e});
  const auto& contact = inputs->contact;
  const auto& lim = inputs->limits;
  const auto p = gait::plan(rp, gp, contact, lim, cfg_.loop.rate_hz);
  if (p.violation) {
    // A joint-range refusal stands even without the plan check: those goals could never be
    // sent (the last-line check below refuses them).
    if (opt_.plan_check || p.violation->kind == gait::Violation::Kind::kJointRange) {
      return fail(StartupError{kExitRefused, p.violation->describe()});
    }
    spdlog::warn("--no-plan-check: the planner refuses this gait ({}); running it anyway",
                 p.violation->describe());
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

}  // namespace snake3::app
