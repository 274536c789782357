#pragma once
// The gait planner (issue 4, "Limits"): samples a whole gait, runs the inverse dynamics along it
// and checks it against the robot's limits before the robot moves. A violation is refused with a
// message naming the joint (our numbering: joint i between link i and link i+1, link 1 = head;
// paper joint = ours + 1), the time, the value, the limit and the parameter that fixes it, found
// by bisection on that parameter (not guessed).
//
// Horizon: the paper profile runs [0, T]; a continuous gait [0, duration]; a continuous gait that
// runs forever (duration 0) is planned over its start ramp, two wave periods at full amplitude
// and a stop ramp, which visits every state the endless run does (the cruise is periodic).
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "snake3/gait/params.hpp"

namespace snake3::gait {

// Per joint, our numbering (index i-1 = joint i): peaks of |phi|, |phi-dot|, |tau|, when they
// occur, and the margin left to each limit (limit - peak; negative = violated).
struct JointPeak {
  double angle_rad = 0, angle_t_s = 0;
  double speed_radps = 0, speed_t_s = 0;
  double torque_nm = 0, torque_t_s = 0;
  double angle_margin_rad = 0, speed_margin_radps = 0, torque_margin_nm = 0;
};

struct Violation {
  enum class Kind { kJointRange, kJointSpeed, kJointTorque, kStability };
  Kind kind = Kind::kJointTorque;
  int joint = 0;     // our numbering (1-based); 0 for the whole body (stability)
  double t_s = 0;    // when the worst excess happens
  double value = 0;  // SI: rad, rad/s, N m; stability: the CoM's distance outside its supports
  double limit = 0;  // SI, the usable limit (torque: max_torque_nm * (1 - torque_margin))
  std::string fix;   // e.g. "reduce gait.alpha below 0.41 rad or slow the wave (...)"
  // The numbers behind `fix` (0 = that parameter cannot fix it): the largest alpha and the
  // largest wave parameter (gait.accel for the paper profile, gait.wave_speed for the continuous
  // one; key in fix_wave_key) at which the whole gait passes, by bisection; each was checked.
  double fix_alpha_rad = 0;
  double fix_wave = 0;
  std::string fix_wave_key;
  double fix_ramp_s = 0;  // continuous profile: the shortest gait.ramp that passes

  // "joint 4 needs 1.71 N·m at t = 3.20 s > 1.50 N·m; reduce gait.alpha below 0.41 rad or slow
  // the wave (gait.wave_speed below 0.031 m/s)"
  [[nodiscard]] std::string describe() const;
};

class Plan {
 public:
  [[nodiscard]] int links() const { return links_; }
  [[nodiscard]] int joints() const { return links_ - 1; }
  [[nodiscard]] std::size_t size() const { return t_.size(); }
  [[nodiscard]] double rate_hz() const { return rate_hz_; }

  // Sample k (0..size()-1): SI units; the CSV columns of the issue.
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
  friend class Planner;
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
  std::optional<Violation> violation;  // empty: every limit holds over the whole plan
};

// Plan the gait sampled at rate_hz. Preconditions: every validate() of params.hpp is empty and
// rate_hz > 0 (the config layer checks them and reports the key).
[[nodiscard]] PlanResult plan(const RobotParams& robot, const GaitParams& gait,
                              const ContactParams& contact, const Limits& limits, double rate_hz);

// Only the check (no stored samples, stops at the first sample that breaks a limit): what the
// bisection for a Violation's fix evaluates. Empty when every limit holds.
[[nodiscard]] std::optional<Violation> first_violation(const RobotParams& robot,
                                                       const GaitParams& gait,
                                                       const ContactParams& contact,
                                                       const Limits& limits, double rate_hz);

// The time span plan() covers (see the header comment).
[[nodiscard]] double plan_horizon_s(const RobotParams& robot, const GaitParams& gait);

}  // namespace snake3::gait
