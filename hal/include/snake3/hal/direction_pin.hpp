#pragma once
// The direction pin of a half-duplex TTL adapter: drive the shared data line (TX) or listen (RX).
// Auto-direction adapters need none: NoDirectionPin does nothing.
#include <string_view>

#include "snake3/hal/result.hpp"

namespace snake3::hal {

enum class Direction { kTx, kRx };

enum class PinError { kOpenFailed, kIo };

[[nodiscard]] constexpr std::string_view to_string(PinError e) {
  return e == PinError::kOpenFailed ? "GPIO open failed" : "GPIO I/O error";
}

using PinStatus = Result<void, PinError>;

class DirectionPin {
 public:
  virtual ~DirectionPin() = default;
  virtual PinStatus set(Direction d) = 0;
  // Whether set() really switches a line driver. If so the master must let the transmit queue
  // drain before going to RX, or it cuts off the packet's last bytes. An unknown pin is
  // assumed to switch (draining only costs time; not draining loses bytes).
  [[nodiscard]] virtual bool switches_direction() const { return true; }
};

class NoDirectionPin final : public DirectionPin {
 public:
  PinStatus set(Direction /*d*/) override { return {}; }
  [[nodiscard]] bool switches_direction() const override { return false; }
};

}  // namespace snake3::hal
