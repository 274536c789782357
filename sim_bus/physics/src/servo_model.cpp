#include "snake3/physics/servo_model.hpp"

#include <algorithm>
#include <cmath>

namespace snake3::sim::physics {

double drive_fraction(const ServoSettings& s, double error_rad) {
  if (!s.torque_enabled) return 0.0;
  const bool positive = error_rad > 0.0;
  const double margin = positive ? s.margin_pos_rad : s.margin_neg_rad;
  const double slope = positive ? s.slope_pos_rad : s.slope_neg_rad;
  const double magnitude = std::fabs(error_rad);
  if (magnitude <= margin) return 0.0;
  const double limit = std::clamp(s.torque_limit_fraction, 0.0, 1.0);
  // Ramp over the slope, at least Punch, never above the Torque Limit register.
  const double ramp = slope > 0.0 ? (magnitude - margin) / slope : 1.0;
  const double duty = std::min(std::max(std::min(1.0, ramp), s.punch_fraction), 1.0) * limit;
  return positive ? duty : -duty;
}

double demand_fraction(const ServoSettings& s, double error_rad) {
  if (!s.torque_enabled) return 0.0;
  const bool positive = error_rad > 0.0;
  const double margin = positive ? s.margin_pos_rad : s.margin_neg_rad;
  const double slope = positive ? s.slope_pos_rad : s.slope_neg_rad;
  const double magnitude = std::fabs(error_rad);
  if (magnitude <= margin) return 0.0;
  const double limit = std::clamp(s.torque_limit_fraction, 0.0, 1.0);
  const double ramp = slope > 0.0 ? (magnitude - margin) / slope : 1.0;
  const double duty = std::max(ramp, s.punch_fraction) * limit;
  return positive ? duty : -duty;
}

double motor_torque(const MotorParams& m, const ServoSettings& s, double duty, double omega_radps) {
  if (!s.torque_enabled) return 0.0;
  return m.stall_torque_nm * duty - m.back_emf_damping() * omega_radps;
}

double proportional_gain(const MotorParams& m, const ServoSettings& s, double error_sign) {
  const double slope = error_sign >= 0.0 ? s.slope_pos_rad : s.slope_neg_rad;
  return slope > 0.0 ? m.stall_torque_nm * std::clamp(s.torque_limit_fraction, 0.0, 1.0) / slope
                     : 0.0;
}

}  // namespace snake3::sim::physics
