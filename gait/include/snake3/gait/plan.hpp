#pragma once
// The gait planner: runs the inverse dynamics along a gait and checks it against the robot's
// limits before the robot moves. A violation is refused with the joint (our numbering: joint i
// between link i and link i+1, link 1 = head; paper joint = ours + 1), the time, the value, the
// limit and the parameter changes that fix it, found by bisection on that parameter (not
// guessed). The library returns the change as a value (which parameter, which bound); its
// caller names the parameter to the user (the firmware by its configuration key).
//
// Two entry points:
//  - check(): the verdict and the per-joint peaks, in memory bounded by the gait's own shape
//    (no sample is stored), whatever the run length. This is what `snake3 run` uses.
//  - plan(): every sample at a given rate over a bounded horizon, for `snake3 plan`'s CSV and
//    plot; its verdict is check()'s.
//
// Check step (the rule, independent of the loop rate, so no loop rate can skip a violation):
//  - the cruise is sampled at least at kMinCheckRateHz and at least kSamplesPerWave times per
//    wave period at the gait's fastest wave speed: a joint's angle, speed and torque are
//    harmonics of that period, and a sinusoid sampled N times a period is read within
//    1 - cos(pi / N) of its peak (3e-4 for N = 128; 5e-3 for its 4th harmonic);
//  - each amplitude ramp (start, end, stop) is sampled at least kSamplesPerRamp times over its
//    length (the envelope's rate drives the joints there), and never coarser than the cruise.
//  Steps divide their span exactly (a whole number of samples a period), so every wave period
//  is sampled at the same phases.
//  The rule reads smooth motion; a torque spike at a contact switch narrower than the step can
//  be under-read (tests/gait/test_check.cpp: within 0.1 % up to 0.5 m/s, 3 % at 1 m/s with a
//  0.2 s ramp, where the joints turn at twice the AX-12's speed limit and are refused for it).
//
// Span: the continuous gait is periodic between its ramps (the shape depends on s mod L/K_n, and
// s-dot is constant), and so is the body's state once its contact has settled into the cycle.
// check() therefore runs the start ramp, then whole wave periods at full amplitude until two in a
// row give the same peaks of every joint and end in the same contact state (usually the second:
// one period, proven by the next; at most kMaxSettlePeriods), then continues the same body state
// a whole number of periods later with the rest of the last period and the stop ramp (the
// gait's end ramp, the stop of a cut run, or, for a gait that runs until stopped, a stop after
// the checked periods). The samples checked are bounded by the gait (2 ramps and at most
// kMaxSettlePeriods + 1 periods) whatever the run's length. A motion that has not settled by
// then (a body sliding on every support keeps a velocity it integrates) is checked sample by
// sample to its end (settled = false). The paper profile (eq. 49) accelerates and brakes the wave
// itself, so it is not periodic; it is checked over its own duration T (or its cut, if shorter).
#include <cstddef>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "snake3/gait/params.hpp"

namespace snake3::gait {

inline constexpr double kMinCheckRateHz = 200.0;
inline constexpr int kSamplesPerWave = 128;
inline constexpr int kSamplesPerRamp = 128;
inline constexpr int kMaxSettlePeriods = 16;
// The most inverse-dynamics samples one check evaluates. The step follows the wave period, so a
// gait with an absurd K_n or wave speed (or a long one that never settles) would ask for more
// samples than any run can afford: such a check stops before it starts the stretch that would
// pass this bound, and its verdict is a refusal (Violation::Kind::kUnchecked), never a pass.
// A sample costs 1.6 us of CPU on the development PC (bench_gait
// BM_SampleWithInverseDynamics/9) and, estimated, about a hundred times that on the board's ARM9
// without an FPU, so the bound is a time bound (0.3 s of CPU on the PC): the shipped gait checks
// 4 001 samples; a paper profile of gait::Ranges::kPaperDurationMaxS (600 s) at kMinCheckRateHz
// is 120 001.
inline constexpr std::size_t kMaxCheckSamples = 200'000;
// The remedies' bisections together (each try of a changed gait is a whole check) evaluate at
// most this many samples; a bisection cut short keeps the value it last proved (a remedy that is
// safe but less tight).
inline constexpr std::size_t kMaxRemedySamples = 4 * kMaxCheckSamples;
// How often (in samples) a check asks its cancellation hook whether to stop.
inline constexpr std::size_t kCancelPollSamples = 256;

// A cancellation hook: called every kCancelPollSamples samples (and before each bisection of
// the remedies); true stops the check at once with a kUnchecked verdict (kCancelled). The
// firmware passes one that reads its stop signals; the library knows nothing of signals.
using Cancel = std::function<bool()>;

// Per joint, our numbering (index i-1 = joint i): peaks of |phi|, |phi-dot|, |tau|, when they
// occur, and the margin left to each limit (limit - peak; negative = violated).
struct JointPeak {
  double angle_rad = 0, angle_t_s = 0;
  double speed_radps = 0, speed_t_s = 0;
  double torque_nm = 0, torque_t_s = 0;
  double angle_margin_rad = 0, speed_margin_radps = 0, torque_margin_nm = 0;
};

// The parameters the planner's advice names: the gait's (GaitParams) and the limits' (Limits).
enum class Param {
  kAlpha,       // GaitParams::alpha_rad (rad)
  kKn,          // GaitParams::kn (waves on the body)
  kWaveSpeed,   // GaitParams::wave_speed_mps (m/s), continuous profile
  kAccel,       // GaitParams::accel_mps2 (m/s^2), paper profile
  kRamp,        // GaitParams::ramp_s (s)
  kJointRange,  // Limits::joint_range_deg
  kMaxTorque,   // Limits::max_torque_nm
};

// One change that makes the gait pass: `param` below, above or set to `value` (SI as in Param).
struct Remedy {
  enum class Bound { kBelow, kAbove, kTo };
  Param param = Param::kAlpha;
  Bound bound = Bound::kBelow;
  double value = 0;
};

struct Violation {
  // kUnchecked: the gait was not verified (see `unchecked`), so it is refused whatever its
  // motion would be; `value` is the samples the rule asks for (kTooManySamples) or those done.
  enum class Kind { kJointRange, kJointSpeed, kJointTorque, kStability, kUnchecked };
  enum class Unchecked {
    kNone,
    kNoSamples,       // the rule gave no sample to check (nothing was verified)
    kTooManySamples,  // more than kMaxCheckSamples (limit = the bound)
    kCancelled,       // the cancellation hook asked to stop
  };
  Kind kind = Kind::kJointTorque;
  int joint = 0;     // our numbering (1-based); 0 for the whole body (stability)
  double t_s = 0;    // when the worst excess happens
  double value = 0;  // SI: rad, rad/s, N m; stability: 1 (tipped)
  double limit = 0;  // SI, the usable limit (torque: max_torque_nm * (1 - torque_margin))
  // The changes that fix it, any one suffices (in the order they are offered). For kStability
  // with K_n < 2 the first is {kKn, kTo, 2}. Empty: no smaller alpha or slower wave fixes it.
  std::vector<Remedy> remedies;
  // A torque only a smaller alpha fixes: the load is mostly gravity, a slower wave does not help.
  bool gravity_bound = false;
  // The numbers behind `remedies` (0 = that parameter cannot fix it): the largest alpha and the
  // largest wave parameter (Param::kAccel for the paper profile, kWaveSpeed for the continuous
  // one; which in fix_wave_param) at which the whole gait passes, by bisection; each was checked.
  double fix_alpha_rad = 0;
  double fix_wave = 0;
  Param fix_wave_param = Param::kWaveSpeed;
  double fix_ramp_s = 0;                   // continuous profile: the shortest ramp that passes
  Unchecked unchecked = Unchecked::kNone;  // kind == kUnchecked: why
};

// What a run adds to the gait: a cut (a stop ramp that ends at cut_s, the run's length when it
// is shorter than the gait) and the ramp of a stop request (a cut, or, for a gait that runs until
// stopped, the stop the check ends with). stop_ramp_s <= 0: the gait's own ramp (continuous
// profile), 1 s (paper profile).
struct RunSpan {
  double cut_s = std::numeric_limits<double>::infinity();
  double stop_ramp_s = 0;
};

// The bounded check's result: no samples, only what the firmware reports.
struct Check {
  std::optional<Violation> violation;  // empty: every limit holds (the worst one, with remedies)
  std::vector<JointPeak> peaks;        // one per joint, index i-1 = our joint i
  std::size_t samples = 0;             // inverse-dynamics samples evaluated
  double finest_step_s = 0;            // the smallest step the rule chose
  double end_s = 0;                    // when the run comes to rest (infinity: runs until stopped)
  bool periodic = false;               // the periodic shortcut was taken (see above)
  bool settled = false;                // two periods in a row were alike
  int periods = 0;                     // whole periods checked at full amplitude
  int tip_count = 0;                   // samples where the body tipped
  double min_stability_margin_m = 0;
  bool cancelled = false;  // the cancellation hook stopped it (a kUnchecked verdict)
};

// The check step of the cruise and of a ramp of length ramp_s (see the rule above): the largest
// step that divides span_s into whole samples, at most 1 / kMinCheckRateHz, at most
// wave_period / kSamplesPerWave, and (ramp_s > 0) at most ramp_s / kSamplesPerRamp.
[[nodiscard]] double check_step_s(const RobotParams& robot, const GaitParams& gait, double ramp_s,
                                  double span_s);

// Check the whole gait (with the run's cut and stop) against the limits; with its remedies when
// refused. Preconditions: every validate() of params.hpp is empty. Whatever the numbers, it
// ends: at most kMaxCheckSamples samples for the verdict, and as many for each of the remedies'
// bisection steps; a check that verified nothing (no sample, the bound, `cancel`) is refused.
[[nodiscard]] Check check(const RobotParams& robot, const GaitParams& gait,
                          const ContactParams& contact, const Limits& limits,
                          const RunSpan& span = {}, const Cancel& cancel = {});

// Only the verdict (stops at the first sample that breaks a limit, no remedies): what the
// bisection for the remedies evaluates. Empty when every limit holds.
[[nodiscard]] std::optional<Violation> first_violation(
    const RobotParams& robot, const GaitParams& gait, const ContactParams& contact,
    const Limits& limits, const RunSpan& span = {}, const Cancel& cancel = {});

// Every sample of a gait, for printing and plotting.
class Plan {
 public:
  [[nodiscard]] int links() const { return links_; }
  [[nodiscard]] int joints() const { return links_ - 1; }
  [[nodiscard]] std::size_t size() const { return t_.size(); }
  [[nodiscard]] double rate_hz() const { return rate_hz_; }

  // Sample k (0..size()-1): SI units; the CSV columns of `snake3 plan`.
  [[nodiscard]] double t(std::size_t k) const { return t_[k]; }
  [[nodiscard]] double s(std::size_t k) const { return s_[k]; }
  [[nodiscard]] double theta1(std::size_t k) const { return theta1_[k]; }
  [[nodiscard]] double x_b(std::size_t k) const { return xb_[k]; }
  [[nodiscard]] double z_b(std::size_t k) const { return zb_[k]; }
  [[nodiscard]] double com_x(std::size_t k) const { return comx_[k]; }
  [[nodiscard]] double com_z(std::size_t k) const { return comz_[k]; }
  // Joint j = 0..joints()-1 is our joint j+1.
  [[nodiscard]] double phi(std::size_t k, int j) const { return phi_[at(k, j)]; }
  [[nodiscard]] double dphi(std::size_t k, int j) const { return dphi_[at(k, j)]; }
  [[nodiscard]] double ddphi(std::size_t k, int j) const { return ddphi_[at(k, j)]; }
  [[nodiscard]] double tau(std::size_t k, int j) const { return tau_[at(k, j)]; }
  // Extra per-sample diagnostics.
  [[nodiscard]] int supports(std::size_t k) const { return supports_[k]; }  // load points
  [[nodiscard]] double min_normal(std::size_t k) const { return min_normal_[k]; }
  [[nodiscard]] bool tipped(std::size_t k) const { return tipped_[k] != 0; }

  // Peaks over these samples (the check's peaks may be slightly higher: it samples finer).
  [[nodiscard]] const std::vector<JointPeak>& peaks() const { return peaks_; }
  // The body CoM's displacement over the plan (m). Head-first progress is toward -x in the
  // paper's frame (the body lies along +x from the head), so crawling forward gives a negative x.
  [[nodiscard]] double com_travel_x_m() const {
    return comx_.empty() ? 0 : comx_.back() - comx_.front();
  }
  [[nodiscard]] double com_z_range_m() const { return com_z_max_ - com_z_min_; }
  [[nodiscard]] int tip_count() const { return tips_; }
  [[nodiscard]] double min_stability_margin_m() const { return min_margin_; }

 private:
  friend class Sampler;
  [[nodiscard]] std::size_t at(std::size_t k, int j) const {
    return k * static_cast<std::size_t>(links_ - 1) + static_cast<std::size_t>(j);
  }
  int links_ = 0;
  double rate_hz_ = 0;
  std::vector<double> t_, s_, theta1_, xb_, zb_, comx_, comz_, min_normal_;
  std::vector<int> supports_;
  std::vector<char> tipped_;
  std::vector<double> phi_, dphi_, ddphi_, tau_;  // row-major: sample k, joint j
  std::vector<JointPeak> peaks_;
  double com_z_min_ = 0, com_z_max_ = 0;
  int tips_ = 0;
  double min_margin_ = 0;
};

struct PlanResult {
  Plan plan;
  std::optional<Violation> violation;  // check()'s verdict on the same gait
};

// The time span plan() samples: the paper profile [0, T]; a continuous gait [0, duration]; one
// that runs forever (duration 0) over its start ramp, two wave periods at full amplitude and a
// stop ramp.
[[nodiscard]] double plan_horizon_s(const RobotParams& robot, const GaitParams& gait);

// The number of samples plan() stores at rate_hz (memory: about 40 doubles a sample for 8
// joints); callers bound it before planning.
[[nodiscard]] std::size_t plan_samples(const RobotParams& robot, const GaitParams& gait,
                                       double rate_hz);

// Sample the gait at rate_hz over plan_horizon_s() and give check()'s verdict. Preconditions:
// every validate() of params.hpp is empty and rate_hz > 0 (the config layer checks them and
// reports the key); plan_samples() fits the caller's memory.
[[nodiscard]] PlanResult plan(const RobotParams& robot, const GaitParams& gait,
                              const ContactParams& contact, const Limits& limits, double rate_hz);

}  // namespace snake3::gait
