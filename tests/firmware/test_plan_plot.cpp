// The plan picture: which joints it shows (the paper's Fig. 5 joints for Table 1, else the
// largest peak and its neighbours), that the limits appear when they are in reach, and that
// a real PNG is written (and a bad path is an error, not a crash).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "plan/plot_plan.hpp"
#include "plan/plot_telemetry.hpp"
#include "plot/chart.hpp"

namespace {

using snake3::app::PlanTable;

// A travelling wave over `joints` joints with the torque peak at joint `peak` (0-based).
PlanTable wave_table(int joints, int peak, std::size_t samples = 2000) {
  PlanTable t;
  t.resize(joints, samples);
  for (std::size_t k = 0; k < samples; ++k) {
    const double time = 0.01 * static_cast<double>(k);
    t.t_s[k] = time;
    t.com_x_m[k] = -0.01 * time;
    t.com_z_m[k] = 0.02;
    for (int j = 0; j < joints; ++j) {
      const auto u = static_cast<std::size_t>(j);
      const double ph = 2.0 * std::numbers::pi * (0.25 * time + static_cast<double>(j) / joints);
      t.phi_rad[u][k] = 0.6 * std::sin(ph);
      t.dphi_radps[u][k] = 0.6 * 0.5 * std::numbers::pi * std::cos(ph);
      const double w = 1.0 / (1.0 + std::abs(j - peak));
      t.tau_nm[u][k] = 1.2 * w * std::sin(2.0 * ph);
    }
  }
  return t;
}

snake3::config::Config cfg_with_links(int links) {
  snake3::config::Config c;
  c.robot.name = "wave";
  c.robot.links = links;
  c.gait.alpha_rad = 0.5;
  c.gait.kn = 2.0;
  return c;
}

TEST(PlotJoints, Table1ShowsThePapersFig5Joints) {
  const auto t = wave_table(15, 3);
  EXPECT_EQ(snake3::app::default_plot_joints(t, cfg_with_links(16)),
            (std::vector<int>{5, 7, 11}));  // paper joints 7, 9, 13
}

TEST(PlotJoints, OtherwiseTheLargestPeakAndItsNeighbours) {
  EXPECT_EQ(snake3::app::default_plot_joints(wave_table(8, 4), cfg_with_links(9)),
            (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(snake3::app::default_plot_joints(wave_table(8, 0), cfg_with_links(9)),
            (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(snake3::app::default_plot_joints(wave_table(8, 7), cfg_with_links(9)),
            (std::vector<int>{5, 6, 7}));
  EXPECT_EQ(snake3::app::default_plot_joints(wave_table(1, 0), cfg_with_links(2)),
            (std::vector<int>{0}));
}

TEST(PlotFigure, TorquesAnglesAndTheColourMapWithLimitsInReach) {
  const auto t = wave_table(8, 4);
  const auto f = snake3::app::plan_figure(t, cfg_with_links(9), {3, 4, 5});
  ASSERT_EQ(f.panels.size(), 3U);
  const auto& torque = std::get<snake3::plot::LinePanel>(f.panels[0]);
  ASSERT_EQ(torque.series.size(), 3U);
  EXPECT_EQ(torque.series[1].label, "joint 5 (paper 6)");
  ASSERT_EQ(torque.ref_lines.size(), 2U);  // peak 1.2 N·m: the 1.5 N·m limit is in reach
  EXPECT_DOUBLE_EQ(torque.ref_lines[0].y, 1.5);
  const auto& angle = std::get<snake3::plot::LinePanel>(f.panels[1]);
  EXPECT_NEAR(angle.series[0].y[0],
              0.6 * std::sin(2.0 * std::numbers::pi * 3.0 / 8.0) * 180.0 / std::numbers::pi,
              1e-12);  // degrees on the page
  const auto& all = std::get<snake3::plot::HeatPanel>(f.panels[2]);
  EXPECT_EQ(all.rows.size(), 8U);
  EXPECT_EQ(all.row_labels.front(), "1");
}

TEST(PlotFigure, ALimitFarAboveTheCurvesIsStatedNotDrawn) {
  auto t = wave_table(8, 4);
  for (auto& joint : t.tau_nm) {
    for (double& v : joint) v *= 0.01;  // 12 mN·m peaks against 1.5 N·m
  }
  const auto f = snake3::app::plan_figure(t, cfg_with_links(9), {3, 4, 5});
  const auto& torque = std::get<snake3::plot::LinePanel>(f.panels[0]);
  EXPECT_TRUE(torque.ref_lines.empty());
  EXPECT_NE(torque.title.find("off this scale"), std::string::npos);
}

TEST(PlotPng, AFigureIsWrittenAsARealPng) {
  const auto t = wave_table(15, 7);
  const auto cfg = cfg_with_links(16);
  const auto f = snake3::app::plan_figure(t, cfg, snake3::app::default_plot_joints(t, cfg));
  const auto path = (std::filesystem::temp_directory_path() / "snake3_test_plan_plot.png").string();
  ASSERT_TRUE(snake3::plot::write_png(f, path).has_value());
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // Three panels of curves, text and a colour map: far more than a blank page compresses to.
  EXPECT_GT(std::filesystem::file_size(path), 40'000U);
  std::filesystem::remove(path);
}

TEST(PlotPng, AnUnwritablePathIsAnError) {
  const auto t = wave_table(4, 1, 50);
  const auto f = snake3::app::plan_figure(t, cfg_with_links(5), {0, 1, 2});
  const auto r = snake3::plot::write_png(f, "/nonexistent-dir/x.png");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().find("/nonexistent-dir/x.png"), std::string::npos);
}

TEST(PlotTicks, TicksAreOneTwoFiveAndEncloseTheRange) {
  EXPECT_EQ(snake3::plot::nice_ticks(0.0, 20.0, 10),
            (std::vector<double>{0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20}));
  const auto t = snake3::plot::nice_ticks(-1.37, 1.52, 6);
  EXPECT_LE(t.front(), -1.37);
  EXPECT_GE(t.back(), 1.52);
  EXPECT_NEAR(t[1] - t[0], 0.5, 1e-12);
}

// A physics run's telemetry as a film strip: the body rebuilt from its angles, placed by its CoM.
// A telemetry CSV of `rows` rows: 8 joints, joint 2 raised to `lift_rad` from row `lift_from` on,
// the CoM moving 1 mm a row from `com0`.
std::string telemetry_csv(std::size_t rows, double lift_rad, std::size_t lift_from, double com0,
                          bool physics = true) {
  std::string s = "t";
  for (const char* k : {"goal", "pos", "speed", "load", "err"}) {
    for (int j = 1; j <= 8; ++j) s += std::string(",") + k + std::to_string(j);
  }
  s += ",tick_us,late_us";
  if (physics) s += ",com_x_m,com_z_m";
  s += "\n";
  for (std::size_t r = 0; r < rows; ++r) {
    const double phi2 = r >= lift_from ? lift_rad : 0.0;
    s += std::to_string(0.01 * static_cast<double>(r));
    for (int k = 0; k < 2; ++k) {  // goal, pos
      for (int j = 1; j <= 8; ++j) s += "," + std::to_string(j == 2 ? phi2 : 0.0);
    }
    for (int j = 1; j <= 8; ++j) s += ",0";                           // speed
    for (int j = 1; j <= 8; ++j) s += "," + std::to_string(0.1 * j);  // load
    for (int j = 1; j <= 8; ++j) s += ",0";                           // err
    s += ",2000,0";
    if (physics) s += "," + std::to_string(com0 + 0.001 * static_cast<double>(r)) + ",0.03";
    s += "\n";
  }
  return s;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

TEST(PlotTelemetry, TheBodyIsRebuiltFromItsAnglesAndPlacedByItsCoM) {
  const double l = 0.0744;
  const std::vector<double> links(9, l);
  // Straight, its CoM at the middle of its 9 links: the head tip at d = com_x + 4.5 l, flat.
  const auto path = write_temp("snake3_test_telemetry_a.csv",
                               telemetry_csv(20, 30.0 * std::numbers::pi / 180, 10, -4.5 * l));
  const auto t = snake3::app::read_telemetry_csv(path, 8);
  ASSERT_TRUE(t.has_value()) << t.error();
  ASSERT_EQ(t->rows(), 20U);
  EXPECT_DOUBLE_EQ(t->load_nm[7][3], 0.8);
  const auto b0 = snake3::app::body_at(*t, links, 0);
  ASSERT_EQ(b0.d_m.size(), 10U);
  for (std::size_t p = 0; p < 10; ++p) {
    EXPECT_NEAR(b0.d_m[p], -l * static_cast<double>(p), 1e-6) << p;
    EXPECT_NEAR(b0.z_m[p], 0.0, 1e-9) << p;
  }
  // Joint 2 at 30 deg: the two front links raised as the head lift's cantilever (the rest rests
  // level, its CoM still at com_x), the head tip 2 l sin 30 deg = 0.0744 m above the joint.
  const auto b = snake3::app::body_at(*t, links, 15);
  ASSERT_EQ(b.d_m.size(), 10U);
  for (std::size_t p = 3; p < 10; ++p) EXPECT_NEAR(b.z_m[p], b.z_m[9], 1e-9) << p;
  EXPECT_NEAR(b.z_m[0] - b.z_m[2], 2 * l * 0.5, 1e-6);
  EXPECT_NEAR(b.z_m[1] - b.z_m[2], l * 0.5, 1e-6);
  EXPECT_NEAR(b.d_m[2] - b.d_m[3], l, 1e-9);
  EXPECT_NEAR(b.d_m[0] - b.d_m[2], 2 * l * std::cos(std::numbers::pi / 6), 1e-6);
  double com = 0;
  for (std::size_t k = 0; k < 9; ++k) com += (b.d_m[k] + b.d_m[k + 1]) / 2 / 9;
  EXPECT_NEAR(com, t->com_x_m[15], 1e-9);

  snake3::config::Config cfg;
  cfg.robot.name = "test";
  cfg.robot.links = 9;
  cfg.robot.link_length_m = links;
  cfg.terrain.push_back({snake3::config::TerrainFeatureConfig::Kind::kGap, 0.02, 0.1});
  const auto f = snake3::app::telemetry_figure(*t, cfg, path);
  ASSERT_EQ(f.panels.size(), 2U);
  const auto& strip = std::get<snake3::plot::LinePanel>(f.panels[0]);
  ASSERT_EQ(strip.series.size(), 3U);  // floor, body, head tip
  EXPECT_FALSE(strip.series[1].x.empty());
  // The floor is broken over the gap: NaN heights between its rims.
  bool broken = false;
  for (std::size_t k = 0; k < strip.series[0].x.size(); ++k) {
    const double d = strip.series[0].x[k];
    if (d > 0.0205 && d < 0.119) broken = broken || std::isnan(strip.series[0].y[k]);
  }
  EXPECT_TRUE(broken);
  const auto png = (std::filesystem::temp_directory_path() / "snake3_test_telemetry.png").string();
  ASSERT_TRUE(snake3::plot::write_png(f, png).has_value());
  EXPECT_GT(std::filesystem::file_size(png), 20'000U);
  std::filesystem::remove(png);
  std::filesystem::remove(path);
}

TEST(PlotTelemetry, ABadCsvIsAnErrorNamingTheFileAndWhat) {
  const auto missing = snake3::app::read_telemetry_csv("/nonexistent/run.csv", 8);
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.error().find("/nonexistent/run.csv: cannot open"), std::string::npos);
  const auto simple = write_temp("snake3_test_telemetry_b.csv", telemetry_csv(3, 0, 0, 0, false));
  const auto s = snake3::app::read_telemetry_csv(simple, 8);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().find("not a physics run's telemetry"), std::string::npos) << s.error();
  const auto five = snake3::app::read_telemetry_csv(
      write_temp("snake3_test_telemetry_c.csv", telemetry_csv(3, 0, 0, 0)), 5);
  ASSERT_FALSE(five.has_value());
  EXPECT_NE(five.error().find("8 joints (pos1..pos8), the configuration's robot has 5"),
            std::string::npos)
      << five.error();
  std::string bad = telemetry_csv(3, 0, 0, 0);
  bad.replace(bad.rfind("0.03"), 4, "abc");
  const auto b = snake3::app::read_telemetry_csv(write_temp("snake3_test_telemetry_d.csv", bad), 8);
  ASSERT_FALSE(b.has_value());
  EXPECT_NE(b.error().find("snake3_test_telemetry_d.csv:4: com_z_m is 'abc', not a number"),
            std::string::npos)
      << b.error();
  // A servo not read that tick (an empty field) is NaN, and that frame has no body.
  std::string gap = telemetry_csv(3, 0, 0, 0);
  const auto line2 = gap.find('\n', gap.find('\n') + 1) + 1;  // the second row
  auto comma = line2;
  for (int c = 0; c < 10; ++c) comma = gap.find(',', comma) + 1;  // after pos1
  gap.erase(comma, gap.find(',', comma) - comma);                 // pos2 empty
  const auto g = snake3::app::read_telemetry_csv(write_temp("snake3_test_telemetry_e.csv", gap), 8);
  ASSERT_TRUE(g.has_value()) << g.error();
  EXPECT_TRUE(std::isnan(g->pos_rad[1][1]));
  EXPECT_TRUE(snake3::app::body_at(*g, std::vector<double>(9, 0.0744), 1).d_m.empty());
}

}  // namespace
