// snake3 tune: the search for the fastest (or cheapest) feasible gait on the physics body
// (docs/tuner.md). The command line, the progress line, the summary table, TUNED.yaml, the CSV
// and the plot; the evaluation and the search are tune.cpp's, the table and the CSV
// tune_report.cpp's.
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <thread>

#include "cli.hpp"
#include "command.hpp"
#include "connection.hpp"
#include "exit_codes.hpp"
#include "physics_run.hpp"
#include "snake3/config/emit.hpp"
#include "tune.hpp"
#include "tune_report.hpp"
#if SNAKE3_WITH_PLOT
#include "plot/chart.hpp"
#include "plot_tune.hpp"
#endif

namespace snake3::app {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr int kDefaultEvals = 200;

constexpr const char* kSynopsis =
    "--config FILE [--set k=v ...] [--objective speed|cost-of-transport] [--evals N | --budget-s "
    "S] [--jobs N] [--seed N] --out TUNED.yaml [--csv all.csv] [--plot tune.png]";

struct TuneFlags {
  ConnectionFlags conn;  // --config and --set only
  std::string objective = "speed";
  int evals = 0;
  double budget_s = 0;
  int jobs = 0;  // 0: every core
  std::uint64_t seed = 1;
  std::string out;
  std::string csv;
  std::string plot;
};

// A file we will write: its directory must exist and be writable (checked before the search).
bool writable(const std::string& path, const char* flag) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    std::fprintf(stderr, "snake3 tune: %s %s: is a directory\n", flag, path.c_str());
    return false;
  }
  if (!fs::is_directory(dir, ec) || ::access(dir.c_str(), W_OK) != 0) {
    std::fprintf(stderr, "snake3 tune: %s %s: cannot write in %s\n", flag, path.c_str(),
                 dir.c_str());
    return false;
  }
  return true;
}

std::string command_line(const TuneFlags& f, int jobs) {
  std::string s = "snake3 tune --config " + f.conn.config;
  for (const auto& set : f.conn.sets) s += " --set " + set;
  s += " --objective " + f.objective;
  s += f.budget_s > 0 ? fmt::format(" --budget-s {:g}", f.budget_s)
                      : fmt::format(" --evals {}", f.evals > 0 ? f.evals : kDefaultEvals);
  s += fmt::format(" --jobs {} --seed {} --out {}", jobs, f.seed, f.out);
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
#if !SNAKE3_WITH_PLOT
  if (!f.plot.empty()) {
    std::fprintf(stderr, "snake3 tune: --plot: this snake3 was built without plots\n");
    return kExitUsage;
  }
#endif

  TuneOptions opt;
  opt.objective = f.objective == "speed" ? TuneObjective::kSpeed : TuneObjective::kCostOfTransport;
  opt.budget_s = f.budget_s;
  opt.evals = f.budget_s > 0 ? 0 : (f.evals > 0 ? f.evals : kDefaultEvals);
  opt.jobs =
      f.jobs > 0 ? f.jobs : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  opt.seed = f.seed;

  std::string space;
  for (int k = 0; k < kTuneParams; ++k) {
    const auto i = static_cast<std::size_t>(k);
    space += fmt::format("{}{} {}", k > 0 ? ", " : "", kTuneKeys[i],
                         box.fixed[i] ? fmt::format("= {:g} (fixed)", box.lo[i])
                                      : fmt::format("in [{:g}, {:g}]", box.lo[i], box.hi[i]));
  }
  std::fprintf(stderr, "snake3 tune: %s; objective %s; %s on %d job%s, seed %llu\n", space.c_str(),
               f.objective.c_str(),
               opt.evals > 0 ? fmt::format("{} evaluations", opt.evals).c_str()
                             : fmt::format("{:g} s", opt.budget_s).c_str(),
               opt.jobs, opt.jobs == 1 ? "" : "s", static_cast<unsigned long long>(opt.seed));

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
    while (!cv.wait_for(lock, std::chrono::seconds(1), [&] { return finished; })) {
      ++tick;
      if (!tty && tick % 10 != 0) continue;
      const double el =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const int done = progress.done.load();
      std::string budget;
      double left = 0;
      if (opt.evals > 0) {
        budget = fmt::format("{}/{} evaluations", done, opt.evals);
        left = done > 0 ? el / done * std::max(0, opt.evals - done) : 0.0;
      } else {
        budget = fmt::format("{} evaluations", done);
        left = opt.budget_s - el;
      }
      const std::optional<double> so_far = progress.best();
      const std::string best = !so_far ? std::string("no feasible gait yet")
                               : opt.objective == TuneObjective::kSpeed
                                   ? fmt::format("best {:.1f} mm/s", -*so_far)
                                   : fmt::format("best cost of transport {:.3f}", *so_far);
      std::fprintf(stderr, "%stune: %s, %s, %s elapsed, ~%s left%s", tty ? "\r" : "",
                   budget.c_str(), best.c_str(), duration_text(el).c_str(),
                   duration_text(left).c_str(), tty ? "   " : "\n");
    }
  });
  TuneResult r = tune_search(*cfg, box, opt, progress);
  // The configuration's own gait, for the comparison of the summary (not a candidate).
  const TuneEvaluation own = tune_evaluate(
      *cfg, {cfg->gait.alpha_rad, cfg->gait.kn, cfg->gait.wave_speed_mps}, opt.objective);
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

  const int joints = cfg->robot.links - 1;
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
    if (auto w = plot::write_png(tune_figure(r, *cfg, opt.objective), f.plot); !w) {
      std::fprintf(stderr, "snake3 tune: --plot %s\n", w.error().c_str());
      return kExitUsage;
    }
  }
#endif

  int feasible = 0;
  std::map<TuneLimit, int> bound;
  for (const auto& e : r.evaluations) {
    if (e.feasible) {
      ++feasible;
    } else {
      ++bound[e.binding];
    }
  }
  std::printf("== snake3 tune: %s, objective %s ==\n", cfg->robot.name.c_str(),
              f.objective.c_str());
  std::printf("evaluations     %zu (%d feasible, %zu ran on the physics body) in %s\n",
              r.evaluations.size(), feasible,
              static_cast<std::size_t>(std::count_if(r.evaluations.begin(), r.evaluations.end(),
                                                     [](const auto& e) { return e.ran; })),
              duration_text(elapsed).c_str());
  for (const auto& [limit, count] : bound) {
    std::printf("infeasible      %d bound by %s\n", count, describe(limit).c_str());
  }
  std::printf("configuration   its own gait (alpha %.4g rad, K_n %.4g, %.4g m/s): %s, %s%s\n",
              own.x[0], own.x[1], own.x[2], figure_of_merit(own, opt.objective).c_str(),
              own.feasible ? "feasible" : "infeasible: ",
              own.feasible ? "" : describe(own.binding).c_str());

  if (!r.best) {
    // Which limit binds everywhere: the one broken by the most candidates (by all, at best).
    TuneLimit worst = TuneLimit::kNone;
    int most = 0;
    for (unsigned l = 1; l <= static_cast<unsigned>(TuneLimit::kNoTravel); ++l) {
      const auto limit = static_cast<TuneLimit>(l);
      const auto count =
          static_cast<int>(std::count_if(r.evaluations.begin(), r.evaluations.end(),
                                         [&](const TuneEvaluation& e) { return e.breaks(limit); }));
      if (count > most) {
        most = count;
        worst = limit;
      }
    }
    // The candidate that came closest, for the number.
    const TuneEvaluation* closest = nullptr;
    for (const auto& e : r.evaluations) {
      if (closest == nullptr || e.constraint < closest->constraint) closest = &e;
    }
    std::fprintf(stderr,
                 "snake3 tune: no feasible gait in the bounds: %s binds %s (%d of %zu "
                 "candidates)%s\n",
                 describe(worst).c_str(),
                 most == static_cast<int>(r.evaluations.size()) ? "everywhere" : "most often", most,
                 r.evaluations.size(),
                 closest != nullptr && !closest->note.empty()
                     ? fmt::format("; the closest (alpha {:.4g}, K_n {:.4g}, {:.4g} m/s): {}",
                                   closest->x[0], closest->x[1], closest->x[2], closest->note)
                           .c_str()
                     : "");
    return kExitRefused;
  }

  std::fputs(table(r, *cfg).c_str(), stdout);
  const TuneEvaluation& b = r.evaluations[*r.best];
  const auto window = steady_window(*cfg, cfg->tune.duration_s);
  std::printf(
      "chosen          alpha %.6g rad, K_n %.6g, wave speed %.6g m/s (period %.3f s): %.1f mm/s "
      "steady, cost of transport %.3f; %.2fx the configuration's gait\n",
      b.x[0], b.x[1], b.x[2], b.period_s, b.speed_mps * 1e3, b.cost_of_transport,
      own.speed_mps > 0 ? b.speed_mps / own.speed_mps : 0.0);

  config::Config tuned = *cfg;
  tuned.gait.alpha_rad = b.x[0];
  tuned.gait.kn = b.x[1];
  tuned.gait.wave_speed_mps = b.x[2];
  config::EmitComments c;
  const int worst_joint =
      static_cast<int>(std::max_element(b.peak_load_nm.begin(), b.peak_load_nm.end()) -
                       b.peak_load_nm.begin()) +
      1;
  c.header = fmt::format(
      "{}: gait tuned by snake3 tune (docs/tuner.md), objective {}.\n"
      "Made by: {}\n"
      "Achieved on the physics body ({:g} s run): steady speed {:.1f} mm/s head first (CoM x "
      "travel over gait time {:.2f}..{:.2f} s),\n"
      "cost of transport {:.3f}; wave period {:.3f} s. Peak measured servo load {:.3f} N·m "
      "(joint {}) of {:.3f} usable;\n"
      "margins: joint range {:.1f} deg, joint speed {:.1f} deg/s, planned torque {:.3f} N·m, "
      "measured load {:.3f} N·m, stability {:.1f} mm.\n"
      "The configuration's own gait made {} under the same rule.\n"
      "Reproduce: snake3 run --config {} --sim --set sim.backend=physics --duration {:g}",
      cfg->robot.name, f.objective, command_line(f, opt.jobs), cfg->tune.duration_s,
      b.speed_mps * 1e3, window->begin_s, window->end_s, b.cost_of_transport, b.period_s,
      max_of(b.peak_load_nm), worst_joint,
      cfg->limits.max_torque_nm * (1 - cfg->limits.torque_margin), b.angle_margin_deg,
      b.speed_margin_dps, b.torque_margin_nm, b.load_margin_nm, b.stability_margin_m * 1e3,
      figure_of_merit(own, opt.objective), f.out, cfg->tune.duration_s);
  c.keys["gait.alpha"] = fmt::format("rad, tuned (was {:g})", cfg->gait.alpha_rad);
  c.keys["gait.kn"] = fmt::format("tuned (was {:g})", cfg->gait.kn);
  c.keys["gait.wave_speed"] = fmt::format("m/s, tuned (was {:g})", cfg->gait.wave_speed_mps);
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
      f.out.c_str(), f.out.c_str(), cfg->tune.duration_s);
  return kExitOk;
}

}  // namespace

Action add_tune(CLI::App& parent) {
  auto& cmd = add_subcommand(
      parent, "tune", "search the fastest feasible gait on the physics body", kSynopsis,
      "Searches gait.alpha, gait.kn and gait.wave_speed (bounds: the limits and tune.bounds; "
      "--set fixes one)\nwith NLopt (GN_ISRES, then LN_COBYLA) for the best steady speed head "
      "first, or the lowest cost\nof transport, of `snake3 run --sim --set sim.backend=physics`. "
      "A candidate counts when the planner\npasses it and its run keeps every servo's measured "
      "load under the usable torque with no alarm.\nExit 0 with a result, 4 when no feasible "
      "gait is in the bounds, 2 for usage errors (docs/tuner.md).");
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
                               fmt::format("evaluations in all (default: {})", kDefaultEvals))
                    ->type_name("N")
                    ->check(CLI::Range(1, 1'000'000).description(""));
  auto* budget = cmd.add_option("--budget-s", f->budget_s,
                                "wall-clock budget instead of --evals (not reproducible)")
                     ->type_name("S")
                     ->check(positive_number());
  evals->excludes(budget);
  budget->excludes(evals);
  cmd.add_option("--jobs", f->jobs, "parallel searches (default: every core)")
      ->type_name("N")
      ->check(CLI::Range(1, 256).description(""));
  cmd.add_option("--seed", f->seed, "random seed of the search (default: 1)")->type_name("N");
  cmd.add_option("--out", f->out, "the whole configuration with the tuned gait")
      ->type_name("TUNED.yaml")
      ->required();
  cmd.add_option("--csv", f->csv, "every evaluation, one a row")->type_name("FILE.csv");
  cmd.add_option("--plot", f->plot, "speed against peak torque (PNG)")->type_name("FILE.png");
  return [f] { return run_tune(*f); };
}

}  // namespace snake3::app
