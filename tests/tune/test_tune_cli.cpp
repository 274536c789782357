// `snake3 tune` end to end, in-process through the command line parser: usage mistakes exit 2
// naming the flag or key, the same seed and jobs give the same CSV (another seed another one),
// a box where nothing is feasible exits 4 naming the limit, and TUNED.yaml loads back with the
// configuration loader and its `snake3 run` reproduces the tuned speed. Budgets are a handful
// of evaluations of a short run (tune.duration 6 s, gait.ramp 1 s): counts, never seconds.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "src/cli.hpp"
#include "src/command.hpp"
#include "src/exit_codes.hpp"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out, err;
};

// `snake3 ARGS...` with run and tune linked in.
CliRun snake3(const std::vector<std::string>& args) {
  constexpr std::array<snake3::app::AddCommand, 2> kCommands{snake3::app::add_run,
                                                             snake3::app::add_tune};
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  CliRun r;
  r.code = snake3::app::run_cli(args, kCommands, "test");
  r.out = ::testing::internal::GetCapturedStdout();
  r.err = ::testing::internal::GetCapturedStderr();
  return r;
}

std::string fum() {
  return (fs::path(SNAKE3_SOURCE_DIR) / "configs" / "fum-snake3.yaml").string();
}

std::string temp(const std::string& name) {
  return (fs::temp_directory_path() / ("snake3_test_tune_cli_" + name)).string();
}

[[maybe_unused]] std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A short candidate run: 6 s of gait, 1 s ramps, so the steady window is gait time 2..5 s.
std::vector<std::string> tune_args(std::vector<std::string> extra) {
  std::vector<std::string> a{"tune",  "--config",    fum(),   "--set",         "tune.duration=6",
                             "--set", "gait.ramp=1", "--out", temp("out.yaml")};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

#if defined(SNAKE3_HAVE_PHYSICS) && defined(SNAKE3_HAVE_NLOPT)

TEST(TuneCli, BadObjectiveNamesTheFlag) {
  const CliRun r = snake3(tune_args({"--objective", "fastest"}));
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("--objective"), std::string::npos) << r.err;
}

TEST(TuneCli, EvalsAndBudgetTogetherAreRefused) {
  const CliRun r = snake3(tune_args({"--evals", "5", "--budget-s", "10"}));
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("--evals"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--budget-s"), std::string::npos) << r.err;
}

TEST(TuneCli, MissingOutIsAUsageError) {
  const CliRun r = snake3({"tune", "--config", fum(), "--evals", "2"});
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
}

TEST(TuneCli, BadBoundsKeyNamesTheKey) {
  const CliRun r = snake3(tune_args({"--set", "tune.bounds.alpah=[0.2, 0.5]", "--evals", "2"}));
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("tune.bounds.alpah: unknown key (did you mean 'tune.bounds.alpha'?)"),
            std::string::npos)
      << r.err;
}

TEST(TuneCli, BoundsOutsideTheLimitsNameKeyAndLimit) {
  struct Case {
    const char* set;
    const char* key;
    const char* limit;
  };
  for (const Case& c :
       {Case{"tune.bounds.alpha=[0.1, 1.5]", "tune.bounds.alpha", "limits.joint_range_deg"},
        Case{"tune.bounds.kn=[1, 6]", "tune.bounds.kn", "robot.links"},
        Case{"tune.bounds.wave_speed=[0.01, 40]", "tune.bounds.wave_speed",
             "limits.max_joint_speed_dps"},
        Case{"tune.bounds.wave_speed=[-0.1, 0.5]", "tune.bounds.wave_speed",
             "limits.max_joint_speed_dps"}}) {
    SCOPED_TRACE(c.set);
    const CliRun r = snake3(tune_args({"--set", c.set, "--evals", "2"}));
    EXPECT_EQ(r.code, snake3::app::kExitUsage);
    EXPECT_NE(r.err.find(c.key), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.limit), std::string::npos) << r.err;
  }
}

TEST(TuneCli, SettingAllThreeKeysLeavesNothingToTune) {
  const CliRun r = snake3(tune_args({"--set", "gait.alpha=0.5", "--set", "gait.kn=2", "--set",
                                     "gait.wave_speed=0.2", "--evals", "2"}));
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("gait.alpha, gait.kn and gait.wave_speed"), std::string::npos) << r.err;
}

TEST(TuneCli, NoSteadyWindowNamesTuneDuration) {
  const CliRun r = snake3(tune_args({"--set", "tune.duration=2.5", "--evals", "2"}));
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("tune.duration"), std::string::npos) << r.err;
}

TEST(TuneCli, SameSeedAndJobsGiveTheSameCsv) {
  const auto csv = [](const std::string& name, const char* seed) {
    const std::string path = temp(name);
    const CliRun r =
        snake3(tune_args({"--evals", "8", "--jobs", "2", "--seed", seed, "--csv", path}));
    EXPECT_TRUE(r.code == snake3::app::kExitOk || r.code == snake3::app::kExitRefused) << r.err;
    return slurp(path);
  };
  const std::string a = csv("a.csv", "7");
  const std::string b = csv("b.csv", "7");
  const std::string c = csv("c.csv", "8");
  // The header and at most 8 evaluations (a point NLopt asks for again is not run again).
  const auto rows = std::count(a.begin(), a.end(), '\n') - 1;
  EXPECT_GE(rows, 4);
  EXPECT_LE(rows, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);  // the seed is used: another seed, other candidates
  // Both islands searched: rows of island 0 and of island 1.
  EXPECT_NE(a.find("\n0,0,"), std::string::npos);
  EXPECT_NE(a.find(",1,global,"), std::string::npos) << a;
}

TEST(TuneCli, NoFeasibleGaitExitsFourNamingTheLimit) {
  // 0.2 N·m cannot lift a link of this body: the planner refuses every candidate for torque.
  const CliRun r = snake3(tune_args({"--set", "limits.max_torque_nm=0.2", "--evals", "6", "--jobs",
                                     "1", "--csv", temp("none.csv")}));
  EXPECT_EQ(r.code, snake3::app::kExitRefused) << r.err;
  EXPECT_NE(r.err.find("no feasible gait in the bounds"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("limits.max_torque_nm"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("binds everywhere"), std::string::npos) << r.err;
}

// The speed after "label" in the text ("steady speed 12.3 mm/s"), NaN when absent.
double number_after(const std::string& text, const std::string& label) {
  const auto p = text.find(label);
  if (p == std::string::npos) return std::nan("");
  return std::stod(text.substr(p + label.size()));
}

TEST(TuneCli, TunedYamlLoadsBackAndItsRunReproducesTheSpeed) {
  const std::string out = temp("tuned.yaml");
  const std::string csv = temp("tuned.csv");
  std::vector<std::string> args = tune_args({"--evals", "8", "--jobs", "1", "--csv", csv});
  args[8] = out;  // --out
  const CliRun t = snake3(args);
  ASSERT_EQ(t.code, snake3::app::kExitOk) << t.err << t.out;
  // "chosen  alpha ..., wave speed ... (period x s): v mm/s steady"
  const double tuned_mm_s =
      number_after(t.out.substr(std::min(t.out.size(), t.out.find("chosen"))), "): ");
  ASSERT_TRUE(std::isfinite(tuned_mm_s)) << t.out;

  auto loaded = snake3::config::load_config(out);
  ASSERT_TRUE(loaded) << loaded.error().describe();
  EXPECT_EQ(loaded->tune.duration_s, 6.0);
  EXPECT_EQ(loaded->gait.ramp_s, 1.0);
  EXPECT_NE(loaded->gait.wave_speed_mps, 0.05);  // the tuned gait, not the shipped one
  const std::string text = slurp(out);
  EXPECT_NE(text.find("# Reproduce: snake3 run --config"), std::string::npos) << text;
  EXPECT_NE(text.find("tuned (was 0.6)"), std::string::npos) << text;

  const CliRun run =
      snake3({"run", "--config", out, "--sim", "--set", "sim.backend=physics", "--duration", "6"});
  ASSERT_EQ(run.code, snake3::app::kExitOk) << run.err;
  const double run_mm_s = number_after(run.out, "steady speed ");
  ASSERT_TRUE(std::isfinite(run_mm_s)) << run.out;
  EXPECT_GT(run_mm_s, 0.0);
  EXPECT_NEAR(run_mm_s, tuned_mm_s, 0.02 * std::fabs(tuned_mm_s)) << run.out << t.out;
}

#else

TEST(TuneCli, SaysItNeedsThePhysicsBackend) {
  const CliRun r = snake3(tune_args({"--evals", "2"}));
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("needs the physics backend"), std::string::npos) << r.err;
}

#endif

}  // namespace
