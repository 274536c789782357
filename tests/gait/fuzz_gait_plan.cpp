// libFuzzer target for the planner's parameters: any robot and gait numbers the library accepts
// (validate() empty: its documented precondition), including the absurd ones a typing mistake
// gives (K_n = 1e20, a wave speed of 1e-300, NaN-free but huge or tiny), must
//  - end (the check is bounded by gait::kMaxCheckSamples; a hang is libFuzzer's -timeout),
//  - never pass without samples, nor with more samples than the bound,
//  - never pass with a peak outside a limit (or a NaN peak),
//  - stop at once, refused, when its cancellation hook says so.
// The numbers come from the input as raw doubles (every bit pattern) or scaled from a byte
// (log-uniform over many decades), so both the schema's ranges and far outside them are tried.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <numbers>

#include "snake3/gait/params.hpp"
#include "snake3/gait/plan.hpp"

namespace {

using namespace snake3::gait;

class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }

  // A positive number: raw bits (mode 0), or 10^e with e spread over [-12, 24] (mode 1), or
  // near `typical` (mode 2, within a factor of 4 either way).
  double positive(double typical) {
    const std::uint8_t mode = byte() % 3;
    if (mode == 0) {
      std::uint64_t bits = 0;
      for (int i = 0; i < 8; ++i) bits = (bits << 8) | byte();
      double v = 0;
      std::memcpy(&v, &bits, sizeof v);
      return std::abs(v);
    }
    if (mode == 1) return std::pow(10.0, -12.0 + 36.0 * byte() / 255.0);
    return typical * std::pow(4.0, (byte() - 127.5) / 127.5);
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

[[noreturn]] void fail_case() {
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  const int links = 2 + in.byte() % (kMaxLinks - 1);
  RobotParams robot = RobotParams::uniform_rods(links, in.positive(0.074), in.positive(0.156));
  GaitParams gait;
  gait.profile = in.byte() % 2 == 0 ? Profile::kContinuous : Profile::kPaper;
  gait.alpha_rad = std::fmod(in.positive(0.5), 3.14);
  gait.kn = in.positive(2.0);
  gait.body_length_m = in.byte() % 2 == 0 ? 0.0 : in.positive(robot.total_length_m());
  gait.wave_speed_mps = (in.byte() % 2 == 0 ? 1 : -1) * in.positive(0.05);
  gait.accel_mps2 = in.positive(0.0625);
  gait.ramp_s = in.positive(2.0);
  gait.duration_s = in.byte() % 4 == 0 ? 0.0 : in.positive(20.0);
  if (gait.profile == Profile::kContinuous && gait.duration_s > 0 &&
      2 * gait.ramp_s > gait.duration_s) {
    gait.duration_s = 2 * gait.ramp_s;
  }
  ContactParams contact;
  Limits limits;
  if (validate(robot, gait) || validate(contact) || validate(limits)) return 0;
  RunSpan span;
  if (in.byte() % 2 == 0) span.cut_s = in.positive(10.0);

  // The cheap verdict first (what the remedies' bisection evaluates), then the full check.
  const auto first = first_violation(robot, gait, contact, limits, span);
  const Check c = check(robot, gait, contact, limits, span);
  if (c.samples > kMaxCheckSamples) fail_case();
  if (first.has_value() != c.violation.has_value()) fail_case();
  if (!c.violation) {
    if (c.samples == 0) fail_case();
    const double range = 0.5 * limits.joint_range_deg * std::numbers::pi / 180.0;
    const double speed = limits.max_joint_speed_dps * std::numbers::pi / 180.0;
    for (const JointPeak& p : c.peaks) {
      if (!(p.angle_rad <= range) || !(p.speed_radps <= speed) ||
          !(p.torque_nm <= limits.usable_torque_nm())) {
        fail_case();
      }
    }
  }
  if (c.cancelled) fail_case();

  // A hook that says stop on its first call stops any check long enough to ask it, refused.
  int calls = 0;
  const Check stopped =
      check(robot, gait, contact, limits, span, [&calls] { return ++calls >= 1; });
  if (!stopped.violation) fail_case();
  if (stopped.cancelled && stopped.violation->unchecked != Violation::Unchecked::kCancelled) {
    fail_case();
  }
  if (stopped.samples > kCancelPollSamples) fail_case();
  return 0;
}
