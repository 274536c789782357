// snake3 tune's cost and sample efficiency (docs/tuner.md, "Figures"), the FUM Snake-3 with
// limits.torque_margin 0.2:
//  - BM_ScreenRuns/jobs: physics runs per second of the search's short (screening) runs of
//    gaits near the optimum on 1 and 2 jobs, and how far their steady speed lies from the
//    whole tune.duration run's (counter max_speed_dev_pct, over every gait of the set).
//  - BM_FullRuns/jobs: the same gaits' whole runs, for the rate before.
//  - BM_TuneSearch/seed: the default search with 60 physics runs from a cold start; counters:
//    physics runs until the best feasible speed was within 5 % of the best known, planner
//    checks, the final (confirmed) speed and the CPU time.
#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "snake3/config/config.hpp"
#include "tune/tune.hpp"

namespace {

// The best steady speed known on this body and margin: a 1 200-evaluation search of the
// earlier tuner (docs/tuner.md), the yardstick the 5 % is measured against.
constexpr double kBestKnownMmS = 162.4;

std::optional<snake3::config::Config> fum() {
  spdlog::set_level(spdlog::level::off);  // the runs' own logs, as snake3 tune silences them
  const std::string path =
      (std::filesystem::path(SNAKE3_SOURCE_DIR) / "configs" / "fum-snake3.yaml").string();
  auto cfg =
      snake3::config::load_config(path, std::vector<std::string>{"limits.torque_margin=0.2"});
  if (!cfg) return std::nullopt;
  return *cfg;
}

double cpu_s() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Gaits around the optimum (alpha, K_n, v): fast ones that keep the 1.2 N·m and a few slower.
const std::vector<snake3::app::TuneVector>& gaits() {
  static const std::vector<snake3::app::TuneVector> g{
      {0.766, 1.939, 0.3525}, {0.74, 1.95, 0.34}, {0.70, 2.0, 0.30},
      {0.65, 1.8, 0.32},      {0.60, 2.0, 0.15},  {0.75, 2.2, 0.25},
  };
  return g;
}

// Runs every gait once (short or whole) on `jobs` threads; the speeds in `speed`.
void run_all(const snake3::config::Config& cfg, int jobs, bool screen, std::vector<double>& speed) {
  const auto& g = gaits();
  speed.assign(g.size(), 0.0);
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t i = next.fetch_add(1); i < g.size(); i = next.fetch_add(1)) {
      const double d = screen ? snake3::app::screen_duration(cfg, g[i]) : cfg.tune.duration_s;
      const auto b = snake3::app::tune_run_body(cfg, g[i], snake3::app::tune_bodies(cfg, false)[0],
                                                d, snake3::app::TuneObjective::kSpeed);
      speed[i] = b.speed_mps;
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < jobs; ++k) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
}

void runs(benchmark::State& state, bool screen) {
  const int jobs = static_cast<int>(state.range(0));
  auto cfg = fum();
  if (!cfg || !snake3::app::tune_available()) {
    state.SkipWithError("needs the FUM configuration and the physics backend");
    return;
  }
  std::vector<double> full, fast;
  std::int64_t n = 0;
  double gait_s = 0;
  const double c0 = cpu_s();
  for (auto _ : state) {
    run_all(*cfg, jobs, screen, fast);
    n += static_cast<std::int64_t>(fast.size());
  }
  const double cpu = cpu_s() - c0;
  for (const auto& x : gaits()) {
    gait_s += screen ? snake3::app::screen_duration(*cfg, x) : cfg->tune.duration_s;
  }
  state.counters["runs_per_s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
  state.counters["cpu_s_per_run"] = cpu / static_cast<double>(std::max<std::int64_t>(1, n));
  state.counters["gait_s_per_run"] = gait_s / static_cast<double>(gaits().size());
  if (screen) {
    // After the timed loop: the whole runs to compare with.
    run_all(*cfg, jobs, false, full);
    double dev = 0;
    for (std::size_t i = 0; i < full.size(); ++i) {
      dev = std::max(dev, std::fabs(fast[i] - full[i]) / std::max(1e-9, std::fabs(full[i])));
    }
    state.counters["max_speed_dev_pct"] = 100.0 * dev;
  }
}

void BM_ScreenRuns(benchmark::State& state) {
  runs(state, true);
}
BENCHMARK(BM_ScreenRuns)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("jobs")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

void BM_FullRuns(benchmark::State& state) {
  runs(state, false);
}
BENCHMARK(BM_FullRuns)
    ->Arg(2)
    ->ArgName("jobs")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

void BM_TuneSearch(benchmark::State& state) {
  auto cfg = fum();
  if (!cfg || !snake3::app::tune_available()) {
    state.SkipWithError("needs the FUM configuration and the physics backend");
    return;
  }
  std::string error;
  const auto box = snake3::app::tune_box(*cfg, {}, error);
  snake3::app::TuneOptions opt;
  opt.evals = 60;
  opt.jobs = 2;
  opt.seed = static_cast<std::uint64_t>(state.range(0));
  snake3::app::TuneResult r;
  const double c0 = cpu_s();
  for (auto _ : state) {
    snake3::app::TuneProgress progress;
    r = snake3::app::tune_search(*cfg, box, opt, progress);
  }
  state.counters["cpu_s"] = cpu_s() - c0;
  double best = 0;
  int within = -1;
  for (const auto& e : r.evaluations) {
    if (e.feasible) best = std::max(best, e.speed_mps * 1e3);
    if (within < 0 && best >= 0.95 * kBestKnownMmS) within = e.physics_runs_total;
  }
  state.counters["runs_to_5pct"] = within;
  state.counters["physics_runs"] = r.physics_runs;
  state.counters["planner_checks"] = static_cast<double>(r.planner_checks);
  state.counters["final_mm_s"] = r.best ? r.evaluations[*r.best].speed_mps * 1e3 : 0.0;
  state.counters["confirmed"] = r.confirmed ? 1 : 0;
}
BENCHMARK(BM_TuneSearch)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->ArgName("seed")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
