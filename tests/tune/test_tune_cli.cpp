// `snake3 tune` end to end, in-process through the command line parser: usage mistakes exit 2
// naming the flag or key, the same seed gives the same CSV (another seed another one), a box
// where nothing is feasible exits 4 naming the limit, a candidate the planner refuses is never
// run on physics, the configuration's own gait is a candidate (the result is never worse), an
// --out that cannot be written is found before the search, SIGINT writes what was found, --robust
// rejects a gait that passes on the nominal body but overloads a heavier one, and TUNED.yaml
// loads back and its `snake3 run` reproduces the tuned speed. Budgets are a handful of physics
// runs of a short run (tune.duration 6 s, gait.ramp 1 s): counts, never seconds.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "snake3/config/config.hpp"
#if SNAKE3_WITH_TUNE
#include "tune/tune.hpp"  // tools/tune: only where the host tool is built
#endif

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

[[maybe_unused]] std::string fmt_runs(int runs) {
  return "physics runs    " + std::to_string(runs) + ":";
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

// A CSV as rows of named cells (the note is quoted and may hold commas).
struct Csv {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
  [[nodiscard]] std::string at(std::size_t row, const std::string& col) const {
    const auto it = std::find(head.begin(), head.end(), col);
    if (it == head.end()) return "<no column " + col + ">";
    const auto i = static_cast<std::size_t>(it - head.begin());
    return i < rows[row].size() ? rows[row][i] : "<short row>";
  }
};
[[maybe_unused]] Csv parse_csv(const std::string& text) {
  Csv c;
  std::istringstream in(text);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells(1);
    bool quoted = false;
    for (char ch : line) {
      if (ch == '"') {
        quoted = !quoted;
      } else if (ch == ',' && !quoted) {
        cells.emplace_back();
      } else {
        cells.back() += ch;
      }
    }
    if (first) {
      c.head = cells;
      first = false;
    } else {
      c.rows.push_back(cells);
    }
  }
  return c;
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
  // The header and at most 8 candidates (8 physics runs, the configuration's gait first).
  const auto rows = std::count(a.begin(), a.end(), '\n') - 1;
  EXPECT_GE(rows, 4);
  EXPECT_LE(rows, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);  // the seed is used: another seed, other candidates
  EXPECT_NE(a.find("\n0,0,own,"), std::string::npos) << a;
  // The design's batch was spread over both jobs: slots 0 and 1.
  EXPECT_NE(a.find(",1,design,"), std::string::npos) << a;
}

TEST(TuneCli, NoFeasibleGaitExitsFourNamingTheLimit) {
  // 0.02 N·m cannot lift a link of this body: the planner refuses every point of the box.
  const CliRun r = snake3(tune_args({"--set", "limits.max_torque_nm=0.02", "--evals", "6", "--jobs",
                                     "1", "--csv", temp("none.csv")}));
  EXPECT_EQ(r.code, snake3::app::kExitRefused) << r.err;
  EXPECT_NE(r.err.find("no feasible gait in the bounds"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("limits.max_torque_nm"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("binds everywhere"), std::string::npos) << r.err;
}

TEST(TuneCli, RefusedCandidatesAreNeverRunOnPhysics) {
  // A 60 deg joint range refuses the configuration's own gait (44 deg joints) in the planner.
  const std::string path = temp("refused.csv");
  const CliRun r = snake3(tune_args(
      {"--set", "limits.joint_range_deg=60", "--evals", "6", "--jobs", "1", "--csv", path}));
  ASSERT_TRUE(r.code == snake3::app::kExitOk || r.code == snake3::app::kExitRefused) << r.err;
  const Csv c = parse_csv(slurp(path));
  ASSERT_GE(c.rows.size(), 2U);
  EXPECT_EQ(c.at(0, "phase"), "own");
  EXPECT_EQ(c.at(0, "planner_ok"), "0");
  int refused = 0;
  int runs = 0;
  int bodies = 0;
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    SCOPED_TRACE(i);
    const int total = std::stoi(c.at(i, "physics_runs"));
    bodies += std::stoi(c.at(i, "bodies"));
    if (c.at(i, "planner_ok") == "0") {
      ++refused;
      EXPECT_EQ(c.at(i, "ran"), "0");
      EXPECT_EQ(c.at(i, "bodies"), "0");
      EXPECT_EQ(c.at(i, "load1_nm"), "");
      EXPECT_EQ(total, runs);  // no run was made for it
    } else {
      EXPECT_EQ(c.at(i, "ran"), "1");
      EXPECT_GT(total, runs);
    }
    runs = total;
  }
  EXPECT_GE(refused, 1);
  EXPECT_EQ(runs, bodies);
  EXPECT_LE(runs, 6);
  EXPECT_NE(r.out.find(fmt_runs(runs)), std::string::npos) << r.out;
  // The planner's checks are counted apart: at least one for every distinct candidate.
  std::set<std::string> distinct;
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    distinct.insert(c.at(i, "alpha_rad") + c.at(i, "kn") + c.at(i, "wave_speed_mps"));
  }
  EXPECT_GE(std::stoll(c.at(c.rows.size() - 1, "planner_checks")),
            static_cast<long long>(distinct.size()))
      << r.out;
  EXPECT_NE(r.out.find("planner checks  "), std::string::npos) << r.out;
}

TEST(TuneCli, TheConfigurationsGaitIsACandidateAndTheResultIsNeverWorse) {
  // One physics run: the configuration's own gait, feasible, is the result.
  const CliRun one = snake3(tune_args({"--evals", "1", "--jobs", "1"}));
  ASSERT_EQ(one.code, snake3::app::kExitOk) << one.err << one.out;
  EXPECT_EQ(one.err.find("binds everywhere"), std::string::npos) << one.err;
  EXPECT_NE(one.out.find("1.00x the configuration's gait"), std::string::npos) << one.out;
  // A few: never slower than it.
  const CliRun few = snake3(tune_args({"--evals", "4", "--jobs", "2"}));
  ASSERT_EQ(few.code, snake3::app::kExitOk) << few.err << few.out;
  const auto p = few.out.find("x the configuration's gait");
  ASSERT_NE(p, std::string::npos) << few.out;
  const auto q = few.out.rfind(' ', p);
  EXPECT_GE(std::stod(few.out.substr(q + 1, p - q - 1)), 1.0) << few.out;
}

TEST(TuneCli, TheLineSearchFollowsTheLoadLimitToWithinFivePercentOnSeedTwo) {
  // Seed 2's design leaves the trust region on a neighbouring ridge of the load limit (K_n 1.83,
  // alpha 0.44, on the joint-speed limit): the model alone ended at 150.6 mm/s there after 60
  // physics runs. The line search along the load limit (a step in K_n, then alpha up to the
  // limit) finds the FUM's optimum region within this budget: within 5 % of the best known
  // 162.4 mm/s (154.3), confirmed by a whole run, the configuration's defaults otherwise.
  const std::string out = temp("seed2.yaml");
  const std::vector<std::string> args{
      "tune",    "--config", fum(),    "--set", "limits.torque_margin=0.2",
      "--evals", "28",       "--jobs", "2",     "--seed",
      "2",       "--out",    out};
  const CliRun r = snake3(args);
  ASSERT_EQ(r.code, snake3::app::kExitOk) << r.err << r.out;
  const auto c = r.out.find("chosen ");
  ASSERT_NE(c, std::string::npos) << r.out;
  const auto e = r.out.find(" mm/s steady", c);
  ASSERT_NE(e, std::string::npos) << r.out;
  const auto b = r.out.rfind(' ', e - 1);
  EXPECT_GE(std::stod(r.out.substr(b + 1, e - b - 1)), 154.3) << r.out;
  EXPECT_NE(r.out.find("a 20 s run", c), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("physics runs    "), std::string::npos) << r.out;
}

TEST(TuneCli, AnOutThatCannotBeWrittenIsFoundBeforeTheSearch) {
  std::vector<std::string> args = tune_args({"--evals", "50"});
  args[8] = (fs::temp_directory_path() / "snake3_no_such_dir" / "tuned.yaml").string();
  const CliRun r = snake3(args);
  EXPECT_EQ(r.code, snake3::app::kExitUsage);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cannot be written"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("physics runs"), std::string::npos) << r.out;  // no search was made
}

// SIGINT or SIGTERM mid-search: the runs in flight finish, the CSV and the best gait so far are
// written (marked "(interrupted)") and the exit is 0 (4 when nothing feasible was found yet).
void stop_mid_search(int sig, const std::string& name) {
  SCOPED_TRACE(name);
  const std::string out = temp(name + ".yaml");
  const std::string csv = temp(name + ".csv");
  fs::remove(out);
  fs::remove(csv);
  std::vector<std::string> args{SNAKE3_BIN};
  for (const auto& a : tune_args({"--evals", "400", "--jobs", "1", "--csv", csv}))
    args.push_back(a);
  args[9] = out;  // --out (after the binary's name)
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  int err_pipe[2];
  ASSERT_EQ(::pipe(err_pipe), 0);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, err_pipe[1], 2);
  posix_spawn_file_actions_addclose(&fa, err_pipe[0]);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(::posix_spawn(&pid, SNAKE3_BIN, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  ::close(err_pipe[1]);
  // The first line says what is searched: the handlers are installed by then.
  std::string err;
  char buf[512];
  while (err.find('\n') == std::string::npos) {
    const ssize_t n = ::read(err_pipe[0], buf, sizeof buf);
    if (n <= 0) break;
    err.append(buf, static_cast<std::size_t>(n));
  }
  ASSERT_NE(err.find("snake3 tune: gait.alpha"), std::string::npos) << err;
  ::usleep(1'500'000);  // some runs
  ASSERT_EQ(::kill(pid, sig), 0);
  for (ssize_t n = 0; (n = ::read(err_pipe[0], buf, sizeof buf)) > 0;) {
    err.append(buf, static_cast<std::size_t>(n));
  }
  ::close(err_pipe[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status) << "\n" << err;
  EXPECT_NE(err.find("stop requested"), std::string::npos) << err;
  EXPECT_NE(err.find("interrupted after"), std::string::npos) << err;
  const Csv c = parse_csv(slurp(csv));
  ASSERT_GE(c.rows.size(), 1U) << err;
  EXPECT_LT(std::stoi(c.at(c.rows.size() - 1, "physics_runs")), 400) << err;
  if (WEXITSTATUS(status) == snake3::app::kExitOk) {
    auto loaded = snake3::config::load_config(out);
    EXPECT_TRUE(loaded) << err;
    EXPECT_NE(slurp(out).find("(interrupted)"), std::string::npos);
  } else {
    EXPECT_EQ(WEXITSTATUS(status), snake3::app::kExitRefused) << err;
  }
}

TEST(TuneCli, SigintFinishesTheRunsInFlightWritesWhatWasFoundAndExitsZero) {
  stop_mid_search(SIGINT, "sigint");
}

TEST(TuneCli, SigtermFinishesTheRunsInFlightWritesWhatWasFoundAndExitsZero) {
  stop_mid_search(SIGTERM, "sigterm");
}

TEST(TuneRobust, RejectsAGaitThatPassesOnTheNominalBodyButOverloadsAHeavierOne) {
  auto cfg = snake3::config::load_config(
      fum(), std::vector<std::string>{"tune.duration=6", "gait.ramp=1"});
  ASSERT_TRUE(cfg) << cfg.error().describe();
  // A fast gait whose measured load (about 1.2 N·m) is well above its planned torque (0.97).
  const snake3::app::TuneVector x{0.583, 1.86, 0.49};
  using snake3::app::TuneObjective;
  // The gait's loads on the model, then a torque margin that leaves it 5 % of headroom there.
  const auto probe = snake3::app::tune_evaluate(*cfg, x, TuneObjective::kSpeed);
  ASSERT_TRUE(probe.ran) << probe.note;
  double peak = 0;
  for (double v : probe.peak_load_nm) peak = std::max(peak, v);
  cfg->limits.torque_margin = 1.0 - peak / (0.95 * cfg->limits.max_torque_nm);
  ASSERT_GT(cfg->limits.torque_margin, 0.0);

  const auto nominal = snake3::app::tune_evaluate(*cfg, x, TuneObjective::kSpeed);
  ASSERT_TRUE(nominal.planner_ok) << nominal.note;
  EXPECT_TRUE(nominal.feasible) << nominal.note << " margin " << nominal.load_margin_nm;
  const auto bodies = snake3::app::tune_bodies(*cfg, true);
  ASSERT_GE(bodies.size(), 3U);
  EXPECT_GT(bodies.front().mass_scale, 1.0);  // the heavier first
  const auto robust = snake3::app::tune_evaluate(*cfg, x, TuneObjective::kSpeed, 0, bodies);
  EXPECT_FALSE(robust.feasible);
  EXPECT_EQ(robust.binding, snake3::app::TuneLimit::kMeasuredLoad) << robust.note;
  ASSERT_FALSE(robust.bodies.empty());
  EXPECT_EQ(robust.worst_body, 0);
  EXPECT_FALSE(robust.bodies.front().feasible);
  EXPECT_LT(robust.bodies.front().usable_nm, nominal.bodies.front().usable_nm);  // weaker servos
  EXPECT_LT(robust.load_margin_nm, 0.0);
  EXPECT_EQ(robust.bodies.size(), 1U);  // a failed body ends the candidate: no more runs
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
