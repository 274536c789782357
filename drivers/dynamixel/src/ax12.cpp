#include "snake3/dxl/ax12.hpp"

#include <array>

#include "snake3/dxl/units.hpp"

namespace snake3::dxl {

Result<Reading, BusError> Ax12::read(const Register& reg) {
  std::array<std::uint8_t, 2> b{};
  const auto r = bus_.read(id_, reg.address, std::span<std::uint8_t>(b).first(reg.size));
  if (!r) return fail(r.error());
  const std::uint16_t v = reg.size == 2 ? get_u16(b[0], b[1]) : b[0];
  return Reading{v, r->error};
}

BusResult Ax12::put(const Register& reg, std::uint16_t value, bool registered) {
  if (!reg.writable() || !reg.in_range(value)) return fail(BusError::kRefused);
  const std::array<std::uint8_t, 2> b{lo_byte(value), hi_byte(value)};
  const auto data = std::span<const std::uint8_t>(b).first(reg.size);
  return registered ? bus_.reg_write(id_, reg.address, data) : bus_.write(id_, reg.address, data);
}

BusResult Ax12::write(const Register& reg, std::uint16_t value) {
  return put(reg, value, false);
}

BusResult Ax12::reg_write(const Register& reg, std::uint16_t value) {
  return put(reg, value, true);
}

Result<bool, BusError> Ax12::is_ax12() {
  const auto r = read(kModelNumber);
  if (!r) return fail(r.error());
  return r->value == kAx12ModelNumber;
}

}  // namespace snake3::dxl
