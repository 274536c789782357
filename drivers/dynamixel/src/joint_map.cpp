#include "snake3/dxl/joint_map.hpp"

#include <algorithm>
#include <cmath>

#include "snake3/dxl/units.hpp"

namespace snake3::dxl {

JointMap JointMap::with_range(std::uint8_t id, int offset, int direction, double half_range_rad) {
  JointMap j;
  j.id = id;
  j.offset = offset;
  j.direction = direction;
  j.limit_rad = half_range_rad;
  const double centre = kCenterPosition + static_cast<double>(offset);
  const double lo = std::ceil(centre - half_range_rad * kUnitsPerRad - 1e-9);
  const double hi = std::floor(centre + half_range_rad * kUnitsPerRad + 1e-9);
  j.min_units = static_cast<std::uint16_t>(std::clamp(lo, 0.0, 1023.0));
  j.max_units = static_cast<std::uint16_t>(std::clamp(hi, 0.0, 1023.0));
  return j;
}

double JointMap::units_to_rad(std::uint16_t u) const {
  return static_cast<double>(direction) *
         (static_cast<double>(u) - kCenterPosition - static_cast<double>(offset)) / kUnitsPerRad;
}

std::int32_t JointMap::rad_to_units(double rad) const {
  return rad_to_position(static_cast<double>(direction) * rad) + offset;
}

}  // namespace snake3::dxl
