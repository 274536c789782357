// The firmware runtime on the simple backend as `snake3 run --sim` builds it (sim.backend:
// simple, a robot description): the servos carry the planner's inverse dynamics of the body
// (sim::DynamicsLoadModel), so
//  - the shipped gait's measured loads reach what the planner predicts for it (about 1 N·m at
//    the middle joints), not the few hundredths of a N·m of friction alone;
//  - a gait the planner refuses for torque, run with the check skipped, overloads the virtual
//    servos and the firmware stops by its fault rules with exit 3, as on the physics backend.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "sim_connection.hpp"
#include "sim_fixture.hpp"

namespace snake3::app {
namespace {

using namespace testing;  // sim_fixture.hpp, sim_connection.hpp

constexpr int kJoints = 8;

using SimpleRun = testing::ConnectionRun;

// The connection of `snake3 run --sim` for `cfg`, the Robot on it (Robot::run()'s steps, keeping
// a start-up refusal's message).
SimpleRun run_on_simple(const config::Config& cfg, RunOptions opt) {
  return testing::run_on_connection(
      cfg, std::move(opt),
      [](Connection& conn, RunOptions&) {
        EXPECT_EQ(conn.physics(), nullptr);
        return true;
      },
      [](Connection&) {});
}

// 10 s of the shipped gait (2 s ramp, cruise, stop ramp inside the cut). The model is the
// planner's, evaluated at the servos' state instead of the plan's samples, so what differs is:
//  - the sticking support: where the body rests on two supports that could both stick, the
//    friction is statically indeterminate and Locomotion keeps the support that stuck before
//    (its anchor). The servos' motion (positions a tick ahead at 1.2x the planned speed, filtered
//    rates) reaches the switch at the end of a lifted phase a step apart from the plan's samples,
//    and the run may stick at the other end of the bridge: the two choices differ by mu·N times
//    the joints' heights, about 0.15 N·m at joints 2 and 7 of this gait (the same motion fed
//    exactly, sample by sample, shows it too);
//  - Present Load reads in steps of 1.5/1023 N·m, the feedback samples every 10 ms, friction
//    adds 0.02 N·m/(rad/s) at under 1 rad/s.
// Hence: each joint's peak within 0.2 N·m of its prediction, the overall peak within 15 %.
TEST(SimpleBackendRun, TheShippedGaitLoadsTheServosAsThePlannerPredicts) {
  const auto cfg = fum_config();
  const auto csv = temp_csv("simple-loads");
  const SimpleRun r = run_on_simple(cfg, sim_options(10.0, csv));
  ASSERT_EQ(r.exit_code, kExitOk) << r.summary.outcome << " " << r.summary.fault_text;
  ASSERT_EQ(r.summary.joints.size(), static_cast<std::size_t>(kJoints));
  double peak_load = 0, peak_plan = 0;
  for (int j = 0; j < kJoints; ++j) {
    const JointSummary& js = r.summary.joints[static_cast<std::size_t>(j)];
    peak_load = std::max(peak_load, js.peak_load_nm);
    peak_plan = std::max(peak_plan, js.peak_predicted_torque_nm);
    EXPECT_NEAR(js.peak_load_nm, js.peak_predicted_torque_nm, 0.2) << "joint " << j + 1;
  }
  // The planner's figure for this gait (configs/fum-snake3.yaml: about 1.03-1.12 N·m).
  EXPECT_GT(peak_plan, 0.9);
  EXPECT_LT(peak_plan, 1.3);
  EXPECT_NEAR(peak_load / peak_plan, 1.0, 0.15) << "load " << peak_load << " plan " << peak_plan;
  // The telemetry's load columns show it too (not only the summary).
  const Csv c = read_csv(csv);
  ASSERT_FALSE(c.rows.empty());
  double csv_peak = 0;
  for (int j = 1; j <= kJoints; ++j) {
    const std::size_t col = c.col("load" + std::to_string(j));
    for (const auto& row : c.rows) {
      if (!row[col].empty()) csv_peak = std::max(csv_peak, std::abs(std::stod(row[col])));
    }
  }
  EXPECT_NEAR(csv_peak, peak_load, 0.01);
  std::filesystem::remove(csv);
}

// 0.6 kg links (a payload) at the shipped gait: the planner refuses it for torque (~4 N·m); the
// body on the simple backend needs it too, and a virtual AX-12 trips its Overload alarm.
TEST(SimpleBackendRun, AGaitRefusedForTorqueOverloadsTheServosAndStopsWithExit3) {
  const auto cfg = fum_config({"robot.link_mass=0.6"});
  {
    const SimpleRun refused = run_on_simple(cfg, sim_options(8.0));
    EXPECT_EQ(refused.exit_code, kExitRefused);
    EXPECT_NE(refused.startup_error.find("N·m"), std::string::npos) << refused.startup_error;
    EXPECT_EQ(refused.summary.ticks, 0);
  }
  const auto csv = temp_csv("simple-overload");
  RunOptions opt = sim_options(8.0, csv);
  opt.plan_check = false;
  const SimpleRun r = run_on_simple(cfg, opt);
  ASSERT_NO_FATAL_FAILURE(testing::expect_overload_stop(r, 8.0, kJoints));
  const Fault& f = r.summary.fault;
  // The faulted joint is one the plan loads beyond the limit. Its measured peak need not be:
  // the body's load steps when a point leaves the ground (the support set changes), so it can
  // pass 1.5 N·m between two 10 ms reads, and the alarm fires on the first motion piece past it.
  const auto j = static_cast<std::size_t>(f.joint - 1);
  EXPECT_GT(r.summary.joints[j].peak_predicted_torque_nm, 1.5) << "joint " << f.joint;
  ASSERT_NO_FATAL_FAILURE(testing::expect_overload_in_telemetry(csv, f));
  std::filesystem::remove(csv);
}

}  // namespace
}  // namespace snake3::app
