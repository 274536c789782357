#pragma once
// One joint's calibration in the servo's units: its ID, the offset of the joint's zero from the
// servo's centre (512), the sense of rotation and the range it may move in. The one place a
// joint angle (rad, the gait's convention) becomes a Goal Position and a Present Position
// becomes a joint angle.
#include <cstdint>

namespace snake3::dxl {

struct JointMap {
  std::uint8_t id = 0;
  int offset = 0;                                 // position units added to 512
  int direction = 1;                              // +1 / -1
  std::uint16_t min_units = 0, max_units = 1023;  // joint range in servo units (CW/CCW limits)
  double limit_rad = 0;                           // |phi| allowed (half the joint range)

  // A joint that may move +-half_range_rad about its zero. The unit limits lie inside the
  // range: the lower end rounded up, the upper end down (+-62.5 deg with offset 0: 512 -+ 213.1
  // units -> 299 and 725), both clamped to 0..1023.
  [[nodiscard]] static JointMap with_range(std::uint8_t id, int offset, int direction,
                                           double half_range_rad);

  [[nodiscard]] double units_to_rad(std::uint16_t u) const;
  // Not clamped: a result outside min_units..max_units is a goal the caller must refuse.
  [[nodiscard]] std::int32_t rad_to_units(double rad) const;
};

}  // namespace snake3::dxl
