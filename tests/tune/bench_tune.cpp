// snake3 tune's throughput: evaluations per second of the search on 1 and 2 jobs (islands). A
// box around the FUM Snake-3's fast gaits with limits.torque_margin 0.2, so most candidates pass
// the planner and make the whole 20 s physics run (tune.duration's default) - the tuner's real
// cost; each iteration is 6 evaluations a job.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "src/tune.hpp"

namespace {

void BM_TuneEvaluations(benchmark::State& state) {
  const int jobs = static_cast<int>(state.range(0));
  const std::string path =
      (std::filesystem::path(SNAKE3_SOURCE_DIR) / "configs" / "fum-snake3.yaml").string();
  auto cfg = snake3::config::load_config(
      path,
      std::vector<std::string>{"limits.torque_margin=0.2", "tune.bounds.alpha=[0.45, 0.6]",
                               "tune.bounds.kn=[1.7, 2.0]", "tune.bounds.wave_speed=[0.2, 0.4]"});
  if (!cfg || !snake3::app::tune_available()) {
    state.SkipWithError("needs the FUM configuration and the physics backend");
    return;
  }
  std::string error;
  const auto box = snake3::app::tune_box(*cfg, {}, error);
  snake3::app::TuneOptions opt;
  opt.evals = 6 * jobs;
  opt.jobs = jobs;
  std::int64_t evals = 0;
  std::int64_t ran = 0;
  for (auto _ : state) {
    snake3::app::TuneProgress progress;
    const auto r = snake3::app::tune_search(*cfg, box, opt, progress);
    evals += static_cast<std::int64_t>(r.evaluations.size());
    for (const auto& e : r.evaluations) ran += e.ran ? 1 : 0;
    benchmark::DoNotOptimize(r.best);
  }
  state.counters["evals_per_s"] =
      benchmark::Counter(static_cast<double>(evals), benchmark::Counter::kIsRate);
  state.counters["physics_runs"] = static_cast<double>(ran);
}
BENCHMARK(BM_TuneEvaluations)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("jobs")
    ->Unit(benchmark::kSecond)
    ->Iterations(2)
    ->UseRealTime();

}  // namespace
