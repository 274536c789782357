#include "snake3/dxl/error_bits.hpp"

#include <array>
#include <string_view>

namespace snake3::dxl {

std::string ErrorBits::to_string() const {
  static constexpr std::array<std::string_view, 8> kNames{
      "input voltage", "angle limit", "overheating", "range",
      "checksum",      "overload",    "instruction", "bit 7"};
  std::string s;
  for (unsigned bit = 0; bit < 8; ++bit) {
    if ((raw & (1U << bit)) == 0) continue;
    if (!s.empty()) s += ", ";
    s += kNames[bit];
  }
  return s.empty() ? std::string("none") : s;
}

}  // namespace snake3::dxl
