// snake3 tune's search box and the words and CSV names of the limits (tune.hpp, docs/tuner.md).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "tune/tune.hpp"

namespace snake3::app {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
// The default box (docs/tuner.md, "Bounds").
constexpr double kDefaultAlphaLo = 0.1;  // rad
constexpr double kDefaultKnLo = 1.0;     // waves on the body
constexpr double kDefaultWaveLo = 0.01;  // m/s
constexpr double kDefaultWaveHi = 1.0;   // m/s

// Peak |phi| of the serpenoid on n links: 2 alpha sin(pi K_n / n).
double joint_amplitude(double alpha, double kn, int links) {
  return 2.0 * alpha * std::sin(std::numbers::pi * kn / links);
}

}  // namespace

std::string describe(TuneLimit l) {
  switch (l) {
    case TuneLimit::kNone:
      return "none";
    case TuneLimit::kJointRange:
      return "joint range (limits.joint_range_deg)";
    case TuneLimit::kJointSpeed:
      return "joint speed (limits.max_joint_speed_dps)";
    case TuneLimit::kJointTorque:
      return "planned joint torque (limits.max_torque_nm x (1 - limits.torque_margin))";
    case TuneLimit::kStability:
      return "stability (limits.check_stability: the CoM leaves the supports)";
    case TuneLimit::kMeasuredLoad:
      return "measured servo load (limits.max_torque_nm x (1 - limits.torque_margin))";
    case TuneLimit::kServoAlarm:
      return "servo alarm or bus fault in the physics run";
    case TuneLimit::kNoTravel:
      return "no head-first travel (cost of transport undefined)";
  }
  return "?";
}

const char* csv_name(TuneLimit l) {
  switch (l) {
    case TuneLimit::kNone:
      return "none";
    case TuneLimit::kJointRange:
      return "joint_range";
    case TuneLimit::kJointSpeed:
      return "joint_speed";
    case TuneLimit::kJointTorque:
      return "joint_torque";
    case TuneLimit::kStability:
      return "stability";
    case TuneLimit::kMeasuredLoad:
      return "measured_load";
    case TuneLimit::kServoAlarm:
      return "servo_alarm";
    case TuneLimit::kNoTravel:
      return "no_travel";
  }
  return "?";
}

TuneBox tune_box(const config::Config& cfg, const std::array<bool, kTuneParams>& fixed,
                 std::string& error) {
  TuneBox box;
  box.fixed = fixed;
  const int n = cfg.robot.links;
  const double range_rad = cfg.limits.joint_range_deg / 2.0 / kDegPerRad;
  const double speed_radps = cfg.limits.max_joint_speed_dps / kDegPerRad;
  const double length = cfg.gait.body_length_m;
  const auto& b = cfg.tune.bounds;
  const TuneVector value{cfg.gait.alpha_rad, cfg.gait.kn, cfg.gait.wave_speed_mps};

  box.lo[0] = b.alpha_rad ? b.alpha_rad->first : std::min(kDefaultAlphaLo, range_rad / 2.0);
  box.hi[0] = b.alpha_rad ? b.alpha_rad->second : range_rad;
  box.lo[1] = b.kn ? b.kn->first : kDefaultKnLo;
  box.hi[1] = b.kn ? b.kn->second : n / 2.0;
  for (int k = 0; k < 2; ++k) {
    if (fixed[static_cast<std::size_t>(k)]) {
      box.lo[static_cast<std::size_t>(k)] = box.hi[static_cast<std::size_t>(k)] =
          value[static_cast<std::size_t>(k)];
    }
  }
  // Above this wave speed every gait of the box breaks the joint speed: the joints' peak speed
  // 2 alpha sin(pi K_n / n) x 2 pi K_n v / L is least at the box's smallest alpha and K_n.
  const double slowest_amp = joint_amplitude(box.lo[0], box.lo[1], n);
  const double wave_cap =
      speed_radps * length / (2.0 * std::numbers::pi * box.lo[1] * std::max(slowest_amp, 1e-12));
  box.lo[2] = b.wave_speed_mps ? b.wave_speed_mps->first : kDefaultWaveLo;
  box.hi[2] = b.wave_speed_mps ? b.wave_speed_mps->second : std::min(kDefaultWaveHi, wave_cap);
  if (fixed[2]) box.lo[2] = box.hi[2] = value[2];

  error.clear();
  if (b.alpha_rad && !fixed[0] && (box.lo[0] <= 0.0 || box.hi[0] > range_rad)) {
    error = fmt::format(
        "tune.bounds.alpha: [{:g}, {:g}] rad is outside (0, {:.4g}] rad (limits.joint_range_deg "
        "/ 2 = {:g} deg: a larger winding angle bends some joint beyond its range)",
        box.lo[0], box.hi[0], range_rad, cfg.limits.joint_range_deg / 2.0);
  } else if (b.kn && !fixed[1] && (box.lo[1] <= 0.0 || box.hi[1] > n / 2.0)) {
    error = fmt::format(
        "tune.bounds.kn: [{:g}, {:g}] is outside (0, {:g}] (robot.links / 2: more waves than "
        "half the links alias on the joints)",
        box.lo[1], box.hi[1], n / 2.0);
  } else if (b.wave_speed_mps && !fixed[2] && (box.lo[2] <= 0.0 || box.hi[2] > wave_cap)) {
    error = fmt::format(
        "tune.bounds.wave_speed: [{:g}, {:g}] m/s is outside (0, {:.4g}] m/s (above it every "
        "gait of the box turns a joint faster than limits.max_joint_speed_dps = {:g} deg/s; "
        "tuning crawls head first, v > 0)",
        box.lo[2], box.hi[2], wave_cap, cfg.limits.max_joint_speed_dps);
  }
  return box;
}

}  // namespace snake3::app
