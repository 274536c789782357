#pragma once
// What a servo must deliver: the pluggable load seam. The default SimpleLoadModel makes a freely
// moving servo light and a blocked one heavy; the gait issue's dynamics (or a physics backend)
// can install a model that returns the joint torques the body needs, so that a gait asking for
// more than the AX-12's 1.5 N·m overloads the virtual servos as it would real ones.
#include <cstdint>
#include <span>

#include "snake3/hal/clock.hpp"

namespace snake3::sim {

// AX-12 stall torque at 12 V: 100 % of Max/Torque Limit (reference "Units").
inline constexpr double kStallTorqueNm = 1.5;
// 300° over 1023 units.
inline constexpr double kRadPerUnit = 300.0 / 1023.0 * 3.14159265358979323846 / 180.0;

struct JointState {
  std::uint8_t id = 0;
  double position_units = 512.0;       // where the horn is (fractional, 0..1023)
  double reference_units = 512.0;      // where an unhindered servo would be by now
  double velocity_units_per_s = 0.0;   // actual, signed: + = CCW (position increasing)
  double compliance_slope_units = 32;  // the servo's P zone, mean of CW/CCW slopes
  bool torque_on = false;
};

class LoadModel {
 public:
  virtual ~LoadModel() = default;
  // Fills load_nm[i] (N·m, + = the servo pushes CCW) for chain[i] at simulated time t: the
  // torque servo i must deliver to move as it does. Called after each motion step.
  virtual void loads(hal::Nanos t, std::span<const JointState> chain,
                     std::span<double> load_nm) = 0;
  // Velocity (units/s) the outside world imposes on servos whose torque is off (a body falling,
  // a hand turning the horn). Default: nothing moves an unpowered servo.
  virtual void back_drive(hal::Nanos /*t*/, std::span<const JointState> /*chain*/,
                          std::span<double> velocity_units_per_s) {
    for (auto& v : velocity_units_per_s) v = 0.0;
  }
};

// load = stall · (reference - position) / compliance_slope + viscous · ω.
// A free servo tracks its reference exactly, so only friction shows (≈ 0.24 N·m, 16 %, at the
// 114 rpm top speed). A stuck or blocked one falls behind its reference and the first term grows
// past its torque limit after about one compliance slope (32 units ≈ 9.4°) of lag, which is when
// a real AX-12 stalls into Overload.
class SimpleLoadModel final : public LoadModel {
 public:
  struct Params {
    double viscous_nm_per_radps = 0.02;
  };
  SimpleLoadModel() = default;
  explicit SimpleLoadModel(Params p) : p_(p) {}
  void loads(hal::Nanos t, std::span<const JointState> chain, std::span<double> load_nm) override;

 private:
  Params p_{};
};

}  // namespace snake3::sim
