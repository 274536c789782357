// Unit conversions: position, speed, load, torque, voltage, temperature, delay and baud.
#include <gtest/gtest.h>

#include <numbers>

#include "snake3/dxl/units.hpp"

namespace snake3::dxl {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Units, PositionCentreIsZeroAndTheEndsAre150Degrees) {
  EXPECT_DOUBLE_EQ(position_to_rad(512), 0.0);
  EXPECT_NEAR(position_to_rad(1023), 511.0 / kUnitsPerRad, 1e-12);
  EXPECT_NEAR(position_to_rad(0) * 180.0 / kPi, -150.15, 0.01);  // 512 of 1023 units of 300 deg
  EXPECT_NEAR(position_to_rad(1023) * 180.0 / kPi, 149.85, 0.01);
  EXPECT_NEAR(1.0 / kUnitsPerRad * 180.0 / kPi, 0.2933, 1e-4);  // ~0.29 deg a unit
}

TEST(Units, PositionRoundTripsAndIsNotClamped) {
  for (std::uint16_t u = 0; u <= 1023; ++u) {
    EXPECT_EQ(rad_to_position(position_to_rad(u)), u);
  }
  EXPECT_EQ(rad_to_position(0.0), 512);
  EXPECT_GT(rad_to_position(kPi), 1023);  // unreachable goals stay visible
  EXPECT_LT(rad_to_position(-kPi), 0);
}

TEST(Units, SignedElevenBitIsCwNegative) {
  EXPECT_EQ(decode_signed_11(0), 0);
  EXPECT_EQ(decode_signed_11(100), 100);
  EXPECT_EQ(decode_signed_11(0x400 | 100), -100);
  EXPECT_EQ(decode_signed_11(2047), -1023);
  EXPECT_EQ(encode_signed_11(-100), 0x400 | 100);
  EXPECT_EQ(encode_signed_11(5000), 1023);
  for (int v = -1023; v <= 1023; ++v) {
    if (v != 0) {
      EXPECT_EQ(decode_signed_11(encode_signed_11(v)), v);
    }
  }
}

TEST(Units, SpeedIs0111RpmAUnit) {
  EXPECT_NEAR(speed_to_radps(1023) * 60.0 / (2.0 * kPi), 113.553, 1e-3);  // ~114 rpm
  EXPECT_EQ(radps_to_speed(speed_to_radps(300)), 300);
  EXPECT_EQ(radps_to_speed(0.0), 1);  // never 0 = "no speed limit"
  EXPECT_EQ(radps_to_speed(1000.0), 1023);
  EXPECT_NEAR(present_speed_to_radps(0x400 | 10), -10 * kRadpsPerSpeedUnit, 1e-12);
}

TEST(Units, LoadAndTorqueAreFractionsOfThe15NmStallTorque) {
  EXPECT_DOUBLE_EQ(load_to_fraction(1023), 1.0);
  EXPECT_DOUBLE_EQ(load_to_nm(1023), 1.5);
  EXPECT_DOUBLE_EQ(load_to_nm(0x400 | 1023), -1.5);
  EXPECT_NEAR(load_to_fraction(1), 0.001, 5e-5);  // about 0.1 % a unit (1/1023)
  EXPECT_EQ(nm_to_torque_units(0.75), 512);
  EXPECT_EQ(fraction_to_torque_units(2.0), 1023);
  EXPECT_EQ(fraction_to_torque_units(-1.0), 0);
  EXPECT_DOUBLE_EQ(torque_units_to_nm(1023), 1.5);
}

TEST(Units, VoltageTemperatureAndReturnDelay) {
  EXPECT_DOUBLE_EQ(voltage_to_v(120), 12.0);
  EXPECT_EQ(v_to_voltage_units(9.6), 96);
  EXPECT_DOUBLE_EQ(temperature_to_c(32), 32.0);
  EXPECT_EQ(return_delay_to_us(250), 500U);
  EXPECT_EQ(us_to_return_delay(3), 2);  // rounded up: never shorter than asked
  EXPECT_EQ(us_to_return_delay(100000), 254);
}

TEST(Units, BaudRegister) {
  EXPECT_EQ(baud_register_to_bps(1), 1'000'000U);
  EXPECT_EQ(baud_register_to_bps(3), 500'000U);
  EXPECT_EQ(baud_register_to_bps(16), 117'647U);
  EXPECT_EQ(baud_register_to_bps(207), 9'615U);
  struct Case {
    std::uint32_t bps;
    std::uint8_t value;
  };
  for (const Case c :
       {Case{1'000'000, 1}, Case{500'000, 3}, Case{400'000, 4}, Case{250'000, 7}, Case{200'000, 9},
        Case{115'200, 16}, Case{57'600, 34}, Case{19'200, 103}, Case{9'600, 207}}) {
    const auto r = bps_to_baud_register(c.bps);
    EXPECT_EQ(r.value, c.value) << c.bps;
    EXPECT_LT(std::fabs(r.error), 0.03) << c.bps;  // the servo tolerates < 3 %
  }
  // error = (servo - host) / host. The reference's "-2.1 %" and "+0.8 %" are the same facts
  // with the other sign convention, (host - servo) / servo.
  EXPECT_NEAR(bps_to_baud_register(115'200).error, 0.0212, 1e-3);
  EXPECT_NEAR(bps_to_baud_register(57'600).error, -0.0079, 1e-3);
}

// The one AX-12 baud rule: <= 1 Mbps and a register within 3 %.
TEST(Units, Ax12BaudRefusesWhatAnAx12CannotRun) {
  for (std::uint32_t bps : kAxStandardBauds) {
    const auto r = ax12_baud(bps);
    ASSERT_TRUE(r.has_value()) << bps;
    EXPECT_EQ(r->value, bps_to_baud_register(bps).value);
  }
  EXPECT_EQ(ax12_baud(1'000'000)->value, 1);
  EXPECT_EQ(ax12_baud(115'200)->value, 16);        // 117 647 bps, +2.1 %
  EXPECT_FALSE(ax12_baud(2'000'000).has_value());  // register 0 exists, but > 1 Mbps
  EXPECT_FALSE(ax12_baud(1'000'001).has_value());
  EXPECT_FALSE(ax12_baud(700'000).has_value());  // 666 667 (-4.8 %) or 1 000 000
  EXPECT_FALSE(ax12_baud(0).has_value());
  EXPECT_FALSE(ax12_baud(7'000).has_value());  // below register 254 (7 843 bps) by > 3 %
}

}  // namespace
}  // namespace snake3::dxl
