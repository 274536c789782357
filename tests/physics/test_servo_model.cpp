// The AX-12 torque law (servo_model.hpp): dead band, proportional ramp over the compliance slope,
// Punch, saturation at the Torque Limit, and the back-EMF that takes the torque to zero at the
// no-load speed.
#include <gtest/gtest.h>

#include "snake3/physics/servo_model.hpp"

namespace snake3::sim::physics {
namespace {

constexpr double kUnit = 300.0 / 1023.0 * 3.14159265358979323846 / 180.0;  // rad a position unit

TEST(ServoModel, InsideTheComplianceMarginTheServoDoesNotPush) {
  const ServoSettings s;
  EXPECT_EQ(drive_fraction(s, 0.0), 0.0);
  EXPECT_EQ(drive_fraction(s, 0.9 * kUnit), 0.0);
  EXPECT_EQ(drive_fraction(s, -0.9 * kUnit), 0.0);
}

TEST(ServoModel, DutyRampsOverTheSlopeThenSaturatesAtTheTorqueLimit) {
  ServoSettings s;
  s.punch_fraction = 0.0;
  // Half-way up the slope (beyond the margin): half duty, sign of the error.
  const double half = s.margin_pos_rad + 0.5 * s.slope_pos_rad;
  EXPECT_NEAR(drive_fraction(s, half), 0.5, 1e-12);
  EXPECT_NEAR(drive_fraction(s, -(s.margin_neg_rad + 0.5 * s.slope_neg_rad)), -0.5, 1e-12);
  EXPECT_NEAR(drive_fraction(s, 1.0), 1.0, 1e-12);
  s.torque_limit_fraction = 512.0 / 1023.0;
  EXPECT_NEAR(drive_fraction(s, 1.0), 512.0 / 1023.0, 1e-12);
  EXPECT_NEAR(drive_fraction(s, -1.0), -512.0 / 1023.0, 1e-12);
}

TEST(ServoModel, PunchIsTheLeastDutyOutsideTheMargin) {
  ServoSettings s;
  s.punch_fraction = 100.0 / 1023.0;
  EXPECT_NEAR(drive_fraction(s, s.margin_pos_rad + 1e-4), 100.0 / 1023.0, 1e-12);
}

TEST(ServoModel, CwAndCcwSlopesAreIndependent) {
  ServoSettings s;
  s.punch_fraction = 0.0;
  s.slope_neg_rad = 2.0 * s.slope_pos_rad;
  const double e = s.margin_pos_rad + 0.25 * s.slope_pos_rad;
  EXPECT_NEAR(drive_fraction(s, e), 0.25, 1e-12);
  EXPECT_NEAR(drive_fraction(s, -e), -0.125, 1e-12);
}

TEST(ServoModel, GainFollowsTheComplianceSlope) {
  const MotorParams m;
  ServoSettings s;
  s.slope_pos_rad = 32 * kUnit;
  const double k32 = proportional_gain(m, s, 1.0);
  EXPECT_NEAR(k32, 1.5 / (32 * kUnit), 1e-9);  // ≈ 9.2 N·m/rad
  s.slope_pos_rad = 128 * kUnit;
  EXPECT_NEAR(proportional_gain(m, s, 1.0), k32 / 4.0, 1e-9);
}

TEST(ServoModel, TorqueAtStallIsTheLimitAndFallsToZeroAtTheNoLoadSpeed) {
  const MotorParams m;
  const ServoSettings s;
  EXPECT_NEAR(motor_torque(m, s, 1.0, 0.0), 1.5, 1e-12);
  EXPECT_NEAR(motor_torque(m, s, 1.0, m.no_load_speed_radps), 0.0, 1e-12);
  EXPECT_NEAR(motor_torque(m, s, 1.0, 0.5 * m.no_load_speed_radps), 0.75, 1e-12);
  EXPECT_NEAR(motor_torque(m, s, -1.0, -m.no_load_speed_radps), 0.0, 1e-12);
  // 59 rpm = the paper's 360°/s within 2 %.
  EXPECT_NEAR(m.no_load_speed_radps, 2.0 * 3.14159265358979323846, 0.02 * 6.2832);
}

TEST(ServoModel, DisabledServoDeliversNothing) {
  const MotorParams m;
  ServoSettings s;
  s.torque_enabled = false;
  EXPECT_EQ(drive_fraction(s, 0.5), 0.0);
  EXPECT_EQ(motor_torque(m, s, 0.0, 3.0), 0.0);
}

}  // namespace
}  // namespace snake3::sim::physics
