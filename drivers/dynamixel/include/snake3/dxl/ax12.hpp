#pragma once
// A typed view of one AX-12 on a Bus: registers by their table entry (kGoalPosition, ...),
// sizes and little-endian packing from the table, and range checks before anything is sent.
#include <cstdint>

#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/error_bits.hpp"

namespace snake3::dxl {

// A register's value with the error bits of the reply that carried it.
struct Reading {
  std::uint16_t value = 0;
  ErrorBits error{};
};

class Ax12 {
 public:
  Ax12(Bus& bus, std::uint8_t id) : bus_(bus), id_(id) {}

  [[nodiscard]] std::uint8_t id() const { return id_; }

  BusResult ping() { return bus_.ping(id_); }
  // Reads one register (1 or 2 bytes).
  Result<Reading, BusError> read(const Register& reg);
  // Writes one register. Refused (kRefused, nothing sent) when the register is read-only or
  // `value` is outside its range in the table.
  BusResult write(const Register& reg, std::uint16_t value);
  // The same, held until ACTION (REG_WRITE).
  BusResult reg_write(const Register& reg, std::uint16_t value);

  // Model Number == 12: the servo at this ID is an AX-12 / AX-12A.
  Result<bool, BusError> is_ax12();

 private:
  BusResult put(const Register& reg, std::uint16_t value, bool registered);

  Bus& bus_;
  std::uint8_t id_;
};

}  // namespace snake3::dxl
