// Start-up of `snake3 run` against the run's length: the runtime's whole start-up (plan, open
// and ping, EEPROM check, torque on, the loop's start) on the in-process virtual bus, for runs
// of 20 s, 600 s and 3600 s. The planner's check is bounded by the gait, not the run, so time
// and memory must not grow with the duration. Counters: rss_kb (resident set after start-up,
// /proc/self/status VmRSS) and samples_checked (the planner's).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "bench_config.hpp"
#include "run/runtime.hpp"
#include "snake3/config/config.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace {

using namespace snake3;

using bench::fum;

double rss_kb() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      double kb = 0;
      in >> kb;
      return kb;
    }
    std::getline(in, key);
  }
  return 0;
}

void BM_RunStartup(benchmark::State& state) {
  const auto cfg = fum();
  app::RunOptions o;
  o.duration_s = static_cast<double>(state.range(0));
  o.lossless_telemetry = true;
  o.realtime_priority = false;
  o.status_line = false;
  o.handle_signals = false;
  double rss = 0;
  for (auto _ : state) {
    state.PauseTiming();
    {
      sim::VirtualBus vb(sim::ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8}));
      hal::NoDirectionPin pin;
      app::Robot robot(vb.port(), vb.clock(), pin, cfg, o);
      state.ResumeTiming();
      const bool ok = robot.plan_gait() && robot.open_and_check() && robot.configure_servos() &&
                      robot.activate() && robot.begin_loop() && robot.tick();
      state.PauseTiming();
      if (!ok) {
        state.SkipWithError("start-up failed");
        break;
      }
      rss = rss_kb();
      (void)robot.finish();
    }
    state.ResumeTiming();
  }
  state.counters["rss_kb"] = rss;
}
BENCHMARK(BM_RunStartup)->Arg(20)->Arg(600)->Arg(3600)->Unit(benchmark::kMillisecond);

}  // namespace
