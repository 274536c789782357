#pragma once
// What `snake3 plan` reports about a planned gait: the sampled trajectory as columns, per-joint
// peaks and their margins to the limits, the summary text (stdout) and the CSV file.
//
// Joint numbering: ours (joint i between link i and link i+1, link 1 = the head); the summary
// also prints the paper's number (paper joint = ours + 1). Units: SI in the table and the CSV
// (s, m, rad, rad/s, rad/s^2, N·m); the summary shows angles in degrees, as the limits are
// given.
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/maneuver_plan.hpp"
#include "snake3/core/result.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::app {

// The sampled plan, one entry per sample in each column; per-joint columns are [joint][sample]
// with joint index i-1 for our joint i.
struct PlanTable {
  int joints = 0;  // n - 1
  std::vector<double> t_s, s_m, theta1_rad, xb_m, zb_m, com_x_m, com_z_m;
  std::vector<std::vector<double>> phi_rad, dphi_radps, ddphi_radps2, tau_nm;

  [[nodiscard]] std::size_t samples() const { return t_s.size(); }
  // Allocates every column for `joints` joints and `samples` samples (zeros).
  void resize(int joint_count, std::size_t sample_count);
};

// `snake3 plan` stores every sample twice (the planner's and the table's columns, about 640 bytes
// a sample for 8 joints): at most this many, about 64 MB. `snake3 run` stores none.
inline constexpr std::size_t kMaxPlanSamples = 100'000;

// The samples and the verdict `snake3 plan` reports, at rate_hz over the gait's horizon
// (gait::plan_horizon_s). An error naming the horizon, the rate and what to change when the
// table would exceed kMaxPlanSamples.
[[nodiscard]] Result<gait::PlanResult, std::string> plan_for_report(const config::GaitInputs& in,
                                                                    double rate_hz);

// The gait planner's samples as columns (a copy: the report and the plot work on columns).
[[nodiscard]] PlanTable table_from_plan(const gait::Plan& plan);

struct JointPeak {
  double angle_rad = 0, angle_t_s = 0;    // peak |phi| and when
  double speed_radps = 0, speed_t_s = 0;  // peak |phi-dot|
  double torque_nm = 0, torque_t_s = 0;   // peak |tau|
};

[[nodiscard]] std::vector<JointPeak> joint_peaks(const PlanTable& table);

// The joint (0-based index) with the largest peak |tau|.
[[nodiscard]] int joint_with_largest_torque(const std::vector<JointPeak>& peaks);

struct CoMTravel {
  double dx_m = 0;                  // com_x(end) - com_x(start)
  double z_min_m = 0, z_max_m = 0;  // range of the CoM height
  double head_dx_m = 0;             // x_b(end) - x_b(start)
};
[[nodiscard]] CoMTravel com_travel(const PlanTable& table);

// The summary printed on stdout: the parameters, then one line per joint (our numbering, with
// the paper's) with peak |angle|, |speed|, |torque| and the margin left to each limit, then the
// CoM travel. `verdict` is the last line ("limits: all respected" or the violation).
[[nodiscard]] std::string format_summary(const PlanTable& table, const config::Config& cfg,
                                         double rate_hz, const std::string& verdict);

// The `maneuvers:` section as planned (config::plan_maneuvers), printed after the gait's report:
// a heading, then one line per lift or lowering with its time, links, angle and ramp, the holding
// joint's planned torque against the usable torque, the head tip's and the lifted links'
// clearance, the CoM margin and PASS, or REFUSED with the refusal (the limit, its value and the
// most links this body lifts); empty without a `maneuvers:` section.
[[nodiscard]] std::string format_maneuvers(const config::ManeuverPlan& plan,
                                           const gait::Limits& limits);

// The plan CSV's header: t,s,theta1,x_b,z_b,phi1..,dphi1..,ddphi1..,tau1..,com_x,com_z.
[[nodiscard]] std::string csv_header(int joints);

// Header plus one row per sample, every value with 12 significant digits (the contract asks for at
// least 9, so that a reader can check derivatives by differences).
[[nodiscard]] Result<void, std::string> write_csv(const PlanTable& table, const std::string& path);

}  // namespace snake3::app
