// What `snake3 plan` writes: the CSV has exactly the issue's columns, one row per sample and
// values precise enough to check derivatives by differences; peaks take |value| and remember
// when; the summary names every joint in both numberings and the CoM travel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "plan/plan_report.hpp"
#include "snake3/config/plan_advice.hpp"

namespace {

using snake3::app::PlanTable;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

// Two joints, five samples of awkward values (not representable in few digits).
PlanTable small_table() {
  PlanTable t;
  t.resize(2, 5);
  for (std::size_t k = 0; k < 5; ++k) {
    const double x = static_cast<double>(k);
    t.t_s[k] = 0.01 * x;
    t.s_m[k] = std::sqrt(2.0) * 1e-3 * x;
    t.theta1_rad[k] = std::numbers::pi / 6.0 - 1e-7 * x;
    t.xb_m[k] = -0.0123456789012345 * x;
    t.zb_m[k] = 1e-9 / 3.0;
    t.com_x_m[k] = 0.8 - 0.001 * x;
    t.com_z_m[k] = 0.01 + 0.001 * std::sin(x);
    for (std::size_t j = 0; j < 2; ++j) {
      t.phi_rad[j][k] = 0.5 * std::sin(x + static_cast<double>(j));
      t.dphi_radps[j][k] = 2.0 * std::cos(x) / 3.0;
      t.ddphi_radps2[j][k] = -1.0 / 7.0 * x;
      t.tau_nm[j][k] = (j == 0 ? -1.0 : 0.5) * std::exp(-x) / 9.0;
    }
  }
  return t;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed())))
      .string();
}

TEST(PlanCsv, TheHeaderHasTheIssuesColumns) {
  EXPECT_EQ(snake3::app::csv_header(2),
            "t,s,theta1,x_b,z_b,phi1,phi2,dphi1,dphi2,ddphi1,ddphi2,tau1,tau2,com_x,com_z");
  EXPECT_EQ(split(snake3::app::csv_header(8)).size(), 5U + 4U * 8U + 2U);
}

TEST(PlanCsv, OneRowPerSampleWithAtLeastNineSignificantDigits) {
  const PlanTable t = small_table();
  const std::string path = temp_path("plan.csv");
  ASSERT_TRUE(snake3::app::write_csv(t, path).has_value());
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const auto header = split(line);
  EXPECT_EQ(line, snake3::app::csv_header(2));
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    ASSERT_EQ(cells.size(), header.size()) << line;
    const std::size_t k = rows;
    const std::vector<double> expect{t.t_s[k],
                                     t.s_m[k],
                                     t.theta1_rad[k],
                                     t.xb_m[k],
                                     t.zb_m[k],
                                     t.phi_rad[0][k],
                                     t.phi_rad[1][k],
                                     t.dphi_radps[0][k],
                                     t.dphi_radps[1][k],
                                     t.ddphi_radps2[0][k],
                                     t.ddphi_radps2[1][k],
                                     t.tau_nm[0][k],
                                     t.tau_nm[1][k],
                                     t.com_x_m[k],
                                     t.com_z_m[k]};
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const double v = std::stod(cells[c]);
      // 9 significant digits means a relative error below 5e-9.
      EXPECT_LE(std::abs(v - expect[c]), 5e-10 * std::abs(expect[c]))
          << header[c] << " row " << k << ": " << cells[c];
    }
    ++rows;
  }
  EXPECT_EQ(rows, t.samples());
  std::filesystem::remove(path);
}

TEST(PlanCsv, AnUnwritablePathIsAnError) {
  const auto r = snake3::app::write_csv(small_table(), "/nonexistent-dir/plan.csv");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().find("/nonexistent-dir/plan.csv"), std::string::npos);
}

TEST(PlanPeaks, PeaksAreOfTheMagnitudeAndRememberTheTime) {
  const PlanTable t = small_table();
  const auto peaks = snake3::app::joint_peaks(t);
  ASSERT_EQ(peaks.size(), 2U);
  EXPECT_DOUBLE_EQ(peaks[0].torque_nm, 1.0 / 9.0);  // from -1/9 at t = 0
  EXPECT_DOUBLE_EQ(peaks[0].torque_t_s, 0.0);
  EXPECT_DOUBLE_EQ(peaks[0].angle_rad, 0.5 * std::abs(std::sin(2.0)));
  EXPECT_DOUBLE_EQ(peaks[0].angle_t_s, 0.02);
  EXPECT_DOUBLE_EQ(peaks[1].angle_rad, 0.5 * std::abs(std::sin(5.0)));  // sin(4 + 1)
  EXPECT_DOUBLE_EQ(peaks[1].angle_t_s, 0.04);
  EXPECT_DOUBLE_EQ(peaks[0].speed_radps, 2.0 / 3.0);
  EXPECT_EQ(snake3::app::joint_with_largest_torque(peaks), 0);
}

TEST(PlanSummary, NamesEveryJointInBothNumberingsAndTheCoMTravel) {
  snake3::config::Config cfg;
  cfg.robot.name = "test robot";
  cfg.robot.links = 3;
  const std::string s = snake3::app::format_summary(small_table(), cfg, 100.0, "limits: ok");
  EXPECT_NE(s.find("test robot"), std::string::npos);
  EXPECT_NE(s.find("our numbering"), std::string::npos);
  // joint 1 = paper 2; peak |phi| of joint 1 = 0.5 |sin 2| rad = 26.05 deg, margin 62.5 - that.
  EXPECT_NE(s.find("    1     2 |     26.05     36.45 |"), std::string::npos) << s;
  EXPECT_NE(s.find("    2     3 |"), std::string::npos) << s;
  EXPECT_NE(s.find("CoM travel: dx = -0.0040 m"), std::string::npos) << s;
  EXPECT_NE(s.find("largest torque: joint 1 (paper 2)"), std::string::npos) << s;
  EXPECT_EQ(s.substr(s.size() - 11), "limits: ok\n");
}

TEST(PlanTable, TheGaitPlanArrivesColumnByColumnAndPeaksAgreeWithThePlanners) {
  const auto robot = snake3::gait::RobotParams::uniform_rods(5, 0.08, 0.15);
  snake3::gait::GaitParams gait;
  gait.alpha_rad = 0.5;
  gait.kn = 2.0;
  gait.profile = snake3::gait::Profile::kContinuous;
  gait.duration_s = 6.0;
  gait.wave_speed_mps = 0.05;
  gait.ramp_s = 1.0;
  const auto result =
      snake3::gait::plan(robot, gait, snake3::gait::ContactParams{}, snake3::gait::Limits{}, 200.0);
  const auto& plan = result.plan;
  const PlanTable t = snake3::app::table_from_plan(plan);
  ASSERT_EQ(t.joints, 4);
  ASSERT_EQ(t.samples(), plan.size());
  ASSERT_GT(t.samples(), 100U);
  for (std::size_t k : {std::size_t{0}, t.samples() / 3, t.samples() - 1}) {
    EXPECT_EQ(t.t_s[k], plan.t(k));
    EXPECT_EQ(t.s_m[k], plan.s(k));
    EXPECT_EQ(t.theta1_rad[k], plan.theta1(k));
    EXPECT_EQ(t.xb_m[k], plan.x_b(k));
    EXPECT_EQ(t.zb_m[k], plan.z_b(k));
    EXPECT_EQ(t.com_x_m[k], plan.com_x(k));
    EXPECT_EQ(t.com_z_m[k], plan.com_z(k));
    for (int j = 0; j < 4; ++j) {
      const auto u = static_cast<std::size_t>(j);
      EXPECT_EQ(t.phi_rad[u][k], plan.phi(k, j));
      EXPECT_EQ(t.dphi_radps[u][k], plan.dphi(k, j));
      EXPECT_EQ(t.ddphi_radps2[u][k], plan.ddphi(k, j));
      EXPECT_EQ(t.tau_nm[u][k], plan.tau(k, j));
    }
  }
  // Two computations of the same peaks: the summary's and the planner's.
  const auto mine = snake3::app::joint_peaks(t);
  ASSERT_EQ(mine.size(), plan.peaks().size());
  for (std::size_t j = 0; j < mine.size(); ++j) {
    EXPECT_DOUBLE_EQ(mine[j].angle_rad, plan.peaks()[j].angle_rad) << j;
    EXPECT_DOUBLE_EQ(mine[j].speed_radps, plan.peaks()[j].speed_radps) << j;
    EXPECT_DOUBLE_EQ(mine[j].torque_nm, plan.peaks()[j].torque_nm) << j;
  }
  EXPECT_DOUBLE_EQ(snake3::app::com_travel(t).dx_m, plan.com_travel_x_m());
}

// The planner returns what to change as values; the config layer names the keys and writes the
// message the user reads, word for word as before.
TEST(PlanAdvice, NamesTheConfigurationKeys) {
  using snake3::gait::Param;
  using snake3::gait::Remedy;
  using snake3::gait::Violation;
  Violation v;
  v.kind = Violation::Kind::kJointTorque;
  v.joint = 4;
  v.t_s = 3.2;
  v.value = 1.71;
  v.limit = 1.5;
  v.remedies = {{Param::kAlpha, Remedy::Bound::kBelow, 0.41},
                {Param::kWaveSpeed, Remedy::Bound::kBelow, 0.031}};
  EXPECT_EQ(snake3::config::describe(v),
            "joint 4 needs 1.71 N·m at t = 3.20 s > 1.50 N·m; reduce gait.alpha below 0.410 rad "
            "or slow the wave (gait.wave_speed below 0.031 m/s)");
  v.remedies = {{Param::kAlpha, Remedy::Bound::kBelow, 0.2}};
  v.gravity_bound = true;
  EXPECT_EQ(snake3::config::describe_remedies(v),
            "reduce gait.alpha below 0.200 rad (slowing the wave does not help: the load is "
            "mostly gravity)");
  v.remedies.clear();
  v.gravity_bound = false;
  EXPECT_EQ(snake3::config::describe_remedies(v),
            "no smaller gait.alpha or slower wave fixes it: raise limits.max_torque_nm or lighten "
            "the links");
  v.kind = Violation::Kind::kJointSpeed;
  v.value = 4.0;
  v.limit = 3.5;
  v.remedies = {{Param::kAccel, Remedy::Bound::kBelow, 0.05},
                {Param::kRamp, Remedy::Bound::kAbove, 2.5}};
  EXPECT_EQ(snake3::config::describe(v),
            "joint 4 turns at 229.2°/s at t = 3.20 s > 200.5°/s; slow the wave (gait.accel below "
            "0.05 m/s^2) or lengthen gait.ramp above 2.500 s");
  v.kind = Violation::Kind::kJointRange;
  v.value = 0.7;
  v.limit = 0.5;
  v.remedies = {{Param::kAlpha, Remedy::Bound::kBelow, 0.3}};
  EXPECT_EQ(snake3::config::describe(v),
            "joint 4 bends 40.1° at t = 3.20 s > 28.6° (half of limits.joint_range_deg); reduce "
            "gait.alpha below 0.300 rad");
  v.kind = Violation::Kind::kStability;
  v.joint = 0;
  v.remedies = {{Param::kKn, Remedy::Bound::kTo, 2}};
  EXPECT_EQ(snake3::config::describe(v),
            "static stability lost at t = 3.20 s: the CoM left the span of its outermost "
            "supports and the body tips; raise gait.kn to 2 (at least two supports under the "
            "CoM, section 6.2)");
  for (const Param p : {Param::kAlpha, Param::kKn, Param::kWaveSpeed, Param::kAccel, Param::kRamp,
                        Param::kJointRange, Param::kMaxTorque}) {
    EXPECT_TRUE(std::regex_match(std::string(snake3::config::config_key(p)),
                                 std::regex(R"((gait|limits)\.[a-z_]+)")));
  }
}

// A real refusal through the planner reads as the user always read it.
TEST(PlanAdvice, TorqueRefusalOfThePlanner) {
  const auto robot = snake3::gait::RobotParams::uniform_rods(9, 0.670 / 9, 1.4 / 9);
  snake3::gait::GaitParams g;
  g.alpha_rad = std::numbers::pi / 6;
  g.duration_s = 12;
  snake3::gait::Limits l;
  l.max_torque_nm = 0.9;
  snake3::gait::ContactParams c;
  c.rule = snake3::gait::SupportRule::kMinimumNorm;
  const auto r = snake3::gait::check(robot, g, c, l);
  ASSERT_TRUE(r.violation.has_value());
  const std::string msg = snake3::config::describe(*r.violation);
  EXPECT_TRUE(std::regex_search(
      msg, std::regex(R"(^joint [1-8] needs [0-9]+\.[0-9]{2} N·m at t = [0-9]+\.[0-9]{2} s > )"
                      R"(0\.90 N·m; reduce gait\.alpha below 0\.[0-9]{3} rad)")))
      << msg;
}

// `snake3 plan` stores its samples: a table beyond kMaxPlanSamples is refused with what to do,
// before anything is allocated for it.
TEST(PlanForReport, RefusesATableBeyondItsBound) {
  snake3::config::GaitInputs in;
  in.robot = snake3::gait::RobotParams::uniform_rods(9, 0.670 / 9, 1.4 / 9);
  in.gait.duration_s = 3600;
  const auto big = snake3::app::plan_for_report(in, 1000);
  ASSERT_FALSE(big);
  EXPECT_NE(big.error().find("3600 s of gait at 1000 Hz is 3600001 samples, more than the 100000"),
            std::string::npos)
      << big.error();
  EXPECT_NE(big.error().find("lower --rate (at most 27.78 Hz"), std::string::npos) << big.error();
  in.gait.duration_s = 1e6;
  EXPECT_FALSE(snake3::app::plan_for_report(in, 1000));
  in.gait.duration_s = 12;
  const auto ok = snake3::app::plan_for_report(in, 1000);
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->plan.size(), 12001U);
}

}  // namespace
