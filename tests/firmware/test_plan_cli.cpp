// `snake3 plan` end to end, called as the command function the executable dispatches to: both
// shipped configurations plan and plot (exit 0), a broken limit is refused with the planner's
// message on stderr (exit 4), and usage or configuration mistakes exit 2 naming the problem.
// The CSV is checked against itself: its dphi columns are the time derivative of its phi
// columns, so a swapped or misnamed column cannot pass.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "cli/cli.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"

namespace {

namespace fs = std::filesystem;

// From the build's definition, not __FILE__ (which ccache's base_dir makes relative).
fs::path configs_dir() {
  return fs::path(SNAKE3_SOURCE_DIR) / "configs";
}

struct Run {
  int code = -1;
  std::string out, err;
};

// `snake3 plan ARGS...` through the command line parser, with the one subcommand linked here.
Run plan(std::vector<std::string> args) {
  args.insert(args.begin(), "plan");
  constexpr std::array<snake3::app::AddCommand, 1> kPlanOnly{snake3::app::add_plan};
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  Run r;
  r.code = snake3::app::run_cli(args, kPlanOnly, "test");
  r.out = ::testing::internal::GetCapturedStdout();
  r.err = ::testing::internal::GetCapturedStderr();
  return r;
}

std::string cfg(const char* name) {
  return (configs_dir() / name).string();
}

fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / ("snake3_test_plan_cli_" + name);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

TEST(PlanCli, Table1PlansWithinItsStudyLimitAndDrawsFig5) {
  const auto png = temp("t1.png");
  const auto r =
      plan({"--config", cfg("paper-table1.yaml"), "--rate", "250", "--plot", png.string()});
  EXPECT_EQ(r.code, snake3::app::kExitOk) << r.out << r.err;
  EXPECT_NE(r.out.find("16 links, 15 joints"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("limits: all respected"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("CoM travel: dx = "), std::string::npos);
  for (int j = 1; j <= 15; ++j) {  // one summary line per joint: "  j  j+1 |"
    char head[32];
    std::snprintf(head, sizeof head, "%5d %5d |", j, j + 1);
    EXPECT_NE(r.out.find(head), std::string::npos) << head;
  }
  std::ifstream in(png, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_GT(fs::file_size(png), 50'000U);
  fs::remove(png);
}

TEST(PlanCli, Table1AgainstTheAx12TorqueIsRefusedWithTheReason) {
  const auto r = plan(
      {"--config", cfg("paper-table1.yaml"), "--rate", "250", "--set", "limits.max_torque_nm=1.5"});
  EXPECT_EQ(r.code, snake3::app::kExitRefused) << r.out << r.err;
  // "joint 7 needs 2.96 N·m at t = 18.76 s > 1.50 N·m; ..." : joint, value, time, limit.
  EXPECT_NE(r.err.find("refused: joint "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" N·m at t = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("> 1.50 N·m"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("REFUSED: joint "), std::string::npos);  // the summary says it too
}

TEST(PlanCli, TheRobotsOwnGaitPassesWithMargin) {
  const auto r = plan({"--config", cfg("fum-snake3.yaml"), "--rate", "250"});
  EXPECT_EQ(r.code, snake3::app::kExitOk) << r.out << r.err;
  EXPECT_NE(r.out.find("9 links, 8 joints"), std::string::npos);
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(PlanCli, TheCsvHasTheIssuesColumnsOneRowPerSampleAndConsistentDerivatives) {
  const auto csv = temp("fum.csv");
  const auto r = plan({"--config", cfg("fum-snake3.yaml"), "--csv", csv.string()});
  ASSERT_EQ(r.code, snake3::app::kExitOk) << r.err;
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  std::string expect = "t,s,theta1,x_b,z_b";
  for (const char* n : {"phi", "dphi", "ddphi", "tau"}) {
    for (int i = 1; i <= 8; ++i) expect += std::string(",") + n + std::to_string(i);
  }
  expect += ",com_x,com_z";
  ASSERT_EQ(line, expect);
  std::vector<std::vector<double>> rows;
  std::size_t long_cells = 0, cells_total = 0;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    ASSERT_EQ(cells.size(), 39U) << line;
    std::vector<double> v;
    for (const auto& c : cells) {
      v.push_back(std::stod(c));
      // Significant digits of a cell (digits after dropping sign, exponent and leading zeros).
      std::string m = c.substr(0, c.find_first_of("eE"));
      std::string digits;
      for (char ch : m) {
        if (ch >= '0' && ch <= '9') digits += ch;
      }
      digits.erase(0, digits.find_first_not_of('0'));
      if (digits.size() >= 9) ++long_cells;
      ++cells_total;
    }
    rows.push_back(std::move(v));
  }
  // The summary's sample count is the CSV's row count.
  EXPECT_NE(r.out.find("csv: " + csv.string() + " (" + std::to_string(rows.size()) + " rows)"),
            std::string::npos)
      << r.out;
  ASSERT_GT(rows.size(), 1000U);
  // Generic values print with >= 9 significant digits (only round ones like t = 0.5 are short).
  EXPECT_GT(static_cast<double>(long_cells), 0.8 * static_cast<double>(cells_total));
  // t is uniform at the default 1 kHz.
  EXPECT_NEAR(rows[1][0] - rows[0][0], 1e-3, 1e-12);
  // dphi_i = d/dt phi_i and ddphi_i = d/dt dphi_i by central differences (O(h^2) ~ 1e-6 here).
  double worst_d = 0, worst_dd = 0;
  for (std::size_t k = 1; k + 1 < rows.size(); ++k) {
    const double h2 = rows[k + 1][0] - rows[k - 1][0];
    for (std::size_t j = 0; j < 8; ++j) {
      const double fd = (rows[k + 1][5 + j] - rows[k - 1][5 + j]) / h2;
      worst_d = std::max(worst_d, std::abs(fd - rows[k][13 + j]));
      const double fdd = (rows[k + 1][13 + j] - rows[k - 1][13 + j]) / h2;
      worst_dd = std::max(worst_dd, std::abs(fdd - rows[k][21 + j]));
    }
  }
  EXPECT_LT(worst_d, 1e-4);  // rad/s, against peaks near 0.8 rad/s
  // rad/s^2: the quintic amplitude ramp keeps phi-ddot continuous but its jerk jumps (by about
  // 60 alpha / ramp^3 ~ 6 rad/s^3) where a ramp starts and ends, which costs a central difference
  // there about jump x h / 4 = 1.5e-3.
  EXPECT_LT(worst_dd, 3e-3);
  fs::remove(csv);
}

TEST(PlanCli, ConfigurationErrorsExit2NamingTheKeyAndWhere) {
  auto r = plan({"--config", cfg("fum-snake3.yaml"), "--set", "gait.alpha=abc"});
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("--set gait.alpha=abc: gait.alpha: expected a number"), std::string::npos)
      << r.err;

  r = plan({"--config", cfg("fum-snake3.yaml"), "--set", "limits.max_torqe_nm=2"});
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("did you mean 'limits.max_torque_nm'"), std::string::npos) << r.err;

  const auto bad = temp("bad.yaml");
  {
    std::ofstream f(bad);
    f << "robot:\n  links: 9\n  link_length: 0.07\n  link_mass: 0.15\ngait:\n  alpha: 0.5\n"
         "  kn: 2\nloop:\n  rate_hz: 0\n";
  }
  r = plan({"--config", bad.string()});
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find(bad.string() + ":9: loop.rate_hz: must be in (0, 1000] Hz"),
            std::string::npos)
      << r.err;
  fs::remove(bad);

  r = plan({"--config", "/nonexistent/robot.yaml"});
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("/nonexistent/robot.yaml"), std::string::npos);
}

TEST(PlanCli, UsageErrorsExit2) {
  EXPECT_EQ(plan({}).code, snake3::app::kExitUsage);  // --config is required
  EXPECT_EQ(plan({"--config", cfg("fum-snake3.yaml"), "--bogus"}).code, snake3::app::kExitUsage);
  for (const char* rate : {"0", "-10", "abc", "1e9"}) {
    const auto r = plan({"--config", cfg("fum-snake3.yaml"), "--rate", rate});
    EXPECT_EQ(r.code, snake3::app::kExitUsage) << rate;
    EXPECT_NE(r.err.find("--rate"), std::string::npos) << r.err;
  }
  const auto r =
      plan({"--config", cfg("fum-snake3.yaml"), "--plot-joints", "9", "--plot", "x.png"});
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("joints 1..8"), std::string::npos) << r.err;
  EXPECT_EQ(
      plan({"--config", cfg("fum-snake3.yaml"), "--rate", "100", "--csv", "/nonexistent-dir/x.csv"})
          .code,
      snake3::app::kExitUsage);
}

TEST(PlanCli, HelpExits0AndListsTheFlags) {
  const auto r = plan({"--help"});
  EXPECT_EQ(r.code, snake3::app::kExitOk);
  for (const char* flag : {"--config", "--set", "--rate", "--csv", "--plot"}) {
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  }
}

}  // namespace

namespace {

// `maneuvers:` in the plan: one line per lift and lowering after the gait's report, with the
// holding joint's torque against the usable one, the clearance and the CoM margin, and PASS; a
// lift beyond the limits REFUSED naming the limit and the most links, and exit 4 as `snake3 run`.
TEST(PlanCli, TheManeuversArePrintedOneLineEachAndAPassingLiftExits0) {
  const auto r =
      plan({"--config", cfg("fum-snake3.yaml"), "--set", "limits.torque_margin=0.2", "--set",
            "maneuvers=[{lift_head: {at: 1.0, links: 2}}, {lower_head: {at: 12.5}}]"});
  ASSERT_EQ(r.code, snake3::app::kExitOk) << r.err;
  const auto at = r.out.find("maneuvers: 2 entries, usable torque 1.200 N·m\n");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_LT(r.out.find("limits: all respected"), at) << "after the gait's report";
  // The hand statics of docs/terrain.md: two links at 30 deg hold 0.197 N·m at joint 2, the head
  // tip 0.074 m up.
  EXPECT_NE(r.out.find("  maneuvers[0] lift_head at 1.00 s: 2 links at 30 deg over 1.5 s, joint 2 "
                       "holds 0.197 of 1.200 N·m usable"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("head tip 0.074 m clear, the lifted links at least 0.037 m, CoM margin "),
            std::string::npos)
      << r.out;
  EXPECT_NE(
      r.out.find("  maneuvers[1] lower_head at 12.50 s over 1.5 s, back into the wave by 14.00 s: "
                 "PASS\n"),
      std::string::npos)
      << r.out;
  const auto line0 = r.out.substr(at, r.out.find("maneuvers[1]") - at);
  EXPECT_NE(line0.find(": PASS\n"), std::string::npos) << line0;
  EXPECT_EQ(r.err, "");
}

TEST(PlanCli, ALiftBeyondTheLimitsIsRefusedWithExit4NamingTheLimitAndTheMostLinks) {
  const auto r = plan({"--config", cfg("fum-snake3.yaml"), "--set", "limits.torque_margin=0.2",
                       "--set", "maneuvers=[{lift_head: {at: 1.0, links: 5}}]"});
  EXPECT_EQ(r.code, snake3::app::kExitRefused) << r.out << r.err;
  EXPECT_NE(r.out.find("  maneuvers[0] lift_head at 1.00 s: 5 links at 30 deg over 1.5 s: "
                       "REFUSED: lift_head 5 links at 30 deg: clearance: "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("the most links this body lifts at 30 deg within the limits is 4\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("snake3 plan: refused: maneuvers[0].lift_head 5 links at 30 deg: "
                       "clearance"),
            std::string::npos)
      << r.err;
  // The gait itself passes: the refusal is the lift's alone.
  EXPECT_NE(r.out.find("limits: all respected"), std::string::npos);
  // A weaker servo: four links refused on the torque at joint 4, the most being 3.
  const auto weak =
      plan({"--config", cfg("fum-snake3.yaml"), "--set", "limits.max_torque_nm=0.7", "--set",
            "limits.torque_margin=0", "--set", "maneuvers=[{lift_head: {at: 1.0, links: 4}}]"});
  EXPECT_EQ(weak.code, snake3::app::kExitRefused) << weak.out << weak.err;
  EXPECT_NE(weak.out.find("REFUSED: lift_head 4 links at 30 deg: joint torque at joint 4"),
            std::string::npos)
      << weak.out;
  EXPECT_NE(weak.out.find("the most links this body lifts at 30 deg within the limits is 3"),
            std::string::npos)
      << weak.out;
}

}  // namespace

namespace {

// `--telemetry-plot RUN.csv --plot FILE.png`: a physics run's telemetry drawn as a film strip;
// a CSV without the physics columns, a missing one, or no --plot exit 2 naming what.
TEST(PlanCli, APhysicsRunsTelemetryIsDrawnAsAFilmStrip) {
  const auto csv = temp("run.csv");
  {
    std::ofstream f(csv);
    f << "t";
    for (const char* k : {"goal", "pos", "speed", "load", "err"}) {
      for (int j = 1; j <= 8; ++j) f << ',' << k << j;
    }
    f << ",tick_us,late_us,com_x_m,com_z_m\n";
    for (int r = 0; r < 200; ++r) {
      f << 0.01 * r;
      for (int k = 0; k < 2; ++k) {
        for (int j = 1; j <= 8; ++j) f << ',' << 0.3 * std::sin(0.05 * r + j);
      }
      for (int k = 0; k < 24; ++k) f << ",0";
      f << ",2000,0," << -0.33 + 0.001 * r << ",0.03\n";
    }
  }
  const auto png = temp("run.png");
  fs::remove(png);
  const auto r =
      plan({"--config", cfg("fum-snake3.yaml"), "--set", "terrain=[{gap: {at: 0.05, width: 0.15}}]",
            "--telemetry-plot", csv.string(), "--plot", png.string()});
  EXPECT_EQ(r.code, snake3::app::kExitOk) << r.err;
  EXPECT_NE(r.out.find("as a film strip, 200 rows"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 20'000U);

  const auto no_plot = plan({"--config", cfg("fum-snake3.yaml"), "--telemetry-plot", csv.string()});
  EXPECT_EQ(no_plot.code, snake3::app::kExitUsage);
  EXPECT_NE(no_plot.err.find("needs --plot FILE.png"), std::string::npos) << no_plot.err;
  const auto missing = plan({"--config", cfg("fum-snake3.yaml"), "--telemetry-plot",
                             "/nonexistent/run.csv", "--plot", png.string()});
  EXPECT_EQ(missing.code, snake3::app::kExitUsage);
  EXPECT_NE(missing.err.find("/nonexistent/run.csv: cannot open"), std::string::npos)
      << missing.err;
  fs::remove(csv);
  fs::remove(png);
}

}  // namespace
