#include "snake3/gait/params.hpp"

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <numbers>
#include <numeric>

namespace snake3::gait {

RobotParams RobotParams::uniform_rods(int links, double link_length_m, double link_mass_kg) {
  RobotParams r;
  r.links = links;
  const auto n = static_cast<std::size_t>(links > 0 ? links : 0);
  r.link_length_m.assign(n, link_length_m);
  r.link_mass_kg.assign(n, link_mass_kg);
  r.com_offset_m.assign(n, link_length_m / 2.0);
  r.inertia_kgm2.assign(n, link_mass_kg * link_length_m * link_length_m / 12.0);
  return r;
}

double RobotParams::total_length_m() const {
  return std::accumulate(link_length_m.begin(), link_length_m.end(), 0.0);
}

double RobotParams::total_mass_kg() const {
  return std::accumulate(link_mass_kg.begin(), link_mass_kg.end(), 0.0);
}

namespace {
bool finite_positive(double v) {
  return std::isfinite(v) && v > 0;
}
}  // namespace

std::optional<std::string> validate(const RobotParams& r) {
  if (r.links < 2 || r.links > kMaxLinks) {
    return "robot.links must be in 2.." + std::to_string(kMaxLinks) + ", is " +
           std::to_string(r.links);
  }
  const auto n = static_cast<std::size_t>(r.links);
  if (r.link_length_m.size() != n || r.link_mass_kg.size() != n || r.com_offset_m.size() != n ||
      r.inertia_kgm2.size() != n) {
    return "robot: link_length, link_mass, com_offset and inertia need robot.links entries each";
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::string idx = "[" + std::to_string(i + 1) + "]";
    if (!finite_positive(r.link_length_m[i])) return "robot.link_length" + idx + " must be > 0";
    if (!finite_positive(r.link_mass_kg[i])) return "robot.link_mass" + idx + " must be > 0";
    if (!std::isfinite(r.com_offset_m[i]) || r.com_offset_m[i] < 0 ||
        r.com_offset_m[i] > r.link_length_m[i]) {
      return "robot.com_offset" + idx + " must lie on the link (0..link_length)";
    }
    if (!std::isfinite(r.inertia_kgm2[i]) || r.inertia_kgm2[i] < 0) {
      return "robot.inertia" + idx + " must be >= 0";
    }
  }
  return std::nullopt;
}

std::optional<std::string> validate(const RobotParams& r, const GaitParams& g) {
  if (auto e = validate(r)) return e;
  if (!std::isfinite(g.alpha_rad) || g.alpha_rad < 0 || g.alpha_rad >= std::numbers::pi) {
    return "gait.alpha must be in [0, pi) rad";
  }
  if (!finite_positive(g.kn)) return "gait.kn must be > 0";
  if (!std::isfinite(g.body_length_m) || g.body_length_m < 0) {
    return "gait.body_length must be >= 0 (0 = sum of the link lengths)";
  }
  if (g.profile == Profile::kPaper) {
    if (!finite_positive(g.duration_s)) return "gait.duration (T of eq. 49) must be > 0";
    if (!finite_positive(g.accel_mps2)) return "gait.accel (a of eq. 49) must be > 0";
  } else {
    if (!std::isfinite(g.duration_s) || g.duration_s < 0) {
      return "gait.duration must be >= 0 (0 = forever)";
    }
    if (!std::isfinite(g.wave_speed_mps) || g.wave_speed_mps == 0) {
      return "gait.wave_speed must be non-zero";
    }
    if (!finite_positive(g.ramp_s)) return "gait.ramp must be > 0";
    if (g.duration_s > 0 && 2 * g.ramp_s > g.duration_s) {
      return "gait.ramp must be at most half of gait.duration";
    }
  }
  return std::nullopt;
}

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
bool within(double v, double lo, double hi) {
  return v >= lo && v <= hi;  // false for NaN
}
std::string range_error(const std::string& key, double lo, double hi, const char* unit, double v,
                        const char* why = "") {
  return key + " must be in " + num(lo) + ".." + num(hi) + unit + why + ", got " + num(v);
}
}  // namespace

std::optional<std::string> validate_ranges(const RobotParams& r, const GaitParams& g) {
  if (auto e = validate(r, g)) return e;
  using R = Ranges;
  for (std::size_t i = 0; i < r.link_length_m.size(); ++i) {
    const std::string idx = "[" + std::to_string(i + 1) + "]";
    if (!within(r.link_length_m[i], R::kLinkLengthMinM, R::kLinkLengthMaxM)) {
      return range_error("robot.link_length" + idx, R::kLinkLengthMinM, R::kLinkLengthMaxM, " m",
                         r.link_length_m[i]);
    }
    if (!within(r.link_mass_kg[i], R::kLinkMassMinKg, R::kLinkMassMaxKg)) {
      return range_error("robot.link_mass" + idx, R::kLinkMassMinKg, R::kLinkMassMaxKg, " kg",
                         r.link_mass_kg[i]);
    }
    const double cap = r.link_mass_kg[i] * r.link_length_m[i] * r.link_length_m[i];
    if (!(r.inertia_kgm2[i] <= cap)) {
      return range_error("robot.inertia" + idx, 0, cap, " kg m^2", r.inertia_kgm2[i],
                         " (at most m l^2: no mass of a link lies further "
                         "than its length from its centre)");
    }
  }
  if (!(g.alpha_rad > 0 && g.alpha_rad <= R::kAlphaMaxRad)) {
    return "gait.alpha must be in (0, " + num(R::kAlphaMaxRad) + "] rad (at most 90 deg), got " +
           num(g.alpha_rad);
  }
  if (!within(g.kn, R::kKnMin, R::kn_max(r.links))) {
    return range_error("gait.kn", R::kKnMin, R::kn_max(r.links), "", g.kn,
                       " (at most robot.links / 2: a wave needs two links)");
  }
  const double links_sum = r.total_length_m();
  if (g.body_length_m > 0 && !within(g.body_length_m, R::kBodyLengthMinRatio * links_sum,
                                     R::kBodyLengthMaxRatio * links_sum)) {
    return range_error("gait.body_length", R::kBodyLengthMinRatio * links_sum,
                       R::kBodyLengthMaxRatio * links_sum, " m", g.body_length_m,
                       " (0.25 .. 4 times the links' length)");
  }
  if (g.profile == Profile::kPaper) {
    if (!within(g.duration_s, 0, R::kPaperDurationMaxS)) {
      return range_error("gait.duration", 0, R::kPaperDurationMaxS, " s", g.duration_s);
    }
    if (!within(g.accel_mps2, R::kAccelMinMps2, R::kAccelMaxMps2)) {
      return range_error("gait.accel", R::kAccelMinMps2, R::kAccelMaxMps2, " m/s^2", g.accel_mps2);
    }
  } else {
    if (!within(g.duration_s, 0, R::kDurationMaxS)) {
      return range_error("gait.duration", 0, R::kDurationMaxS, " s", g.duration_s,
                         " (0 = until stopped)");
    }
    if (!within(std::abs(g.wave_speed_mps), R::kWaveSpeedMinMps, R::kWaveSpeedMaxMps)) {
      return range_error("gait.wave_speed", R::kWaveSpeedMinMps, R::kWaveSpeedMaxMps, " m/s",
                         g.wave_speed_mps, " in magnitude (the sign is the direction)");
    }
    if (!within(g.ramp_s, R::kRampMinS, R::kRampMaxS)) {
      return range_error("gait.ramp", R::kRampMinS, R::kRampMaxS, " s", g.ramp_s);
    }
  }
  return std::nullopt;
}

std::optional<std::string> validate(const ContactParams& c) {
  if (!std::isfinite(c.mu) || c.mu < 0) return "contact.mu must be >= 0";
  if (!finite_positive(c.gravity_mps2)) return "contact.gravity must be > 0";
  if (!finite_positive(c.touch_tolerance_m)) return "contact.touch_tolerance must be > 0";
  return std::nullopt;
}

std::optional<std::string> validate(const Limits& l) {
  if (!finite_positive(l.joint_range_deg) || l.joint_range_deg > 360) {
    return "limits.joint_range_deg must be in (0, 360]";
  }
  if (!finite_positive(l.max_joint_speed_dps)) return "limits.max_joint_speed_dps must be > 0";
  if (!finite_positive(l.max_torque_nm)) return "limits.max_torque_nm must be > 0";
  if (!std::isfinite(l.torque_margin) || l.torque_margin < 0 || l.torque_margin >= 1) {
    return "limits.torque_margin must be in [0, 1)";
  }
  return std::nullopt;
}

}  // namespace snake3::gait
