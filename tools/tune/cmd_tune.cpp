// snake3 tune: the search for the fastest (or cheapest) feasible gait on the physics body
// (docs/tuner.md). The command line, the progress line, the summary table, TUNED.yaml, the CSV
// and the plot; the evaluation and the search are tune.cpp's, the table and the CSV
// tune_report.cpp's.
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <thread>

#include "cli/cli.hpp"
#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "run/physics_run.hpp"
#include "run/signals.hpp"
#include "snake3/config/emit.hpp"
#include "tune/tune.hpp"
#include "tune/tune_report.hpp"
#if SNAKE3_WITH_PLOT
#include "plot/chart.hpp"
#include "tune/plot_tune.hpp"
#endif

namespace snake3::app {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr int kDefaultEvals = 80;         // physics runs
constexpr int kDefaultRobustEvals = 300;  // physics runs with --robust (5 bodies a candidate)

constexpr const char* kSynopsis =
    "--config FILE [--set k=v ...] [--objective speed|cost-of-transport] [--evals N | --budget-s "
    "S] [--jobs N] [--seed N] [--robust] [--full-runs] --out TUNED.yaml [--csv all.csv] [--plot "
    "tune.png] [--plot-compare other.csv]";

struct TuneFlags {
  ConnectionFlags conn;  // --config and --set only
  std::string objective = "speed";
  int evals = 0;
  double budget_s = 0;
  int jobs = 0;  // 0: every core
  std::uint64_t seed = 1;
  bool robust = false;
  bool full_runs = false;
  std::string out;
  std::string csv;
  std::string plot;
  std::string plot_compare;
};

// A file we will write, checked before the search: not a directory, and it opens for writing
// (without truncating what is there; a file made by the check is removed again).
bool writable(const std::string& path, const char* flag) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(fs::path(path), ec)) {
    std::fprintf(stderr, "snake3 tune: %s %s: is a directory\n", flag, path.c_str());
    return false;
  }
  const bool existed = fs::exists(fs::path(path), ec);
  std::FILE* probe = std::fopen(path.c_str(), "a");
  if (probe == nullptr) {
    std::fprintf(stderr, "snake3 tune: %s %s: cannot be written (%s)\n", flag, path.c_str(),
                 std::strerror(errno));
    return false;
  }
  std::fclose(probe);
  if (!existed) fs::remove(fs::path(path), ec);
  return true;
}

int report(const TuneFlags& f, const config::Config& cfg, const TuneBox& box,
           const TuneOptions& opt, const TuneResult& r, double elapsed);

std::string command_line(const TuneFlags& f, int jobs) {
  std::string s = "snake3 tune --config " + f.conn.config;
  for (const auto& set : f.conn.sets) s += " --set " + set;
  s += " --objective " + f.objective;
  s += f.budget_s > 0 ? fmt::format(" --budget-s {:g}", f.budget_s)
                      : fmt::format(" --evals {}", f.evals > 0 ? f.evals
                                                   : f.robust  ? kDefaultRobustEvals
                                                               : kDefaultEvals);
  s += fmt::format(" --jobs {} --seed {}", jobs, f.seed);
  if (f.robust) s += " --robust";
  if (f.full_runs) s += " --full-runs";
  s += " --out " + f.out;
  if (!f.csv.empty()) s += " --csv " + f.csv;
  if (!f.plot.empty()) s += " --plot " + f.plot;
  return s;
}

int run_tune(const TuneFlags& f) {
  if (!tune_available()) {
    std::fprintf(stderr,
                 "snake3 tune: needs the physics backend (sim.backend: physics): this snake3 was "
                 "built without MuJoCo or NLopt (install libmujoco-dev libqhull-dev "
                 "libnlopt-cxx-dev and reconfigure)\n");
    return kExitUsage;
  }
  auto cfg = load_config_from_flags(f.conn);
  if (!cfg) return kExitUsage;
  if (cfg->gait.profile != config::Profile::kContinuous) {
    std::fprintf(stderr,
                 "snake3 tune: gait.profile: the tuner needs the continuous profile (a steady "
                 "wave speed to measure), got paper\n");
    return kExitUsage;
  }
  if (!steady_window(*cfg, cfg->tune.duration_s)) {
    std::fprintf(stderr,
                 "snake3 tune: tune.duration: %g s leaves no steady window after gait.ramp (%g s) "
                 "+ tune.settle (%g s) and before the stop ramp (%g s); make tune.duration longer "
                 "than %g s\n",
                 cfg->tune.duration_s, cfg->gait.ramp_s, cfg->tune.settle_s, cfg->gait.ramp_s,
                 2 * cfg->gait.ramp_s + cfg->tune.settle_s);
    return kExitUsage;
  }
  std::array<bool, kTuneParams> fixed{};
  for (const auto& s : f.conn.sets) {
    for (int k = 0; k < kTuneParams; ++k) {
      if (s.starts_with(std::string(kTuneKeys[static_cast<std::size_t>(k)]) + "=")) {
        fixed[static_cast<std::size_t>(k)] = true;
      }
    }
  }
  if (std::all_of(fixed.begin(), fixed.end(), [](bool b) { return b; })) {
    std::fprintf(stderr,
                 "snake3 tune: --set fixes gait.alpha, gait.kn and gait.wave_speed: nothing left "
                 "to tune (leave at least one of them free)\n");
    return kExitUsage;
  }
  std::string error;
  const TuneBox box = tune_box(*cfg, fixed, error);
  if (!error.empty()) {
    std::fprintf(stderr, "snake3 tune: %s\n", error.c_str());
    return kExitUsage;
  }
  if (!writable(f.out, "--out") || (!f.csv.empty() && !writable(f.csv, "--csv")) ||
      (!f.plot.empty() && !writable(f.plot, "--plot"))) {
    return kExitUsage;
  }
  if (!f.plot_compare.empty()) {
    std::ifstream in(f.plot_compare);
    if (!in) {
      std::fprintf(stderr, "snake3 tune: --plot-compare %s: cannot be read\n",
                   f.plot_compare.c_str());
      return kExitUsage;
    }
    if (f.plot.empty()) {
      std::fprintf(stderr,
                   "snake3 tune: --plot-compare needs --plot (the figure it is drawn on)\n");
      return kExitUsage;
    }
  }
#if !SNAKE3_WITH_PLOT
  if (!f.plot.empty()) {
    std::fprintf(stderr, "snake3 tune: --plot: this snake3 was built without plots\n");
    return kExitUsage;
  }
#endif

  TuneOptions opt;
  opt.objective = f.objective == "speed" ? TuneObjective::kSpeed : TuneObjective::kCostOfTransport;
  opt.robust = f.robust || cfg->tune.robust;
  opt.screen = !f.full_runs;
  opt.budget_s = f.budget_s;
  opt.evals = f.budget_s > 0 ? 0
              : f.evals > 0  ? f.evals
              : opt.robust   ? kDefaultRobustEvals
                             : kDefaultEvals;
  opt.jobs =
      f.jobs > 0 ? f.jobs : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  opt.seed = f.seed;
  TuneFlags shown = f;
  shown.robust = opt.robust;

  std::string space;
  for (int k = 0; k < kTuneParams; ++k) {
    const auto i = static_cast<std::size_t>(k);
    space += fmt::format("{}{} {}", k > 0 ? ", " : "", kTuneKeys[i],
                         box.fixed[i] ? fmt::format("= {:g} (fixed)", box.lo[i])
                                      : fmt::format("in [{:g}, {:g}]", box.lo[i], box.hi[i]));
  }
  const std::vector<TuneBody> bodies = tune_bodies(*cfg, opt.robust);
  // SIGINT/SIGTERM end the search after the runs in flight; what was found is still written.
  // (Installed before the first line, so whoever sees it may signal.)
  const StopSignalScope signals;
  std::fprintf(stderr, "snake3 tune: %s; objective %s; %s on %d job%s, seed %llu%s\n",
               space.c_str(), f.objective.c_str(),
               opt.evals > 0 ? fmt::format("{} physics runs", opt.evals).c_str()
                             : fmt::format("{:g} s", opt.budget_s).c_str(),
               opt.jobs, opt.jobs == 1 ? "" : "s", static_cast<unsigned long long>(opt.seed),
               opt.robust
                   ? fmt::format("; robust: every candidate on {} bodies", bodies.size()).c_str()
                   : "");

  // The runs' own logs (gait planned, servo set-up, faults) would drown the progress line.
  const auto level = spdlog::get_level();
  if (level > spdlog::level::debug) spdlog::set_level(spdlog::level::off);

  TuneProgress progress;
  std::mutex m;
  std::condition_variable cv;
  bool finished = false;
  const auto t0 = std::chrono::steady_clock::now();
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  std::thread reporter([&] {
    std::unique_lock lock(m);
    int tick = 0;
    bool told = false;
    while (!cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return finished; })) {
      if (stop_requests() > 0 && !told) {
        told = true;
        progress.stop = true;
        std::fprintf(stderr,
                     "%ssnake3 tune: stop requested: finishing the runs in flight, then writing "
                     "what was found so far\n",
                     tty ? "\n" : "");
      }
      if (++tick % (tty ? 10 : 100) != 0) continue;
      const double el =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const int runs = progress.physics_runs.load();
      std::string budget;
      double left = 0;
      if (opt.evals > 0) {
        budget = fmt::format("{}/{} physics runs", runs, opt.evals);
        left = runs > 0 ? el / runs * std::max(0, opt.evals - runs) : 0.0;
      } else {
        budget = fmt::format("{} physics runs", runs);
        left = opt.budget_s - el;
      }
      const std::optional<double> so_far = progress.best();
      const std::string best = !so_far ? std::string("no feasible gait yet")
                               : opt.objective == TuneObjective::kSpeed
                                   ? fmt::format("best {:.1f} mm/s", -*so_far)
                                   : fmt::format("best cost of transport {:.3f}", *so_far);
      std::fprintf(
          stderr, "%stune: %s, %lld planner checks, %d candidates, %s, %s elapsed, ~%s left%s",
          tty ? "\r" : "", budget.c_str(), progress.planner_checks.load(), progress.done.load(),
          best.c_str(), duration_text(el).c_str(), duration_text(left).c_str(), tty ? "   " : "\n");
    }
  });
  TuneResult r = tune_search(*cfg, box, opt, progress);
  {
    const std::lock_guard lock(m);
    finished = true;
  }
  cv.notify_all();
  reporter.join();
  spdlog::set_level(level);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (tty) std::fputs("\n", stderr);
  if (r.interrupted) {
    std::fprintf(stderr,
                 "snake3 tune: interrupted after %d physics runs and %lld planner checks: the "
                 "CSV has the %zu candidates so far%s\n",
                 r.physics_runs, r.planner_checks, r.evaluations.size(),
                 r.best ? "; --out gets the best feasible gait found so far"
                        : "; no feasible gait was found yet");
  }
  return report(shown, *cfg, box, opt, r, elapsed);
}

// The CSV, the plot, the summary and TUNED.yaml of a search (finished or interrupted).
int report(const TuneFlags& f, const config::Config& cfg, const TuneBox& /*box*/,
           const TuneOptions& opt, const TuneResult& r, double elapsed) {
  const int joints = cfg.robot.links - 1;
  if (!f.csv.empty()) {
    std::FILE* out = std::fopen(f.csv.c_str(), "w");
    if (out == nullptr) {
      std::fprintf(stderr, "snake3 tune: --csv %s: cannot open for writing\n", f.csv.c_str());
      return kExitUsage;
    }
    write_csv(r, out, joints);
    if (std::fclose(out) != 0) {
      std::fprintf(stderr, "snake3 tune: --csv %s: write failed\n", f.csv.c_str());
      return kExitUsage;
    }
  }
#if SNAKE3_WITH_PLOT
  if (!f.plot.empty()) {
    std::optional<TuneTrace> other;
    if (!f.plot_compare.empty()) {
      std::string why;
      other = read_trace(f.plot_compare, why);
      if (!other) std::fprintf(stderr, "snake3 tune: --plot-compare %s\n", why.c_str());
    }
    if (auto w =
            plot::write_png(tune_figure(r, cfg, opt.objective, other ? &*other : nullptr), f.plot);
        !w) {
      std::fprintf(stderr, "snake3 tune: --plot %s\n", w.error().c_str());
      return kExitUsage;
    }
  }
#endif

  int feasible = 0, full_runs = 0, short_runs = 0;
  std::map<TuneLimit, int> bound;
  const TuneEvaluation* own = nullptr;
  double short_s = 0;
  for (const auto& e : r.evaluations) {
    if (e.phase == TunePhase::kOwn) own = &e;
    if (e.feasible) {
      ++feasible;
    } else {
      ++bound[e.binding];
    }
    const auto n = static_cast<int>(e.bodies.size());
    if (e.ran && e.run_s >= cfg.tune.duration_s - 1e-9) {
      full_runs += n;
    } else if (e.ran) {
      short_runs += n;
      short_s += n * e.run_s;
    }
  }
  std::printf("== snake3 tune: %s, objective %s%s ==\n", cfg.robot.name.c_str(),
              f.objective.c_str(), opt.robust ? ", robust" : "");
  std::printf("candidates      %zu (%d feasible, %zu ran on the physics body) in %s%s\n",
              r.evaluations.size(), feasible,
              static_cast<std::size_t>(std::count_if(r.evaluations.begin(), r.evaluations.end(),
                                                     [](const auto& e) { return e.ran; })),
              duration_text(elapsed).c_str(), r.interrupted ? " (interrupted)" : "");
  std::printf(
      "physics runs    %d: %d short (%.1f s of gait on average) while searching, %d of "
      "tune.duration %g s\n",
      r.physics_runs, short_runs, short_runs > 0 ? short_s / short_runs : 0.0, full_runs,
      cfg.tune.duration_s);
  std::printf("planner checks  %lld (the box's survey: %d of %d grid points pass the planner)\n",
              r.planner_checks, r.survey_ok, r.survey_points);
  for (const auto& [limit, count] : bound) {
    std::printf("infeasible      %d bound by %s\n", count, describe(limit).c_str());
  }
  if (r.bodies.size() > 1) {
    std::printf("bodies          %zu a candidate, the worst counting:", r.bodies.size());
    for (std::size_t i = 0; i < r.bodies.size(); ++i) {
      std::printf("%s %zu. %s", i > 0 ? ";" : "", i + 1, r.bodies[i].name.c_str());
    }
    std::printf("\n");
  }
  if (own != nullptr) {
    std::printf("configuration   its own gait (alpha %.4g rad, K_n %.4g, %.4g m/s): %s, %s%s\n",
                own->x[0], own->x[1], own->x[2], figure_of_merit(*own, opt.objective).c_str(),
                own->feasible ? "feasible" : "infeasible: ",
                own->feasible ? "" : describe(own->binding).c_str());
  }

  if (!r.best) {
    std::fprintf(stderr, "snake3 tune: %s\n", no_feasible_message(r).c_str());
    return kExitRefused;
  }

  std::fputs(table(r, cfg).c_str(), stdout);
  const TuneEvaluation& b = r.evaluations[*r.best];
  const auto window = steady_window(cfg, cfg.tune.duration_s);
  const std::string run_words =
      r.confirmed ? fmt::format("a {:g} s run", b.run_s)
                  : fmt::format("a {:.1f} s screening run only (not confirmed by a {:g} s run)",
                                b.run_s, cfg.tune.duration_s);
  std::printf(
      "chosen          alpha %.6g rad, K_n %.6g, wave speed %.6g m/s (period %.3f s): %.1f mm/s "
      "steady, cost of transport %.3f; %.2fx the configuration's gait; %s\n",
      b.x[0], b.x[1], b.x[2], b.period_s, b.speed_mps * 1e3, b.cost_of_transport,
      own != nullptr && own->speed_mps > 0 ? b.speed_mps / own->speed_mps : 0.0, run_words.c_str());
  const std::string spread = body_spread(r, b);
  if (!spread.empty()) std::fputs(spread.c_str(), stdout);

  config::Config tuned = cfg;
  tuned.gait.alpha_rad = b.x[0];
  tuned.gait.kn = b.x[1];
  tuned.gait.wave_speed_mps = b.x[2];
  config::EmitComments c;
  const int worst_joint =
      b.peak_load_nm.empty()
          ? 0
          : static_cast<int>(std::max_element(b.peak_load_nm.begin(), b.peak_load_nm.end()) -
                             b.peak_load_nm.begin()) +
                1;
  std::string spread_lines;
  if (b.bodies.size() > 1) {
    spread_lines = "\nRobust: the worst of these bodies counts (speed, peak load of usable):";
    for (std::size_t i = 0; i < b.bodies.size() && i < r.bodies.size(); ++i) {
      const auto& x = b.bodies[i];
      spread_lines += fmt::format("\n  {}: {:.1f} mm/s, {:.3f} of {:.3f} N·m", r.bodies[i].name,
                                  x.speed_mps * 1e3, max_of(x.peak_load_nm), x.usable_nm);
    }
  }
  c.header = fmt::format(
      "{}: gait tuned by snake3 tune (docs/tuner.md), objective {}{}.\n"
      "Made by: {}\n"
      "Achieved on the physics body ({:g} s run{}): steady speed {:.1f} mm/s head first (CoM x "
      "travel over gait time {:.2f}..{:.2f} s),\n"
      "cost of transport {:.3f}; wave period {:.3f} s. Peak measured servo load {:.3f} N·m "
      "(joint {}) of {:.3f} usable;\n"
      "margins: joint range {:.1f} deg, joint speed {:.1f} deg/s, planned torque {:.3f} N·m, "
      "measured load {:.3f} N·m, stability {:.1f} mm.{}\n"
      "The configuration's own gait made {} under the same rule.\n"
      "Reproduce: snake3 run --config {} --sim --set sim.backend=physics --duration {:g}",
      cfg.robot.name, f.objective, opt.robust ? ", robust" : "",
      command_line(f, opt.jobs) + (r.interrupted ? " (interrupted)" : ""), b.run_s,
      r.confirmed ? "" : ", a screening run: not confirmed by a run of tune.duration",
      b.speed_mps * 1e3, window ? window->begin_s : 0.0, window ? window->end_s : 0.0,
      b.cost_of_transport, b.period_s, max_of(b.peak_load_nm), worst_joint,
      cfg.limits.max_torque_nm * (1 - cfg.limits.torque_margin), b.angle_margin_deg,
      b.speed_margin_dps, b.torque_margin_nm, b.load_margin_nm, b.stability_margin_m * 1e3,
      spread_lines,
      own != nullptr ? figure_of_merit(*own, opt.objective) : std::string("no figure"), f.out,
      cfg.tune.duration_s);
  c.keys["gait.alpha"] = fmt::format("rad, tuned (was {:g})", cfg.gait.alpha_rad);
  c.keys["gait.kn"] = fmt::format("tuned (was {:g})", cfg.gait.kn);
  c.keys["gait.wave_speed"] = fmt::format("m/s, tuned (was {:g})", cfg.gait.wave_speed_mps);
  std::ofstream out(f.out, std::ios::binary | std::ios::trunc);
  out << config::to_yaml(tuned, c);
  out.close();
  if (!out) {
    std::fprintf(stderr, "snake3 tune: --out %s: write failed\n", f.out.c_str());
    return kExitUsage;
  }
  std::printf(
      "tuned           %s (snake3 run --config %s --sim --set sim.backend=physics "
      "--duration %g)\n",
      f.out.c_str(), f.out.c_str(), cfg.tune.duration_s);
  return kExitOk;
}

}  // namespace

Action add_tune(CLI::App& parent) {
  auto& cmd = add_subcommand(
      parent, "tune", "search the fastest feasible gait on the physics body", kSynopsis,
      "Searches gait.alpha, gait.kn and gait.wave_speed (bounds: the limits and tune.bounds; "
      "--set fixes one)\nfor the best steady speed head first, or the lowest cost of transport, "
      "of `snake3 run --sim --set\nsim.backend=physics`: the planner's limits first (no physics "
      "run for a gait it refuses), then\nshort physics runs guided by a model of speed and load, "
      "and the finalist confirmed by a run of\ntune.duration. A candidate counts when the "
      "planner passes it and its run keeps every servo's\nmeasured load under the usable "
      "torque with no alarm (--robust: on every one of several bodies).\nSIGINT/SIGTERM stop "
      "it and write what was found so far. Exit 0 with a result, 4 when no\nfeasible gait is "
      "found, 2 for usage errors (docs/tuner.md).");
  auto f = std::make_shared<TuneFlags>();
  cmd.add_option("--config", f->conn.config, "robot configuration (YAML, docs/architecture.md)")
      ->type_name("FILE")
      ->required();
  cmd.add_option("--set", f->conn.sets,
                 "override a configuration key (repeatable); a gait key "
                 "set here is fixed, not tuned")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  cmd.add_option("--objective", f->objective, "what to optimise (default: speed)")
      ->type_name("speed|cost-of-transport")
      ->check(CLI::IsMember({"speed", "cost-of-transport"}).description(""));
  auto* evals = cmd.add_option("--evals", f->evals,
                               fmt::format("physics runs in all (default: {}; {} with --robust)",
                                           kDefaultEvals, kDefaultRobustEvals))
                    ->type_name("N")
                    ->check(CLI::Range(1, 1'000'000).description(""));
  auto* budget = cmd.add_option("--budget-s", f->budget_s,
                                "wall-clock budget instead of --evals (not reproducible)")
                     ->type_name("S")
                     ->check(positive_number());
  evals->excludes(budget);
  budget->excludes(evals);
  cmd.add_option("--jobs", f->jobs, "parallel physics runs (default: every core)")
      ->type_name("N")
      ->check(CLI::Range(1, 256).description(""));
  cmd.add_option("--seed", f->seed, "random seed of the search (default: 1)")->type_name("N");
  cmd.add_flag("--robust", f->robust,
               "judge every candidate on bodies sampled around the model, the worst case "
               "counting (= tune.robust: true)");
  cmd.add_flag("--full-runs", f->full_runs,
               "every candidate's run lasts tune.duration (no short screening runs)");
  cmd.add_option("--out", f->out, "the whole configuration with the tuned gait")
      ->type_name("TUNED.yaml")
      ->required();
  cmd.add_option("--csv", f->csv, "every candidate, one a row")->type_name("FILE.csv");
  cmd.add_option("--plot", f->plot, "candidates and progress (PNG)")->type_name("FILE.png");
  cmd.add_option("--plot-compare", f->plot_compare,
                 "another tune's CSV drawn beside this one on the plot (its progress and its "
                 "chosen gait)")
      ->type_name("FILE.csv");
  return [f] { return run_tune(*f); };
}

}  // namespace snake3::app
