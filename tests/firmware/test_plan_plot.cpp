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

#include "plot/chart.hpp"
#include "src/plot_plan.hpp"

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

}  // namespace
