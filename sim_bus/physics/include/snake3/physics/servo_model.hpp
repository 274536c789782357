#pragma once
// The AX-12 as a torque source: a proportional position servo driving a DC motor through its
// gearbox. Pure functions of the state, no MuJoCo, so the law is unit-tested on its own.
//
// The model (docs/physics.md, "Servo model"):
//   e      = goal - angle                                    (rad, joint coordinates)
//   u      = 0                                 if |e| <= margin          (dead band)
//          = sign(e) * max(punch, min(1, (|e| - margin) / slope)) * limit  otherwise
//   tau    = stall * u  -  (stall / no_load_speed) * omega   (N·m)
// u is the PWM duty the servo's controller commands: proportional to the error over the
// compliance slope (so the P gain is stall * limit / slope N·m/rad), at least Punch once outside
// the margin, and clamped at the Torque Limit register (1023 = 100 % of the 1.5 N·m stall
// torque). The second term is the motor's back-EMF: the torque that is available falls linearly
// with speed and reaches zero at the no-load speed, which is what caps a real AX-12 near its top
// speed. With torque disabled the H-bridge is open: u = 0 and no back-EMF braking.
#include <cstdint>

namespace snake3::sim::physics {

// One AX-12's motor, at its supply voltage.
struct MotorParams {
  double stall_torque_nm = 1.5;  // AX-12 stall torque at 12 V (Torque Limit 1023)
  // No-load output speed. The AX-12(A) data sheet gives 59 rpm at 12 V (0.169 s / 60°), which
  // is the paper's "maximum joint speed 360°/s"; 114 rpm is only the top of the Moving Speed
  // register's scale (1023 × 0.111 rpm), not a speed the motor reaches.
  double no_load_speed_radps = 59.0 * 2.0 * 3.14159265358979323846 / 60.0;
  // The motor's speed-torque slope, N·m per rad/s: the back-EMF braking of a driven motor.
  [[nodiscard]] double back_emf_damping() const { return stall_torque_nm / no_load_speed_radps; }
};

// The servo's control registers that shape the torque, in joint units (rad). The backend turns
// register values into these (direction and the 0.29° a unit of units.hpp); positive error =
// toward positive joint angle.
struct ServoSettings {
  bool torque_enabled = true;
  double torque_limit_fraction = 1.0;     // Torque Limit (34) / 1023
  double margin_pos_rad = 0.0051;         // compliance margin toward + (1 unit = 0.29°)
  double margin_neg_rad = 0.0051;         // compliance margin toward -
  double slope_pos_rad = 0.1636;          // compliance slope toward + (32 units = 9.4°)
  double slope_neg_rad = 0.1636;          // compliance slope toward -
  double punch_fraction = 32.0 / 1023.0;  // Punch (48) / 1023: the least duty outside the margin
};

// Duty u in [-limit, +limit] the servo commands for a position error (goal - angle), rad.
[[nodiscard]] double drive_fraction(const ServoSettings& s, double error_rad);

// The duty the controller asks for before the Torque Limit clamps it (= drive_fraction() while
// not saturated; beyond 1 when the error is more than a compliance slope past the margin).
[[nodiscard]] double demand_fraction(const ServoSettings& s, double error_rad);

// Torque (N·m) the motor delivers at the joint for duty u and joint speed omega (rad/s).
// A disabled servo delivers none (free-wheeling: the gearbox's own friction is a joint property
// of the model, not of the motor).
[[nodiscard]] double motor_torque(const MotorParams& m, const ServoSettings& s, double duty,
                                  double omega_radps);

// The proportional gain of the law above, N·m/rad (outside the dead band, below saturation).
[[nodiscard]] double proportional_gain(const MotorParams& m, const ServoSettings& s,
                                       double error_sign);

}  // namespace snake3::sim::physics
